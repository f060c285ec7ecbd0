"""Line-profile verifier: tells a hex key's edge from a Torx key's lobe by fitting both.

Why. A hex key pressed on its edge (two flats at 120 deg, 0.3 mm corner radius) and a
Torx key pressed on a lobe both give a straight ridge of contact one or two taxels
wide. The detector's network confuses the two (about 37 % of those frames, seed 1;
``tactile_grasp/data/detector_default.md``), although the frames do differ: across the
line, the hex edge's flats tilt the force by 30 deg where the lobe's curvature tilts it
less and more gradually, and the hex contact is wider at high load. How much each
taxel shows of that depends on where the line crosses the taxel grid (its angle and
sub-taxel offset), so the comparison has to be made at the line's own pose. A
pose-known likelihood-ratio oracle separates the pair on 0.98 of the frames; a
network, which must find the pose implicitly, 0.63-0.78.

Model (per hypothesis ``h``: hex edge, Torx lobe, and, as a gate, hex flat and Torx
valley) and its assumptions:

* A long prism contact is invariant along its axis away from the pad's rim: each
  taxel's ideal force is a function of its signed distance ``s`` to the line only (the
  line-spread function, ``LineTable.g``: fn, f_across, f_along [N] in ``s`` bins of
  0.04 mm, per line angle folded into [0, 45 deg] (3 deg bins: the grid's symmetry)
  and normal load (8 bins, 0.7-4.8 N); linear interpolation in all three).
* The rim changes that: the pad's free border lets the pressure rise toward it (the
  finite footprint). An along-line factor ``LineTable.border`` (by the distance from
  the taxel's projection to where the line leaves the pad, 0.25 mm bins) scales the
  profile, and within 3 mm of the rim the edge/lobe profiles come from a 2-D table
  ``LineTable.g2`` by ``(s, d)``.
* Friction shear from the held tool's weight and torque is a nuisance: a uniform
  traction ``(Ux, Uy)`` and a rotation ``Omega`` about the contact centre, both
  distributed like the predicted normal force (a stick contact). With a load scale
  ``k`` they enter a weighted linear least-squares fit (4 parameters) of the frame's
  fitted taxels (within 3.5 mm of the line).
* The line's pose starts from the normal-force moments and is refined by three
  Gauss-Newton steps on its angle and lateral offset (through the table's ``s``
  derivative); the edge and lobe hypotheses are each fitted a second time from the pose
  the other one converged to (a start off a side minimum), the lower SSE standing. The
  weighted SSE of the final 4-parameter fit is the score. The
  weights are the sensor's noise model: variance ``a_c + b * pred^2`` per channel, ``a``
  the white noise and offset spread of the fault preset (times the channel's full
  scale), ``b`` its gain spread and the crosstalk the frame still holds.
* The sensor's nearest-neighbour crosstalk is deterministic and known (the preset's
  1 %), so the public methods take it out of the frame before the fit
  (``LineVerifier(crosstalk=)``, :func:`tactile_grasp.perception.remove_crosstalk`)
  instead of leaving it in as a misfit: the spill widens a one-taxel ridge, which is
  what tells the edge from the lobe. The verifier's own call on the edge/lobe frames
  it decides (the 240 samples of the test split, seed 2) is 0.982 on ideal frames,
  0.941 with the 2 % noise alone, 0.918 with noise and crosstalk fitted as given,
  0.922 with noise and the 1 % offset spread, and 0.884 at the whole default preset:
  the noise and the offsets a single untared frame carries are most of what it
  misses (``tactile_grasp/data/detector_default.md``). Taking the
  crosstalk out lowered the detector's hex/Torx confusion on val seeds 1000-1002 from
  47 to 42 of 631 key detections (test seeds 1 / 5 / 9: 0.083 / 0.072 / 0.050 ->
  0.078 / 0.072 / 0.045).
* Not modelled: a key end on the pad (the line stops inside it:
  :func:`._verify_kernels.line_end_inside`; gated: the network's call stands), and
  partial slip, where the shear follows the friction limit rather than the normal force
  (not gated: its misfit enters both hypotheses' SSE). A frame that a flat or valley
  hypothesis fits best is not an edge/lobe contact either (gated).

The two scores make a log-likelihood ratio ``(SSE_lobe - SSE_edge) / 2``;
:class:`~.detector.Detector` adds it, weighted by ``VERIFY_WEIGHT`` (1: the ratio taken
at face value; the validation split's mAP@0.5 is flat within 0.001 for weights
0.75-2, ``detector_default.md``), to the logit of the network's hex-vs-Torx share of
the frame class.

Exact refits (``hex_torx(exact=True)``, :meth:`LineVerifier._exact_sse`). A frame the
gates let through can be fitted again with the simulator's own frames of each key
instead of the table: without friction for a grip's quiet mean (where the table's
misfit of about 1 mN a taxel is what is left), or with the held key's friction
(``held=True``: its weight's share and a fitted grasp offset's torsion) for one held
frame, where it replaces the nuisance model above. The detector uses the first for
every grip and the second when asked (``Detector.pretrained().with_nms(verify_exact=True)``).

The perception pipeline uses the same fit, edge and lobe hypotheses only, to tell a
narrow ridge's two faces from one curved face
(:func:`tactile_grasp.perception.pipeline.perceive`,
:func:`tactile_grasp.perception.segment.relabel_ridge`).

The tables are built from the simulator's ideal frames (no noise, no faults, no
gravity, no torsion) of the pad they are for (:func:`build_line_table`, about 30 s;
``tactile-grasp train verifier``) and shipped as ``tactile_grasp/data/line_table.npz``
(float16); ``line_table_fingertip_32x32.npz`` is the same for the 0.5 mm pad
(``build_line_table("fingertip_32x32")``, 63 s), which the perception pipeline's line
tests use there (:func:`table_for`; the per-taxel force thresholds ``MOMENT_THRESHOLD``
and ``END_ON`` scale with the taxel area). No test or training frame enters them.
"""

from __future__ import annotations

import copy
import json
import math
import threading
import time
from collections.abc import Callable
from contextlib import contextmanager
from dataclasses import dataclass, field, fields
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

from tactile_grasp._checks import as_array, check_flag, check_range
from tactile_grasp.exceptions import CheckpointError, InputError, ShapeError

from . import _verify_kernels as _k

__all__ = [
    "LineTable",
    "LineVerifier",
    "VerifierCall",
    "build_line_table",
    "DEFAULT_TABLE",
    "default_table",
    "register_line_table",
    "table_for",
    "SURFACES",
]

#: Path of the shipped table (``fingertip_16x16``, the detector's pad).
DEFAULT_TABLE = Path(__file__).resolve().parents[2] / "data" / "line_table.npz"
#: The shipped tables of other pads: ``line_table_<pad name>.npz`` beside it (built by
#: :func:`build_line_table` for that pad preset; ``fingertip_32x32``: 63 s here).
PAD_TABLES = tuple(sorted(DEFAULT_TABLE.parent.glob("line_table_*.npz")))
#: The hypotheses, in table order: the pair to tell apart, then the gate surfaces.
SURFACES = (
    ("hex_key", "long_arm_edge"),
    ("star_key", "long_arm_lobe"),
    ("hex_key", "long_arm_flat"),
    ("star_key", "long_arm_valley"),
)
#: Table format tag.
TABLE_FORMAT = "tactile_grasp.line_table/1"

# builder grid (module docstring)
_THETA_STEP = math.radians(3.0)
_THETA_MAX = math.radians(45.0)
_LOADS = (0.7, 1.0, 1.4, 1.9, 2.5, 3.2, 4.0, 4.8)  # [N]
_LATS = tuple(np.arange(0.0, 0.5001e-3, 0.05e-3))  # [m] sub-taxel line offsets
_DS, _SMAX = 0.04e-3, 4.0e-3  # [m] s bins of g
_DD, _ND = 0.25e-3, 40  # [m] rim-distance bins of the border factor
_BORDER_LATS = (0.0, 0.15e-3, 0.3e-3, 0.45e-3)  # [m]
_DS2, _S2MAX = 0.05e-3, 2.0e-3  # [m] s bins of g2
_DD2, _D2MAX = 0.25e-3, 3.0e-3  # [m] rim-distance bins of g2
_LATS2 = tuple(np.arange(0.0, 0.5001e-3, 0.025e-3))  # [m]
_INTERIOR_RIM = 2.5  # [pitch] g samples taxels at least this far inside the rim

# fit (module docstring)
#: Gauss-Newton steps on the line pose before the final fit [-]: the edge/lobe pair ...
#: (with the second starts, the verifier's own call on the validation split's edge/lobe
#: frames it decides, seeds 1000 / 1001 / 1002: 0.893 / 0.857 / 0.890 with 3 steps,
#: 0.898 / 0.852 / 0.876 with 4; seed 1000 with 2 steps and one start, as before:
#: 0.847)
GN_PASSES = 3
#: ... and the flat/valley gate hypotheses.
GATE_PASSES = 0
#: The Gauss-Newton steps fit the taxels within this distance of the line [m], the final
#: fit all within ``near``: the edge and lobe profiles vanish beyond 1.3 mm, so the
#: farther taxels carry no pose information (the same calls on the validation split's
#: seeds 1000-1002 for 1.2, 1.5, 2 and 3.5 mm, with 4 steps 171 instead of 244 us a call)
GN_NEAR = 1.5e-3
#: Taxels within this distance of the line enter the fit [m].
NEAR = 3.5e-3
#: A line model's contact (:meth:`LineVerifier.model_contact`): the taxels where its
#: profile predicts more than this share of its peak normal force [-] (the table's
#: float16 profiles and the interpolation between load bins smear a little force past
#: the contact's edge).
PROFILE_CONTACT_REL = 0.002
#: ... and an end of the measured contact's along-line extent within this of where the
#: line leaves the pad [m] is taken to run off it (the last taxels before the rim can
#: lie below the threshold; the pad's border does not stop the key). ``eval
#: perception --n 192``, tuning seeds 7 / 11 / 13: mIoU 0.912 / 0.896 / 0.884 -> 0.918
#: / 0.899 / 0.890 (hex-key edges 0.877 / 0.843 / 0.818 -> 0.882 / 0.846 / 0.829; 1.5
#: and 2.5 mm within 0.001 of that). On 160 frames per case of those seeds: hex-key
#: edges +0.006 to +0.008 for 1-2.5 mm, Torx valleys +0.002 to +0.005, lobes +0.005 to
#: +0.009.
RIM_REACH = 2.0e-3
#: Normal force subtracted before the pose moments [N], on a 1 mm taxel: this and
#: ``END_ON`` scale with the taxel's area on another pad (0.0075 N on the 0.5 mm
#: ``fingertip_32x32``), as the force a line puts on one taxel does.
MOMENT_THRESHOLD = 0.03
#: A contact whose weighted deviation along its major axis is below this is a point,
#: not a line [m] (a 5 mm line has 1.44 mm).
MIN_LINE_STD = 1.2e-3
#: Floor on the additive noise of the fit's weights [full scale] (see LineVerifier).
_NOISE_FLOOR = 1e-3
#: Line-end gate: a taxel on the line carries more than this [N] ...
END_ON = 0.04
#: ... and the loaded stretch stops this far short of the rim [m].
END_GAP = 1.8e-3
#: An end fit (:meth:`LineVerifier.hex_torx` with ``ends=True``) leaves out the taxels
#: within this of a key's end on the pad, and those beyond it [m]: the infinite-line
#: profiles do not hold there. Picked on the validation split's edge/lobe frames that
#: end on the pad, fitted on tared 20-frame grip means (val seeds 1000 and 1001, 51
#: frames): right on 46 with 0 (only the taxels beyond the end left out), 48 with 1 and
#: 2 mm, 49 with 3 mm.
END_MASK = 3.0e-3
#: ... and fits only a stretch at least this long that is left [m].
END_MIN_STRETCH = 4.0e-3
#: Exact refit (:meth:`LineVerifier.hex_torx` with ``exact=True``): Gauss-Newton steps
#: on the line's angle, lateral offset and load with the simulator's own frames, from
#: the table fit's pose. On the validation split's edge/lobe grip means (seeds 1000 and
#: 1001, 480 frames each with 200 and with 20 grip frames) the call was right on 956 of
#: the 960 with no step (the exact frames at the table's pose), 958 with 1, 959 with 2
#: and 3 (the table fit: 935; 467 and 468).
EXACT_PASSES = 2
#: ... their finite-difference steps: angle [rad], lateral offset [m], load [share],
#: grasp offset [m] (the held model's).
EXACT_STEPS = (math.radians(0.2), 10e-6, 0.01, 0.5e-3)
#: The held model (``hex_torx(exact=True, held=True)``): its Gauss-Newton steps, and the
#: grasp offsets tried first per way down (evenly over the surface's offset range).
HELD_PASSES = 3
HELD_SCAN = 9


@dataclass(frozen=True)
class LineTable:
    """The verifier's profile tables (module docstring), float64 in memory.

    Attributes:
        g: (H, T, L, S, 3) across-line profiles [N].
        border: (H, T, L, D) along-line rim factors [-].
        g2: (H, T, L, S2, D2, 3) near-rim profiles [N] (NaN: no sample); only the
            first ``g2.shape[0]`` hypotheses have one.
        theta_step: angle bin [rad]; loads: (L,) load bins [N].
        s0, ds, dd, s2_0, ds2, dd2: bin origins and widths [m].
        surfaces: ``(object, surface)`` per hypothesis.
        pad: ``{"name", "rows", "cols", "pitch_m"}`` of the pad the table is for.
        meta: how it was built.
    """

    g: np.ndarray
    border: np.ndarray
    g2: np.ndarray
    theta_step: float
    loads: np.ndarray
    s0: float
    ds: float
    dd: float
    s2_0: float
    ds2: float
    dd2: float
    surfaces: tuple
    pad: dict
    meta: dict = field(default_factory=dict)

    def pad_model(self):
        """The :class:`~tactile_grasp.sensor.TactilePad` the table was built for: the
        whole pad its ``meta`` records (tables built since pads of one's own could be),
        else the preset of its name.

        Raises:
            CheckpointError: neither (an older table of a pad that is no preset).
        """
        from tactile_grasp.sensor.pad import TactilePad, known_pad

        props = self.meta.get("pad_properties") if isinstance(self.meta, dict) else None
        if props is not None:
            try:
                return TactilePad.from_dict(props, name="meta['pad_properties']")
            except InputError as exc:
                raise CheckpointError(f"line table: its recorded pad is unreadable: {exc}") from exc
        try:  # a preset, a registered pad or a hand file's pad file
            pad = known_pad(self.pad.get("name"))
        except InputError as exc:  # a pad file that changed since it was read
            raise CheckpointError(f"line table: its pad: {exc}") from exc
        if pad is None:
            raise CheckpointError(
                f"line table for the pad '{self.pad.get('name')}' records no pad properties "
                "and names no preset: give LineVerifier its pad (pad=TactilePad)"
            )
        return pad

    def save(self, path) -> Path:
        """Write the table (float16 arrays, compressed npz); returns the path."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        head = {
            "format": TABLE_FORMAT,
            "theta_step": self.theta_step,
            "loads": [float(v) for v in self.loads],
            "bins": [self.s0, self.ds, self.dd, self.s2_0, self.ds2, self.dd2],
            "surfaces": [list(s) for s in self.surfaces],
            "pad": self.pad,
            "meta": self.meta,
        }
        from ..._io import save_npz

        return save_npz(  # whole or not at all (a stopped or full-disk write)
            path,
            head=np.array(json.dumps(head)),
            g=self.g.astype(np.float16),
            border=self.border.astype(np.float16),
            g2=self.g2.astype(np.float16),
        )

    @classmethod
    def load(cls, path) -> LineTable:
        """Read a table written by :meth:`save`.

        Raises:
            CheckpointError: missing, unreadable or not a line table.
        """
        path = Path(path)
        try:
            with np.load(path, allow_pickle=False) as z:
                head = json.loads(str(z["head"]))
                arrays = {
                    k: np.ascontiguousarray(z[k], dtype=np.float64) for k in ("g", "border", "g2")
                }
        except FileNotFoundError as exc:
            raise CheckpointError(f"line table {path} does not exist") from exc
        except Exception as exc:  # zip, json and key errors
            raise CheckpointError(f"cannot read line table {path}: {exc}") from exc
        if not isinstance(head, dict) or head.get("format") != TABLE_FORMAT:
            fmt = head.get("format") if isinstance(head, dict) else type(head).__name__
            raise CheckpointError(
                f"{path} is not a line table (format {fmt!r}, expected {TABLE_FORMAT!r})"
            )
        try:
            s0, ds, dd, s2_0, ds2, dd2 = (float(v) for v in head["bins"])
            table = cls(
                theta_step=float(head["theta_step"]),
                loads=np.asarray(head["loads"], dtype=np.float64),
                s0=s0,
                ds=ds,
                dd=dd,
                s2_0=s2_0,
                ds2=ds2,
                dd2=dd2,
                surfaces=tuple(tuple(s) for s in head["surfaces"]),
                pad=dict(head["pad"]),
                meta=dict(head.get("meta", {})),
                **arrays,
            )
        except (KeyError, TypeError, ValueError) as exc:
            raise CheckpointError(f"line table {path} lacks or garbles a field: {exc!r}") from exc
        problem = table.problem()
        if problem:
            raise CheckpointError(f"line table {path}: {problem}")
        return table

    def problem(self) -> str:
        """What makes the table unusable by :class:`LineVerifier` (``""``: nothing):
        array shapes that disagree, fewer than two angle or load bins, loads not
        increasing, angle bins that do not start at 0 in steps of ``theta_step`` (the
        compiled fit assumes both; it checks no bounds)."""
        g = self.g
        if g.ndim != 5 or g.shape[-1] != 3:
            return f"g has shape {g.shape}, expected (H, T, L, S, 3)"
        H, T, L = g.shape[:3]
        if self.border.shape[:3] != (H, T, L) or self.border.ndim != 4:
            return f"border has shape {self.border.shape}, expected ({H}, {T}, {L}, D)"
        if self.g2.ndim != 6 or self.g2.shape[1:3] != (T, L) or self.g2.shape[0] > H:
            return f"g2 has shape {self.g2.shape}, expected (<= {H}, {T}, {L}, S2, D2, 3)"
        if len(self.surfaces) != H:
            return f"{len(self.surfaces)} surfaces for {H} hypotheses"
        if T < 2 or L < 2 or g.shape[3] < 2:
            return f"{T} angle, {L} load and {g.shape[3]} distance bins (at least 2 each)"
        if self.loads.shape != (L,) or not np.all(np.diff(self.loads) > 0):
            return f"loads {self.loads.tolist()} are not {L} increasing values"
        thetas = self.meta.get("thetas_deg")
        if thetas is not None:
            want = np.degrees(self.theta_step) * np.arange(T)
            if len(thetas) != T or not np.allclose(thetas, want, atol=1e-6):
                return f"angle bins {thetas} are not 0, {np.degrees(self.theta_step):g}, ... deg"
        return ""


def _pad_xy(pad) -> tuple[np.ndarray, np.ndarray]:
    """Taxel centres ``(X, Y)`` [m], each (rows, cols) (CONTRIBUTING.md convention)."""
    from ..segment import taxel_centres

    return taxel_centres(pad.rows, pad.cols, pad.pitch)


def _rim_distance(th, lat, x, y, half_x, half_y) -> np.ndarray:
    """Distance along the line from each taxel's projection to the nearer point where
    the line leaves the pad [m] (the compiled fit's rim distance, vectorised)."""
    lo, hi = _k._chord(th, lat, half_x, half_y)
    t = x * math.cos(th) + y * math.sin(th)
    return np.minimum(t - lo, hi - t)


def _ideal(pad, obj, surface, load, lat, th) -> np.ndarray:
    """The simulator's ideal frame (rows, cols, 3) [N] of a centred contact."""
    from tactile_grasp.sensor import simulate

    return np.asarray(
        simulate(
            pad, obj, normal_force=load, surface=surface, offset=0.0, lateral=lat, angle=th
        ).forces,
        dtype=np.float64,
    )


def _ideal_once(rendered: dict, pad, obj, surface, load, th, lat) -> np.ndarray:
    """:func:`_ideal` of a sub-taxel offset ``lat``, rendered once per ``rendered`` dict."""
    key = round(float(lat), 12)
    if key not in rendered:
        rendered[key] = _ideal(pad, obj, surface, load, lat, th)
    return rendered[key]


def _fill_along(values: np.ndarray, empty: np.ndarray, grid: np.ndarray, **kw) -> None:
    """Fill ``values[empty]`` (per channel) by linear interpolation over ``grid``."""
    for c in range(values.shape[-1]):
        values[empty, c] = np.interp(grid[empty], grid[~empty], values[~empty, c], **kw)


def build_line_table(
    pad: Any = "fingertip_16x16",
    *,
    thetas: np.ndarray | None = None,
    loads: tuple | None = None,
    progress: Callable[[str], None] | None = None,
) -> LineTable:
    """Build the verifier's tables from the simulator's ideal frames (module docstring).

    Args:
        pad: ``TactilePad`` or preset name.
        thetas: angle bins [rad] (default 0-45 deg in 3 deg steps; a subset of those
            reproduces the same entries, as the tests check).
        loads: load bins [N] (default 0.7-4.8 N, 8 bins).
        progress: called with a line of text per surface.
    """
    from tactile_grasp.objects import get_object
    from tactile_grasp.sensor import get_pad

    pad = get_pad(pad) if isinstance(pad, str) else pad
    thetas = (
        np.arange(0.0, _THETA_MAX + 1e-9, _THETA_STEP) if thetas is None else np.asarray(thetas)
    )
    loads = np.asarray(_LOADS if loads is None else loads, dtype=float)
    X, Y = _pad_xy(pad)
    half_x, half_y = 0.5 * pad.cols * pad.pitch, 0.5 * pad.rows * pad.pitch
    n_s, n_s2 = int(round(_SMAX / _DS)), int(round(_S2MAX / _DS2))
    sb = _DS * np.arange(-n_s, n_s + 1)  # symmetric about s = 0
    s2 = _DS2 * np.arange(-n_s2, n_s2 + 1)
    nd2 = int(round(_D2MAX / _DD2))
    rim = _INTERIOR_RIM * pad.pitch
    inner = (np.abs(X) <= half_x - rim) & (np.abs(Y) <= half_y - rim)
    H, T, L = len(SURFACES), len(thetas), len(loads)
    g = np.zeros((H, T, L, sb.size, 3))
    cnt = np.zeros((H, T, L, sb.size))
    border = np.ones((H, T, L, _ND))
    n2 = 2  # the edge/lobe pair has near-rim tables
    acc2 = np.zeros((n2, T, L, s2.size, nd2, 3))
    cnt2 = np.zeros((n2, T, L, s2.size, nd2))
    t0 = time.perf_counter()
    for h, (oname, surface) in enumerate(SURFACES):
        obj = get_object(oname)
        for it, th in enumerate(thetas):
            across = np.array([-math.sin(th), math.cos(th)])
            along = np.array([math.cos(th), math.sin(th)])
            for il, load in enumerate(loads):
                rendered: dict[float, np.ndarray] = {}  # the three passes share offsets
                args = (pad, obj, surface, load, th)
                # 1. interior profile, both mirror images (s -> -s, f_across -> -f_across)
                for lat in _LATS:
                    fr = _ideal_once(rendered, *args, lat)
                    s = X * across[0] + Y * across[1] - lat
                    fa = fr[..., 0] * across[0] + fr[..., 1] * across[1]
                    fl = fr[..., 0] * along[0] + fr[..., 1] * along[1]
                    # the bins are symmetric about s = 0: the mirror image of bin k is
                    # bin (n - 1 - k), exactly (no rounding ties)
                    k = np.rint((s[inner] - sb[0]) / _DS).astype(int)
                    for sign in (1.0, -1.0):
                        kk = k if sign > 0 else sb.size - 1 - k
                        m = (kk >= 0) & (kk < sb.size)
                        np.add.at(g[h, it, il, :, 0], kk[m], fr[..., 2][inner][m])
                        np.add.at(g[h, it, il, :, 1], kk[m], sign * fa[inner][m])
                        np.add.at(g[h, it, il, :, 2], kk[m], fl[inner][m])
                        np.add.at(cnt[h, it, il], kk[m], 1)
                prof = g[h, it, il] / np.maximum(cnt[h, it, il], 1)[:, None]
                empty = cnt[h, it, il] == 0
                if empty.any() and (~empty).any():
                    _fill_along(prof, empty, sb)
                g[h, it, il] = prof
                # 2. the rim factor: least-squares scale of the interior profile's fn
                num, den = np.zeros(_ND), np.zeros(_ND)
                for lat in _BORDER_LATS:
                    fr = _ideal_once(rendered, *args, lat)
                    s = X * across[0] + Y * across[1] - lat
                    u = np.clip((s - sb[0]) / _DS, 0, sb.size - 1.001)
                    i0 = u.astype(int)
                    pz = prof[i0, 0] * (1 - (u - i0)) + prof[i0 + 1, 0] * (u - i0)
                    d = _rim_distance(th, lat, X, Y, half_x, half_y)
                    k = np.clip((np.maximum(d, 0.0) / _DD).astype(int), 0, _ND - 1)
                    m = (pz > 1e-3) & (d > -0.5e-3)
                    np.add.at(num, k[m], (fr[..., 2] * pz)[m])
                    np.add.at(den, k[m], (pz * pz)[m])
                border[h, it, il] = np.where(den > 0, num / np.maximum(den, 1e-12), 1.0)
                # 3. near-rim profiles by (s, d), edge/lobe only
                if h < n2:
                    for lat in _LATS2:
                        fr = _ideal_once(rendered, *args, lat)
                        s = X * across[0] + Y * across[1] - lat
                        d = _rim_distance(th, lat, X, Y, half_x, half_y)
                        fa = fr[..., 0] * across[0] + fr[..., 1] * across[1]
                        fl = fr[..., 0] * along[0] + fr[..., 1] * along[1]
                        m = (d < _D2MAX) & (d > -0.5e-3) & (np.abs(s) < _S2MAX)
                        kd = np.clip((np.maximum(d[m], 0.0) / _DD2).astype(int), 0, nd2 - 1)
                        k2 = np.rint((s[m] + _S2MAX) / _DS2).astype(int)
                        for sign in (1.0, -1.0):
                            ks = k2 if sign > 0 else s2.size - 1 - k2
                            for c, v in enumerate((fr[..., 2][m], sign * fa[m], fl[m])):
                                np.add.at(acc2[h, it, il, :, :, c], (ks, kd), v)
                            np.add.at(cnt2[h, it, il], (ks, kd), 1)
        if progress:
            progress(f"{oname}:{surface} done ({time.perf_counter() - t0:.0f} s)")
    g2 = acc2 / np.maximum(cnt2, 1)[..., None]
    for idx in np.ndindex(n2, T, L):
        for j in range(nd2):
            empty = cnt2[idx][:, j] == 0
            if empty.all():
                g2[idx][:, j, :] = np.nan
            elif empty.any():
                _fill_along(g2[idx][:, j, :], empty, s2, left=0.0, right=0.0)
    from .detector import pad_record

    return LineTable(
        g=g,
        border=border,
        g2=g2,
        theta_step=float(thetas[1] - thetas[0]) if len(thetas) > 1 else _THETA_STEP,
        loads=loads,
        s0=float(sb[0]),
        ds=_DS,
        dd=_DD,
        s2_0=-_S2MAX,
        ds2=_DS2,
        dd2=_DD2,
        surfaces=SURFACES,
        pad=pad_record(pad),
        meta={
            "built_by": "tactile_grasp.perception.detector.verify.build_line_table",
            "pad_properties": pad.to_dict(),
            "thetas_deg": [round(math.degrees(t), 6) for t in thetas],
            "seconds": round(time.perf_counter() - t0, 1),
        },
    )


@dataclass(frozen=True)
class VerifierCall:
    """The verifier's verdict on one frame.

    Attributes:
        log_ratio: ``(SSE_lobe - SSE_edge) / 2`` [-]: > 0 favours the hex key's edge,
            < 0 the Torx key's lobe; NaN when gated.
        reason: ``""`` when the ratio applies, else why not: ``"no line"`` (nothing
            to fit), ``"line end"`` (a key end on the pad), ``"flat or valley"`` (a
            flat or valley hypothesis fits best).
        sse: (4,) weighted SSE per hypothesis of :data:`SURFACES` [-] (the table's).
        exact: (2,) the exact refit's weighted SSE of the edge and the lobe [-]
            (``hex_torx(exact=True)`` on a frame it decides; else None, also where the
            refit failed and the table's ratio stands): the ratio is then
            ``(exact[1] - exact[0]) / 2``.
    """

    log_ratio: float
    reason: str
    sse: np.ndarray
    exact: np.ndarray | None = None

    @property
    def applies(self) -> bool:
        return not self.reason


class LineVerifier:
    """Fits the :data:`SURFACES` hypotheses to a frame (module docstring).

    Args:
        table: a :class:`LineTable` (default: the shipped one).
        faults: the sensor's fault preset or :class:`~tactile_grasp.sensor.FaultConfig`
            (its noise model weights the fit; default ``"default"``).
        pad: the pad the frames come from (default: the table's); a different
            geometry than the table's raises :class:`CheckpointError`.
        gn_passes: Gauss-Newton steps on the line pose for the edge/lobe pair
            (default ``GN_PASSES``).
        cross_start: fit each of the edge/lobe pair a second time from the pose the
            other converged to and keep the lower SSE (default True;
            :func:`._verify_kernels.verify_pass`).
        near: taxels within this distance of the line enter the fit [m] (default
            ``NEAR``, wide enough for the flat and valley hypotheses; the edge and lobe
            profiles vanish beyond 1.3 mm).
        valley_passes: Gauss-Newton steps for the valley hypothesis (default
            ``GATE_PASSES``, as the flat one: their pose from the moments is enough
            for the gate; the perception pipeline refines the valley's line, whose
            contact it draws).
        start_offsets: angle offsets [rad] from the moments' line whose lines are
            tried before the steps (the best start is stepped from; default none:
            :func:`._verify_kernels.verify_pass`).
        dead_share: put the dead (NaN) taxels' share of the profile back into the
            line's load (:func:`._verify_kernels._dead_corrected`; default False, as
            the detector's verifier takes it; the perception pipeline's line tests set
            it: :data:`tactile_grasp.perception.pipeline.DEAD_SHARE`).
        crosstalk: the sensor's nearest-neighbour crosstalk [-] in [0, 0.2] that the
            public methods (:meth:`hex_torx`, :meth:`sse`, :meth:`fit`,
            :meth:`model_contact`, ...) take out of a frame before they fit it
            (:func:`tactile_grasp.perception.remove_crosstalk`); the fit's noise model
            then keeps only the crosstalk left, ``max(faults.crosstalk - crosstalk, 0)``.
            Default: the fault preset's (``faults``), as the detector's verifier takes
            it; 0 fits frames as given (the perception pipeline, whose frames
            :func:`~tactile_grasp.perception.perceive` has already cleaned).
    """

    def __init__(
        self,
        table: LineTable | None = None,
        *,
        faults: Any = "default",
        pad: Any = None,
        gn_passes: int = GN_PASSES,
        near: float = NEAR,
        cross_start: bool = True,
        valley_passes: int = GATE_PASSES,
        start_offsets: tuple = (),
        dead_share: bool = False,
        crosstalk: float | None = None,
    ):
        from tactile_grasp.sensor import get_faults, get_pad

        from ..pipeline import remove_crosstalk

        if table is None:
            table = default_table() if pad is None else table_for(get_pad(pad))
        self.table = table
        t = self.table
        problem = t.problem()
        if problem:
            raise CheckpointError(f"line table: {problem}")
        if hasattr(pad, "rows"):
            pad_obj = pad
        elif pad is None:
            pad_obj = t.pad_model()
        else:
            pad_obj = get_pad(pad)
        if (pad_obj.rows, pad_obj.cols) != (t.pad["rows"], t.pad["cols"]) or abs(
            pad_obj.pitch - t.pad["pitch_m"]
        ) > 1e-12:
            raise CheckpointError(
                f"line table built for the pad '{t.pad['name']}' ({t.pad['rows']}x"
                f"{t.pad['cols']} at {t.pad['pitch_m'] * 1e3:g} mm), not "
                f"'{pad_obj.name}' ({pad_obj.rows}x{pad_obj.cols} at {pad_obj.pitch * 1e3:g} mm)"
            )
        self.pad = pad_obj
        area = (pad_obj.pitch / 1e-3) ** 2  # the taxel's area against a 1 mm taxel's
        self._moment_thr = MOMENT_THRESHOLD * area
        self._end_on = END_ON * area
        fc = get_faults(faults)
        full = np.array([pad_obj.shear_range, pad_obj.shear_range, pad_obj.normal_range])
        # a floor of 1e-3 full scale on the additive noise: a noise-free fault model
        # ("none") would give zero variance, an infinite weight, where the model
        # predicts no force
        sd = max(fc.additive_std, _NOISE_FLOOR)
        self._av = np.ascontiguousarray(sd**2 * full**2)
        if crosstalk is None:
            crosstalk = fc.crosstalk
        elif isinstance(crosstalk, (bool, np.bool_)) or not isinstance(
            crosstalk, (int, float, np.integer, np.floating)
        ):
            raise InputError("crosstalk", crosstalk, "a crosstalk fraction in [0, 0.2]")
        self.crosstalk = check_range("crosstalk", float(crosstalk), 0.0, 0.2)
        self._unmix = remove_crosstalk
        left = max(fc.crosstalk - self.crosstalk, 0.0)  # what the frames still hold
        self._bv = float(fc.gain_std**2 + left**2)
        self._gain = 1.0 + 4.0 * left  # a 4-neighbour crosstalk on a sum
        X, Y = _pad_xy(pad_obj)
        self._x, self._y = np.ascontiguousarray(X.ravel()), np.ascontiguousarray(Y.ravel())
        self._half = (0.5 * pad_obj.cols * pad_obj.pitch, 0.5 * pad_obj.rows * pad_obj.pitch)
        n2 = t.g2.shape[0]
        H = t.g.shape[0]
        g2 = np.full((H,) + t.g2.shape[1:], np.nan)
        g2[:n2] = t.g2
        self._g2 = np.ascontiguousarray(g2)
        self._has2 = np.array([h < n2 for h in range(H)], dtype=np.bool_)
        self._geo = np.array(
            [
                t.s0, t.ds, t.dd, t.s2_0, t.ds2, t.dd2, t.theta_step, self._half[0],
                self._half[1], GN_NEAR,
            ]
        )  # fmt: skip
        self._all = np.arange(H, dtype=np.int64)
        if int(gn_passes) != gn_passes or not 0 <= gn_passes <= 10:
            raise InputError("gn_passes", gn_passes, "an integer in [0, 10]")
        ok = isinstance(valley_passes, (int, np.integer)) and not isinstance(valley_passes, bool)
        if not (ok and 0 <= valley_passes <= 10):
            raise InputError("valley_passes", valley_passes, "an integer in [0, 10]")
        passes = {0: int(gn_passes), 1: int(gn_passes), 3: int(valley_passes)}
        self._passes = np.array([passes.get(h, GATE_PASSES) for h in range(H)])
        check_flag("cross_start", cross_start)
        # the pair's second starts (table order: hex edge 0, Torx lobe 1)
        self._partner = np.array(
            [1 - h if (cross_start and h < 2) else -1 for h in range(H)], dtype=np.int64
        )
        if not (isinstance(near, (int, float)) and 0.5e-3 <= near <= 8e-3):
            raise InputError("near", near, "a distance in [0.5e-3, 8e-3] m")
        self._near = float(near)
        so = np.asarray(start_offsets, dtype=float) if len(start_offsets) else np.zeros(0)
        if so.ndim != 1 or not np.all(np.abs(so) <= math.radians(30.0)):
            raise InputError("start_offsets", start_offsets, "angle offsets within ±30° in rad")
        self._starts = np.ascontiguousarray(so)
        check_flag("dead_share", dead_share)
        self._dead_share = bool(dead_share)
        self.names = tuple(f"{o}:{s}" for o, s in t.surfaces)

    def _rows(self, forces) -> np.ndarray:
        f = getattr(forces, "forces", forces)
        arr = as_array("frame", f, allow_nan=True, dtype=np.float64)
        want = (self.pad.rows, self.pad.cols, 3)
        if arr.shape != want:
            raise ShapeError("frame", arr.shape, str(want))
        if self.crosstalk > 0.0:
            arr = self._unmix(arr, self.crosstalk)
        return np.ascontiguousarray(arr.reshape(-1, 3))

    def sse(self, forces) -> np.ndarray:
        """(H,) weighted SSE per hypothesis of the table (NaN: nothing to fit)."""
        return self._sse(self._rows(forces))

    def fit(self, forces, hypotheses=None) -> tuple[np.ndarray, np.ndarray]:
        """``(sse, pose)``: the weighted SSE (H,) of each hypothesis and its fitted line
        pose (H, 2) ``(angle [rad], lateral offset [m])`` (the line
        ``-sin(angle) x + cos(angle) y = lateral`` in pad coordinates); ``hypotheses``:
        indices into :data:`SURFACES` to fit (default all; the others are NaN)."""
        if hypotheses is None:
            hyps = self._all
        else:
            raw = np.atleast_1d(np.asarray(hypotheses))
            ok = raw.ndim == 1 and raw.dtype.kind in "iu"
            if not ok or (raw.size and (raw.min() < 0 or raw.max() >= len(self.names))):
                raise InputError(
                    "hypotheses", hypotheses, f"integer indices in [0, {len(self.names) - 1}]"
                )
            hyps = np.ascontiguousarray(raw, dtype=np.int64)
        return self._fit(self._rows(forces), hyps)

    def _fit(
        self,
        f: np.ndarray,
        hyps: np.ndarray | None = None,
        *,
        gain: float | None = None,
        dead_share: bool | None = None,
    ):
        """``(sse (H,), pose (H, 2))`` of the checked frame rows ``f`` (N, 3); ``gain``
        and ``dead_share`` override the kernel's load gain and dead-share setting (the
        end fit, :meth:`_end_fit`). The outputs are fresh arrays per call: one verifier
        may serve several threads."""
        t = self.table
        H = t.g.shape[0]
        out, pose = np.empty(H), np.empty((H, 2))
        _k.verify_pass(
            f, self._x, self._y, t.g, t.border, self._g2, self._has2, self._geo, t.loads,
            self._av, self._bv, self._passes, self._near, self._moment_thr,
            self._gain if gain is None else gain, self._all if hyps is None else hyps,
            self._partner, self._starts, self._dead_share if dead_share is None else dead_share,
            out, pose,
        )  # fmt: skip
        return out, pose

    def _sse(self, f: np.ndarray, hyps: np.ndarray | None = None) -> np.ndarray:
        return self._fit(f, hyps)[0]

    def model_contact(self, forces, h: int, pose, inside, rel: float | None = None):
        """The contact of hypothesis ``h``'s fitted line model: ``(contact, s)``, (n,)
        bool and the signed distance [m] across the line ``pose = (angle, lateral)``
        (:func:`._verify_kernels.profile_contact`: the taxels where the profile
        predicts more than ``rel`` (default ``PROFILE_CONTACT_REL``) of its peak normal
        force, within the along-line extent of the (n,) bool ``inside`` taxels, the
        measured contact, an end of it within ``RIM_REACH`` of the rim taken to the
        rim)."""
        if not (isinstance(h, (int, np.integer)) and 0 <= h < len(self.names)):
            raise InputError("h", h, f"a hypothesis index in [0, {len(self.names) - 1}]")
        f = self._rows(forces)
        pose = as_array("pose", pose, (2,))  # finite (angle [rad], lateral [m])
        m = np.asarray(inside)
        if m.dtype != bool or m.shape != (f.shape[0],):
            raise InputError(
                "inside", f"<{m.dtype} array of shape {m.shape}>", f"({f.shape[0]},) bool"
            )
        if rel is not None and not (isinstance(rel, (int, float)) and 0.0 <= rel < 1.0):
            raise InputError("rel", rel, "a share in [0, 1)")
        return self._model_contact(f, int(h), pose, np.ascontiguousarray(m), rel)

    def _model_contact(self, f, h: int, pose, inside, rel: float | None = None):
        t = self.table
        rel = PROFILE_CONTACT_REL if rel is None else rel
        return _k.profile_contact(
            f, self._x, self._y, t.g, t.border, self._g2, self._has2, self._geo, t.loads, h,
            float(pose[0]), float(pose[1]),
            self._near, self._moment_thr, self._gain, float(rel), RIM_REACH, self._dead_share,
            inside,
        )  # fmt: skip

    def elongation(self, forces, peak_share: float = 0.0) -> float:
        """``sqrt(major / minor)`` moment ratio [-] of the frame's normal force above
        ``max(MOMENT_THRESHOLD, peak_share * peak)``; 0 for a point contact (fewer than 3
        taxels, or a major-axis deviation under ``MIN_LINE_STD``):
        :func:`._verify_kernels.line_elongation`."""
        return float(self._elongation(self._rows(forces), float(peak_share)))

    def _elongation(self, f: np.ndarray, peak_share: float = 0.0) -> float:
        return _k.line_elongation(f, self._x, self._y, self._moment_thr, peak_share, MIN_LINE_STD)

    def line_end_inside(self, forces) -> bool:
        """Does the contact line stop inside the pad (:func:`._verify_kernels.line_end_inside`)?"""
        return self._line_end(self._rows(forces))

    def _line_end(self, f: np.ndarray) -> bool:
        return bool(
            _k.line_end_inside(
                f,
                self._x,
                self._y,
                self._half[0],
                self._half[1],
                self._moment_thr,
                self._end_on,
                END_GAP,
            )
        )

    def hex_torx(
        self, forces, *, ends: bool = False, exact: bool = False, held: bool = False
    ) -> VerifierCall:
        """The hex-edge vs Torx-lobe verdict on one frame, with its gates.

        ``ends``: a key end on the pad is fitted too instead of gated: the taxels within
        ``END_MASK`` of the end and beyond it are left out, and the line's load is
        scaled from the stretch left to the whole chord (the table's profiles are for a
        line across the pad; :meth:`_end_fit`). Default False: on single frames the
        network reads a key's cut end better than this fit (validation mAP@0.5 0.9641
        against 0.9673, ``detector_default.md``); the detector sets it for a grip's
        mean (:meth:`Detector.detect` with ``grip=``), where the fit is right on 49 of
        the validation split's 51 end frames (``END_MASK``).

        ``exact``: on a frame the gates let through, the edge and the lobe are fitted
        again with the simulator's own ideal frames instead of the table
        (:meth:`_exact_sse`), and the ratio comes from those fits. Where the refit of
        either fails (no render of its starts: a line off the pad, a load the
        simulator refuses) the call falls back to the table's ratio, with ``exact``
        None. For frames that
        carry no friction, such as a grip's mean: the refit's nuisance is the table
        fit's (a load scale, a uniform shear and a rotation), not a held tool's
        partial slip. About 40 ms a call (18 renders); the detector sets it for a
        grip's mean, where the table's own misfit (about 1 mN a taxel near the
        diagonals at 2.5-3.7 N) is what is left once the noise has averaged out.

        ``held`` (with ``exact``): the refit's frames are of a held key, its weight's
        share and the torsion of a fitted grasp offset included (the data's pinch
        model, :meth:`_exact_sse`), for single frames
        (``Detector.pretrained().with_nms(verify_exact=True)``); about 0.2 s a call (about
        70 renders).
        """
        for name, flag in (("ends", ends), ("exact", exact), ("held", held)):
            check_flag(name, flag)
        if held and not exact:
            raise InputError(
                "held", held, "False without exact=True (held is the exact refit's model)"
            )
        f = self._rows(forces)
        sse, pose = self._fit(f)
        if not np.isfinite(sse).all():
            return VerifierCall(math.nan, "no line", sse)
        left_out, share = None, 1.0
        if self._line_end(f):
            if not ends:
                return VerifierCall(math.nan, "line end", sse)
            sse, pose, left_out, share = self._end_fit(f)
            if not np.isfinite(sse).all():
                return VerifierCall(math.nan, "line end", sse)
        if sse[2:].min() < sse[:2].min():
            return VerifierCall(math.nan, "flat or valley", sse)
        if exact:
            e = self._exact_sse(f, pose, left_out, share, held=bool(held))
            if np.isfinite(e).all():
                return VerifierCall(0.5 * float(e[1] - e[0]), "", sse, e)
        return VerifierCall(0.5 * float(sse[1] - sse[0]), "", sse)

    def _end_fit(self, f: np.ndarray, scale_load: bool = True):
        """``(sse (H,), pose (H, 2), left_out (n,) bool, share)`` of the checked rows
        ``f`` of a frame whose line ends on the pad, the end's taxels left out
        (:meth:`hex_torx`), ``share`` the chord's share left; the SSE is NaN when the
        stretch left is shorter than ``END_MIN_STRETCH``. ``scale_load=False``: the
        load of the stretch left as it is (for the tests: a worse fit)."""
        th, lat, tmin, tmax, lo, hi = _k.line_span(
            f, self._x, self._y, self._half[0], self._half[1], self._moment_thr, self._end_on
        )
        H = self.table.g.shape[0]
        none = (np.full(H, np.nan), np.full((H, 2), np.nan), None, 1.0)
        if not math.isfinite(th) or tmax < tmin:
            return none
        t = math.cos(th) * self._x + math.sin(th) * self._y
        drop = np.zeros(t.shape, dtype=bool)
        keep_lo, keep_hi = lo, hi
        if tmin > lo + END_GAP:
            keep_lo = tmin + END_MASK
            drop |= t < keep_lo
        if tmax < hi - END_GAP:
            keep_hi = tmax - END_MASK
            drop |= t > keep_hi
        if keep_hi - keep_lo < END_MIN_STRETCH:
            return none
        g = f.copy()
        g[drop] = np.nan
        # the kernel's load is the normal-force sum over its gain: a gain smaller by
        # the chord's share left puts the load of a whole line on the table's bins (and
        # the taxels left out are not dead ones whose share ``dead_share`` would put
        # back: that would count the missing load twice)
        share = (keep_hi - keep_lo) / (hi - lo) if scale_load else 1.0
        sse, pose = self._fit(g, gain=self._gain * share, dead_share=False)
        return sse, pose, drop, share

    def _exact_sse(
        self,
        f: np.ndarray,
        pose: np.ndarray,
        left_out=None,
        share: float = 1.0,
        held: bool = False,
    ) -> np.ndarray:
        """(2,) weighted SSE of the edge and the lobe refitted with the simulator's frames
        (:meth:`hex_torx` with ``exact=True``; NaN: a degenerate fit).

        Model: the frame ``I`` that :class:`~tactile_grasp.sensor.PadSimulator` renders
        of the hypothesis' key pressed along the line ``(angle, lateral)`` with the
        normal load ``load`` (the crosstalk the frame still holds applied), against the
        valid taxels of the checked rows ``f`` not ``left_out`` (a key end's,
        :meth:`_end_fit`), weighted by the noise model at ``I``.

        * ``held=False`` (a grip's mean): the key along a line across the pad (offset
          0) with no friction, plus the table fit's linear nuisance (a load scale, a
          uniform shear and a rotation about the contact centre, both distributed like
          ``I``'s normal force); parameters ``(angle, lateral, load)``.
        * ``held=True`` (one frame of a held key): the data's pinch model
          (:mod:`.data`): each pad carries half the key's weight across the key's axis,
          ``m g / 2``, and the torsion ``m g d / 2`` of the grasp's offset ``d`` from
          the COG, the key's own mass ``m``; no further nuisance. Parameters ``(angle,
          lateral, load, d)``; the angle and its reverse (which way is down) are both
          tried, each with ``d`` at ``HELD_SCAN`` points over the surface's offset range,
          and the best start is stepped from. On a line across the whole pad the way
          down is not identifiable from the weight's sign alone (the reversed line with
          the opposite share gives the same frame); a key end on the pad
          (``ends=True``) pins it.

        Start: the table fit's ``pose[h]``, the load from the fitted taxels' normal
        force over the chord's ``share``; then ``EXACT_PASSES`` (``HELD_PASSES``)
        Gauss-Newton steps with finite differences (``EXACT_STEPS``), each kept only
        when it lowers the SSE.
        """
        from tactile_grasp._arrays import neighbour_sum
        from tactile_grasp._constants import GRAVITY
        from tactile_grasp.exceptions import OutOfRangeError
        from tactile_grasp.objects import get_object

        use = ~np.isnan(f).any(axis=1)
        if left_out is not None:
            use &= ~left_out
        fu, xu, yu = f[use], self._x[use], self._y[use]
        n = int(use.sum())
        load0 = float(fu[:, 2].sum()) / (self._gain * share)
        rows, cols = self.pad.rows, self.pad.cols
        xt = 0.25 * (self._gain - 1.0)  # the crosstalk the frame still holds
        obs = fu.T.ravel()  # fx..., fy..., fn...
        out = np.full(2, np.nan)
        if n < 6 or not load0 > 0.0:
            return out

        sim = _refit_simulator(self.pad)
        sim.forget()

        def residual(obj, surface, p):
            kw = {"offset": 0.0}
            if held:
                w = obj.mass * GRAVITY / 2.0
                kw = {
                    "offset": p[3],
                    "tangential_force": (w * math.sin(p[0]), -w * math.cos(p[0])),
                    "torsion": w * p[3],
                }
            try:
                fr = sim.simulate(
                    obj, normal_force=p[2], surface=surface, lateral=p[1], angle=p[0],
                    with_truth=False, **kw,
                )  # fmt: skip
            except OutOfRangeError:
                return None  # a load or an offset the simulator refuses
            except InputError as exc:
                if exc.argument != "transform_object_to_pad":
                    raise
                return None  # a line that misses the pad
            ideal = np.asarray(fr.forces, dtype=np.float64)
            if xt > 0.0:
                ideal = ideal + xt * np.stack([neighbour_sum(ideal[..., c]) for c in range(3)], -1)
            iu = ideal.reshape(rows * cols, 3)[use]
            wv = (1.0 / np.sqrt(self._av[None, :] + self._bv * iu**2)).T.ravel()
            bw = obs * wv
            if held:
                return bw - iu.T.ravel() * wv
            q = iu[:, 2] / max(float(iu[:, 2].sum()), 1e-12)
            cx, cy = float(q @ xu), float(q @ yu)
            a = np.zeros((3 * n, 4))
            a[:, 0] = iu.T.ravel()
            a[:n, 1] = q
            a[n : 2 * n, 2] = q
            a[:n, 3] = -q * (yu - cy)
            a[n : 2 * n, 3] = q * (xu - cx)
            aw = a * wv[:, None]
            beta = np.linalg.lstsq(aw, bw, rcond=None)[0]
            return bw - aw @ beta

        passes = HELD_PASSES if held else EXACT_PASSES
        for h in range(2):
            name, surface = self.table.surfaces[h]
            obj = get_object(name)
            th, lat = float(pose[h, 0]), float(pose[h, 1])
            if not (math.isfinite(th) and math.isfinite(lat)):
                continue
            if held:
                lo, hi = (float(v) for v in obj.contact_surface(surface).sweep_range)
                starts = [
                    np.array([th + k * math.pi, (1 - 2 * k) * lat, load0, d])
                    for k in (0, 1)
                    for d in np.linspace(lo, hi, HELD_SCAN)
                ]
                upper = np.array([0.05, 0.2e-3, 0.3, 5e-3])
            else:
                lo, hi = -math.inf, math.inf
                starts = [np.array([th, lat, load0])]
                upper = np.array([0.05, 0.2e-3, 0.3])
            best = None
            for p in starts:
                r = residual(obj, surface, p)
                if r is not None and (best is None or float(r @ r) < best[2]):
                    best = (p, r, float(r @ r))
            if best is None:
                continue
            p, r, e = best
            m = p.size
            for _ in range(passes):
                per = np.array([1.0, 1.0, p[2], 1.0][:m])  # the load's are shares of it
                steps = np.array(EXACT_STEPS[:m]) * per
                jac = np.empty((r.size, m))
                for j in range(m):
                    q = p.copy()
                    q[j] += steps[j]
                    rj = residual(obj, surface, q)
                    if rj is None:
                        break
                    jac[:, j] = (rj - r) / steps[j]
                else:
                    lim = upper * per
                    q = p + np.clip(np.linalg.lstsq(jac, -r, rcond=None)[0], -lim, lim)
                    if held:
                        q[3] = min(max(q[3], lo), hi)
                    r2 = residual(obj, surface, q)
                    if r2 is not None and float(r2 @ r2) < e:
                        p, r, e = q, r2, float(r2 @ r2)
                        continue
                break
            out[h] = e
        return out

    def with_noise(self, noise_std) -> LineVerifier:
        """This verifier with the additive noise of its fit weights set to
        ``noise_std`` (3,) [N] per axis (fx, fy, fn), floored at ``_NOISE_FLOOR`` of the
        full scale: for frames quieter than the fault preset's, such as a tared mean of
        grip frames (:meth:`Detector.detect` with ``grip=``). Gains and crosstalk keep
        the preset's model."""
        sd = as_array("noise_std", noise_std, (3,))
        if not np.all(sd >= 0.0):
            raise InputError("noise_std", sd.tolist(), "three standard deviations >= 0 [N]")
        full = np.array([self.pad.shear_range, self.pad.shear_range, self.pad.normal_range])
        other = copy.copy(self)
        other._av = np.ascontiguousarray(np.maximum(sd, _NOISE_FLOOR * full) ** 2)
        return other


#: The exact refit's pad simulators, per thread and per pad (a warm-started simulator
#: keeps the last pressure, so threads do not share one).
_REFIT_SIMS = threading.local()


def _refit_simulator(pad):
    """This thread's simulator of ``pad`` for :meth:`LineVerifier._exact_sse`. Its
    elastic solves start from the previous render's pressure (the refit's renders differ
    by small steps); :meth:`~LineVerifier._exact_sse` drops that start at each call, so
    a call does not depend on the calls before it."""
    sims = getattr(_REFIT_SIMS, "by_pad", None)
    if sims is None:
        sims = _REFIT_SIMS.by_pad = {}
    sim = sims.get(pad)
    if sim is None:
        from tactile_grasp.sensor import PadSimulator

        sim = sims[pad] = PadSimulator(pad, warm_start=True)
    return sim


@lru_cache(maxsize=1)
def default_table() -> LineTable:
    """The shipped table (``DEFAULT_TABLE``), read once per process."""
    return LineTable.load(DEFAULT_TABLE)


@lru_cache(maxsize=1)
def _shipped_tables() -> tuple[LineTable, ...]:
    """Every shipped table (``DEFAULT_TABLE`` first, then ``PAD_TABLES``), read once."""
    return (default_table(), *(LineTable.load(p) for p in PAD_TABLES))


#: Tables registered in this process (:func:`register_line_table`), newest first.
_REGISTERED: list[LineTable] = []


def register_line_table(table: Any) -> LineTable:
    """Make a table of a pad of your own (``build_line_table(pad)``, or the ``.npz``
    ``tactile-grasp train verifier --pad FILE.json --out T.npz`` wrote) known to this
    process: the detector's verifier (:func:`table_for`: a table built for its pad
    first, then one of its geometry) and the perception pipeline's line tests (by
    geometry) look registered tables up before the shipped ones (newest first).
    ``table``: a :class:`LineTable` or a path; returns the table.

    Raises:
        CheckpointError: an unreadable file, or a table that fails its own checks.
    """
    if not isinstance(table, LineTable):
        table = LineTable.load(table)
    problem = table.problem()
    if problem:
        raise CheckpointError(f"line table: {problem}")
    # the same table registered again (the same file read twice) moves to the front,
    # not into the list a second time
    _REGISTERED[:] = [t for t in _REGISTERED if not _equal_tables(t, table)]
    _REGISTERED.insert(0, table)
    from ..pipeline import _ridge_verifier

    _ridge_verifier.cache_clear()  # it may hold "no table" for this geometry
    return table


def _equal_tables(a: LineTable, b: LineTable) -> bool:
    """Whether two tables hold the same numbers for the same pad (one file read twice)."""
    if a is b:
        return True
    for f in fields(LineTable):
        x, y = getattr(a, f.name), getattr(b, f.name)
        if isinstance(x, np.ndarray) or isinstance(y, np.ndarray):
            same = (
                isinstance(x, np.ndarray)
                and isinstance(y, np.ndarray)
                and np.array_equal(x, y, equal_nan=True)
            )
        else:
            try:
                same = bool(x == y)
            except (TypeError, ValueError):  # a meta holding arrays: not comparable
                same = False
        if not same:
            return False
    return True


@contextmanager
def _registrations_restored():
    """Undo, on leaving, the tables :func:`register_line_table` registered inside (a
    command's ``--line-table`` is for that command only: ``cli.main`` called again in
    the same process must not find it), and the pipeline's verifiers built from them."""
    before = list(_REGISTERED)
    try:
        yield
    finally:
        if len(_REGISTERED) != len(before) or any(a is not b for a, b in zip(_REGISTERED, before)):
            _REGISTERED[:] = before
            from ..pipeline import _ridge_verifier

            _ridge_verifier.cache_clear()


def _same_pad(table: LineTable, pad: Any) -> bool:
    """Whether ``table`` was built for ``pad`` itself (its elastomer and ranges too, not
    only its geometry), as far as the table records its pad."""
    try:
        mine = table.pad_model()
    except CheckpointError:
        return False
    return not mine.differences(pad)  # every property but the name


def _table_of(rows: int, cols: int, pitch: float, pad: Any = None) -> LineTable:
    """The registered or shipped table of a pad geometry, or :class:`CheckpointError`;
    with ``pad`` (a ``TactilePad`` of that geometry), one built for that very pad comes
    first (a registered table of another pad of the same grid does not displace the
    shipped table of a preset), then any of the geometry (registered ones first)."""
    tables = (*_REGISTERED, *_shipped_tables())
    fits = [
        t
        for t in tables
        if (t.pad["rows"], t.pad["cols"]) == (rows, cols) and abs(t.pad["pitch_m"] - pitch) <= 1e-12
    ]
    if pad is not None:
        for t in fits:
            if _same_pad(t, pad):
                return t
    if fits:
        return fits[0]
    raise CheckpointError(
        f"no line table for a {rows}x{cols} pad at {pitch * 1e3:g} mm (tables: "
        f"{', '.join(t.pad['name'] for t in tables)}; build one with build_line_table(pad) "
        "or tactile-grasp train verifier --pad FILE.json, and register it: "
        "register_line_table, --line-table)"
    )


def table_for(pad: Any) -> LineTable:
    """The table for ``pad`` (a ``TactilePad`` or preset name): one built for that pad
    (registered with :func:`register_line_table` or shipped), else one of its geometry
    (rows, cols, pitch; registered ones first), read once per process.

    Raises:
        CheckpointError: no shipped table is for that geometry.
    """
    from tactile_grasp.sensor import get_pad

    p = get_pad(pad)
    try:
        return _table_of(int(p.rows), int(p.cols), float(p.pitch), p)
    except CheckpointError as exc:
        raise CheckpointError(f"pad '{p.name}': {exc}") from None


def check_weight(weight: float) -> float:
    """The verifier weight (>= 0) or an :class:`InputError`."""
    if not (isinstance(weight, (int, float)) and math.isfinite(weight) and weight >= 0):
        raise InputError("verify_weight", weight, "a finite number >= 0")
    return float(weight)
