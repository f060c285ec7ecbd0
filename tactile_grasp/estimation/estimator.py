"""The estimator of a pinched tool: frames of every pad in, :class:`ObjectEstimate` out.

:class:`PinchEstimator` chains, for each pad and each time step: tare subtraction and
contact measurement (:mod:`.measure`), slip detection (:mod:`.slip`), the pad's tilt
and COG-offset observation (:mod:`.pose`), and the recursive filter (:mod:`.filter`),
which fuses the pads of the pinch and successive frames. With a class name (from the
detector, :meth:`PinchEstimator.name_object`, or the caller) the catalogue gives the
mass (load ``m·g/n_pads`` per pad) and the friction coefficient (slip test).

Assumptions: those of the modules above — a prismatic tool pinched with its axis in
the pad planes, horizontal pad normals, quasi-static hold, load shared equally by the
pads.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._checks import check_name, check_positive, check_range
from .._constants import GRAVITY
from ..exceptions import InputError, OutOfRangeError
from ..sensor.frame import ReadingLog, check_frame_type, check_reading, reading_noise
from .errors import FrameRejectedError
from .filter import ObjectEstimate, ObjectFilter
from .measure import (
    ContactMeasurement,
    Tare,
    fast_new,
    fill_cache,
    measure_contact,
    measure_contacts,
)
from .pose import (
    MODEL_OFFSET_STD,
    MODEL_OFFSET_STD_KNOWN,
    PadContext,
    PoseObservation,
    cog_off_axis,
    observe_pad,
)
from .slip import SlipDetector, SlipStatus

__all__ = ["PinchEstimator", "StepReport"]


@dataclass(frozen=True)
class StepReport:
    """What happened to each pad's frame in one :meth:`PinchEstimator.step`.

    Attributes:
        accepted: per pad, whether its observation was fused.
        reasons: per pad, the rejection reason ("" if fused).
        observations: per pad, the observation or None.
        slip: per pad, the slip status or None (frame not measured).
        estimate: the estimate after the step.
    """

    accepted: tuple[bool, ...]
    reasons: tuple[str, ...]
    observations: tuple[PoseObservation | None, ...]
    slip: tuple[SlipStatus | None, ...]
    estimate: ObjectEstimate


#: frames in a row whose normal force left the grip reference's tolerance before the
#: reference is dropped (one frame's force ratio scatters by 0.8-1.7 % at 5.6 N on a
#: line contact at the default preset's noise, so 5 % is a 3-6 sigma event on one
#: frame; the tolerance is at least ``measure.GRIP_FORCE_SIGMA`` times that scatter) [-]
GRIP_STALE_FRAMES = 3


class PinchEstimator:
    """Running estimate of a tool held between ``len(contexts)`` pads.

    Validated on the 1 mm pad (``eval pose``) and the 0.5 mm one. On a coarser pad a
    line contact about one taxel wide is blurred by the grid, and the tilt's error bar
    does not cover that: a 2 mm-pitch 8 x 8 pad of a user's read a hex key tilted 7 deg
    as 3.9 +- 0.2 deg, trusted (the COG offset stayed within its error bar).

    Args:
        contexts: one :class:`PadContext` per pad (gravity direction, view sign); the
            first pad is the reference view.
        class_name: catalogue name of the object (sets mass and μ), or None.
        mass: object mass [kg] (overrides the catalogue's).
        mu: friction coefficient for the slip test [-] (overrides the catalogue's;
            None and no class: no slip test).
        tares: one :class:`Tare` per pad, or None.
        crosstalk: sensor nearest-neighbour crosstalk fraction [-], in [0, 0.2] (the
            range of :class:`~tactile_grasp.sensor.FaultConfig` and ``perceive``).
        slip_kwargs: options of :class:`SlipDetector`.
        filter_kwargs: options of :class:`ObjectFilter`.
    """

    def __init__(
        self,
        contexts: Sequence[PadContext],
        *,
        class_name: str | None = None,
        mass: float | None = None,
        mu: float | None = None,
        tares: Sequence[Tare | None] | None = None,
        crosstalk: float = 0.0,
        slip_kwargs: dict | None = None,
        filter_kwargs: dict | None = None,
    ):
        self.contexts = tuple(contexts)
        if not self.contexts or not all(isinstance(c, PadContext) for c in self.contexts):
            raise InputError("contexts", contexts, "a non-empty sequence of PadContext")
        self.n_pads = len(self.contexts)
        if tares is None:
            tares = [None] * self.n_pads
        if len(tares) != self.n_pads:
            raise InputError("tares", len(tares), f"{self.n_pads} tares (one per pad)")
        for i, t in enumerate(tares):
            if t is not None and not isinstance(t, Tare):
                raise InputError(f"tares[{i}]", t, "a Tare (Tare.from_frames) or None")
        self.tares = tuple(tares)
        self._grip_misses = [0] * self.n_pads
        self._last_ref = [False] * self.n_pads  # the last frame's grip_referenced
        self._readings = ReadingLog("PinchEstimator")
        # this estimator's dead-taxel fill weights: its estimates depend on its own
        # frames only, not on what another estimator measured in the process before
        self._fills = fill_cache()
        self.crosstalk = check_range("crosstalk", crosstalk, 0.0, 0.2)  # as perceive()
        self._slip_kwargs = dict(slip_kwargs or {})
        self._noise: dict[str, float] = {}  # pad name -> reading_noise (check_reading)
        try:
            self.filter = ObjectFilter(None, **(filter_kwargs or {}))
            self._given_off_axis = (filter_kwargs or {}).get("cog_off_axis")
            # the caller's bound, which set_class narrows to the object's length
            self._max_offset = self.filter.max_offset
            SlipDetector(1.0, **self._slip_kwargs)  # unknown options fail here, by name
        except TypeError as exc:
            which = "filter_kwargs" if "ObjectFilter" in str(exc) else "slip_kwargs"
            given = filter_kwargs if which == "filter_kwargs" else slip_kwargs
            raise InputError(which, given, f"options of the estimator's parts ({exc})") from None
        self.mass: float | None = None
        self.mu: float | None = None
        self.detectors: tuple[SlipDetector, ...] = ()
        self.set_class(class_name, mass=mass, mu=mu)

    # ------------------------------------------------------------------------------
    def set_class(
        self, class_name: str | None, *, mass: float | None = None, mu: float | None = None
    ) -> None:
        """Set the object class (catalogue mass and μ) without resetting the filter."""
        cat_mass = cat_mu = None
        length = math.inf
        # the offset's model error: a catalogue tool's off-axis COG as the pads' common
        # error and a small floor per pad; an unknown geometry's 0.3 mm floor per pad
        off_axis, self._model_offset_std = 0.0, MODEL_OFFSET_STD
        if class_name is not None:
            from ..objects import OBJECT_NAMES, get_object

            # named as the caller's argument (get_object's own is "name")
            check_name("class_name", class_name, OBJECT_NAMES)
            obj = get_object(class_name)
            cat_mass = obj.mass
            cat_mu = float(obj.material.mu)
            length = float(obj.principal_length)
            off_axis, self._model_offset_std = cog_off_axis(obj), MODEL_OFFSET_STD_KNOWN
        if self._given_off_axis is not None:  # the caller's filter_kwargs decide
            off_axis = self._given_off_axis
        self.filter.cog_off_axis = off_axis
        self.mass = check_positive("mass", mass, "kg") if mass is not None else cat_mass
        self.mu = check_positive("mu", mu) if mu is not None else cat_mu
        self.filter.class_name = class_name
        self.filter.max_offset = min(self._max_offset, length)  # no COG lies farther
        if self.mu is not None:
            self.detectors = tuple(
                SlipDetector(self.mu, **self._slip_kwargs) for _ in range(self.n_pads)
            )
        else:
            self.detectors = ()

    def name_object(self, frame: Any, detector: Any = None, score_threshold: float = 0.5) -> str:
        """Name the object with the contact detector and set its class.

        Args:
            frame: a frame of the first pad.
            detector: a ``perception.detector.Detector`` (default: the shipped one).
            score_threshold: minimum detection score [-].

        Returns:
            The class name (the best-scoring detection).

        Raises:
            FrameRejectedError: no detection above the threshold.
        """
        if detector is None:
            from ..perception.detector import Detector

            detector = Detector.pretrained()
        det = detector.detect(frame).above(score_threshold)
        if len(det) == 0:
            raise FrameRejectedError(f"detector found no object above score {score_threshold}")
        name = det.names[0]
        self.set_class(name)
        return name

    # ------------------------------------------------------------------------------
    def measure(self, pad: int, frame: Any) -> ContactMeasurement:
        """Contact measurement of pad ``pad``'s frame (raises FrameRejectedError)."""
        return measure_contact(frame, self.tares[pad], crosstalk=self.crosstalk, fills=self._fills)

    def step(self, frames: Sequence[Any]) -> StepReport:
        """Process one frame per pad (None: no frame from that pad this step).

        The pads' frames are measured together (:func:`.measure.measure_contacts`),
        then each pad's slip test, observation and filter update run in pad order.

        Raises:
            InputError: a count of frames other than the pads'; a frame that is no
                ``TactileFrame`` (a bare force array has no pitch); a ``TactileFrame``
                that is no reading of its pad in N (beyond 10 times its range: a frame
                in mN; :func:`tactile_grasp.sensor.frame.check_reading`'s range test,
                as the planner and the detector check theirs). The sign is not
                checked here (about 5 us of the 90 us pad frame): a frame read with
                its sign flipped mostly finds "no contact", but noise taxels of a
                noisy one can read as contact and be fused (a README hold with every
                frame negated: 36 of 60 pad frames; the estimate came out untrusted).
                Check raw data once with
                :func:`tactile_grasp.sensor.frame.check_reading`, or use the
                planner, which does. A frame whose timestamp
                lies before its pad's previous frame's. A frame with the timestamp of
                its pad's previous frame is that reading again and is rejected
                ("repeated frame"; timestamp 0, the default, counts as none).
            OutOfRangeError: a ``mass`` whose weight share ``m·g/n_pads`` exceeds the
                shear all taxels of a frame's pad read at full scale (64 N on the
                16 x 16 pad): no reading holds that load (a mass given in g).
        """
        if isinstance(frames, (str, bytes, np.ndarray)) or not isinstance(frames, Sequence):
            raise InputError(
                "frames", type(frames).__name__, f"a sequence of {self.n_pads} frames (one per pad)"
            )
        frames = list(frames)
        if len(frames) != self.n_pads:
            raise InputError("frames", len(frames), f"{self.n_pads} frames (one per pad)")
        for i, fr in enumerate(frames):  # a bare force array failed on a "pitch=None"
            if fr is not None:  # this method has no pitch to give
                check_frame_type(f"frames[{i}]", fr)
        # a frame with its pad's previous timestamp is that reading again: rejected
        # (fused once); 0, the default, counts as no timestamp; one earlier raises
        repeated, stamps = set(), {}
        for i, fr in enumerate(frames):
            if fr is not None and hasattr(fr, "timestamp"):
                again, stamps[i] = self._readings.sort(f"frames[{i}]", i, fr)
                if again:
                    repeated.add(i)
        got = [i for i, fr in enumerate(frames) if fr is not None and i not in repeated]
        for i in got:  # a frame in mN is no reading (the sign: see the docstring)
            pad = getattr(frames[i], "pad", None)
            if pad is not None and hasattr(pad, "normal_range"):
                noise = self._noise.get(pad.name)
                if noise is None:
                    noise = self._noise[pad.name] = reading_noise(pad)
                check_reading(f"frames[{i}]", frames[i].forces, pad, noise, sign=False)
                if self.mass is not None:
                    self._check_load(pad)
        measured = dict(
            zip(
                got,
                measure_contacts(
                    [frames[i] for i in got],
                    [self.tares[i] for i in got],
                    crosstalk=self.crosstalk,
                    check_range=False,  # checked above, each frame named by its index
                    fills=self._fills,
                ),
            )
        )
        accepted, reasons, obs_out, slips = [], [], [], []
        for i, frame in enumerate(frames):
            ts = float(getattr(frame, "timestamp", 0.0)) if frame is not None else 0.0
            if frame is None or i in repeated:
                why = (
                    "dropped frame: no frame received"
                    if frame is None
                    else "repeated frame: the timestamp of the pad's previous frame"
                )
                self.filter.reject(why, timestamp=ts, pad=i)
                accepted.append(False)
                reasons.append(why)
                obs_out.append(None)
                slips.append(None)
                continue
            m = measured[i]
            if isinstance(m, FrameRejectedError):
                exc = m
                self.filter.reject(exc.reason, timestamp=ts, pad=i)
                accepted.append(False)
                reasons.append(exc.reason)
                obs_out.append(None)
                slips.append(None)
                continue
            t_i = self.tares[i]
            if t_i is not None and t_i.grip is not None:
                # the grip force changed (GRIP_STALE_FRAMES frames in a row outside the
                # tolerance, not one frame's noise): the reference is stale
                self._grip_misses[i] = 0 if m.grip_referenced else self._grip_misses[i] + 1
                if self._grip_misses[i] >= GRIP_STALE_FRAMES:
                    self._drop_grip(i)
            switched = m.grip_referenced != self._last_ref[i]
            self._last_ref[i] = m.grip_referenced
            if switched and self.detectors:
                # the shear's reference changed (a frame measured without the grip's,
                # or the first after it): not a change of the contact's shear field
                self.detectors[i].reset()
            status = self.detectors[i].update(m) if self.detectors else None
            slips.append(status)
            if status is not None and status.slipping and self.tares[i] is not None:
                self._drop_grip(i)  # the contact moved: the reference is stale
            if status is not None and (status.slipping or status.reason):
                why = f"slip: {status.reason}"
                self.filter.reject(why, timestamp=ts, pad=i)
                accepted.append(False)
                reasons.append(why)
                obs_out.append(None)
                continue
            try:
                ob = observe_pad(
                    m,
                    self.contexts[i],
                    mass=self.mass,
                    n_pads=self.n_pads,
                    model_offset_std=self._model_offset_std,
                )
            except FrameRejectedError as exc:
                self.filter.reject(exc.reason, timestamp=ts, pad=i)
                accepted.append(False)
                reasons.append(exc.reason)
                obs_out.append(None)
                continue
            ok = self.filter.update(ob, pad=i)
            accepted.append(ok)
            reasons.append("" if ok else self.filter.estimate.rejections[-1].reason)
            obs_out.append(ob)
        for i, ts in stamps.items():  # the readings are consumed: the step is done
            m = measured.get(i)
            if isinstance(m, FrameRejectedError) and m.reason.startswith("dropped frame"):
                continue  # too few valid taxels: no reading of that time was had
            self._readings.keep(i, ts)
        return fast_new(
            StepReport,
            {
                "accepted": tuple(accepted),
                "reasons": tuple(reasons),
                "observations": tuple(obs_out),
                "slip": tuple(slips),
                "estimate": self.filter.estimate,
            },
        )

    def set_grip_reference(self, frames: Sequence[Sequence[Any]], *, tilt: bool = True) -> None:
        """Measure the load's shear against each pad's pre-lift grip from now on.

        ``frames``: one sequence of frames per pad, read while the pads grip the object
        at the hold's grip force and its support still carries the weight
        (:meth:`.measure.Tare.with_grip`; needs the unloaded tares). The conforming
        traction of the pads wrapping the object, the same before and after the lift,
        then drops out of the torsion, and with it the error of filling it in at dead
        taxels. A pad's reference is dropped (its shear measured against the unloaded
        tare again) when it slips, when the normal force over the grip's contact leaves
        ``measure.GRIP_FORCE_TOL`` of the grip's (or ``measure.GRIP_FORCE_SIGMA`` times
        its noise, the larger) on ``GRIP_STALE_FRAMES`` frames in a row (a changed grip force; a single such frame is measured without it), and on
        a re-grasp (:meth:`regrasp`); take a new one before the next lift. Frames
        fused before and after are estimates of the same COG, with the larger static
        uncertainty of the unreferenced ones.

        ``tilt``: also fuse each pad's tilt from the grip frames' mean (``TactileFrame``
        s, whose pad gives the pitch, and a pad pose: ``PadContext.gravity_in_pad``;
        the contact the hold will have, its white noise that of ``len(frames[i])``
        frames; it enters the estimate with the pad's first hold frame:
        :meth:`.filter.ObjectFilter.update_tilt`). A noise-limited axis gains most:
        the screwdriver's fluted handle, a wide contact of low pressure contrast whose
        gradient axis scatters by 3-10° per frame (``eval pose`` seeds 7 / 13: tilt
        p95 1.27 / 1.06° -> 0.79 / 0.86°).

        Raises:
            InputError: no tare for a pad, a count of frame sets other than the pads',
                a ``TactileFrame`` that is no reading of its pad in N (a frame in mN,
                refused as :meth:`step` refuses it; before, the grip was taken and its
                reference silently dropped on the hold's first frames), or frames
                :meth:`~.measure.Tare.with_grip` refuses.
        """
        sets = [list(fs) for fs in frames]
        if len(sets) != self.n_pads:
            raise InputError("frames", len(sets), f"{self.n_pads} frame sequences (one per pad)")
        for i, fs in enumerate(sets):  # a frame in mN is no reading, as in step()
            for j, fr in enumerate(fs):
                pad = getattr(fr, "pad", None)
                if pad is not None and hasattr(pad, "normal_range"):
                    noise = self._noise.get(pad.name)
                    if noise is None:
                        noise = self._noise[pad.name] = reading_noise(pad)
                    check_reading(f"frames[{i}][{j}]", fr.forces, pad, noise, sign=False)
        for i, t in enumerate(self.tares):
            if t is None:
                raise InputError(
                    f"tares[{i}]", None, "an unloaded tare for every pad before a grip reference"
                )
        plain = self.tares
        self.tares = tuple(t.with_grip(fs) for t, fs in zip(self.tares, sets))
        self._grip_misses = [0] * self.n_pads
        if tilt:
            for i, (fs, g, t) in enumerate(zip(sets, self.tares, plain)):
                self._grip_tilt(i, g, t, getattr(fs[0], "pad", None))
        for d in self.detectors:
            d.reset()  # the shear is measured from a new reference

    def _grip_tilt(self, pad: int, grip: Tare, tare: Tare, pad_model: Any) -> None:
        """Fuse the tilt of pad ``pad``'s grip frames' mean, as ``grip`` (its grip
        reference) holds it, measured against the unloaded ``tare``."""
        if pad_model is None or self.contexts[pad].gravity_in_pad is None:
            # raw arrays: no pitch to measure them with; no pad pose: the grip's shear
            # is not gravity's (the support carries the weight), so no tilt from it
            return
        normal = grip.grip_load + tare.offset[..., 2]  # the grip frames' mean reading
        mean = np.concatenate([grip.grip, normal[..., None]], axis=-1)
        try:
            m = measure_contact(
                mean,
                tare,
                pitch=pad_model.pitch,
                noise_std=np.asarray(tare.noise_std) / np.sqrt(grip.grip_frames),
                crosstalk=self.crosstalk,
                fills=self._fills,
            )
            ob = observe_pad(m, self.contexts[pad], mass=self.mass, n_pads=self.n_pads)
        except FrameRejectedError:
            return  # no contact or no gravity direction: nothing to fuse
        white = float(ob.covariance[0, 0]) - float(ob.bias_covariance[0, 0])
        if white > 0.0:
            self.filter.update_tilt(ob.tilt, white, pad=pad)

    def _check_load(self, pad: Any) -> None:
        """Refuse a mass whose weight share no reading of ``pad`` can hold: beyond the
        shear its taxels read at full scale, all of them together (a mass in g: 18.7
        for the 18.7 g hex key read a 12 mm offset as 0.012 mm, trusted)."""
        load = self.mass * GRAVITY / self.n_pads
        cap = pad.rows * pad.cols * pad.shear_range
        if load > cap:
            raise OutOfRangeError(
                "mass",
                self.mass,
                f"a mass in kg whose weight share the pads can read ({load:.4g} N on each "
                f"of {self.n_pads} pads; pad '{pad.name}' reads at most {cap:.4g} N of "
                f"shear, {pad.rows} x {pad.cols} taxels at {pad.shear_range:g} N)",
                "given in g?",
            )

    def _drop_grip(self, pad: int) -> None:
        self._grip_misses[pad] = 0
        t = self.tares[pad]
        if t is not None and t.grip is not None:
            tares = list(self.tares)
            tares[pad] = t.without_grip()
            self.tares = tuple(tares)

    @property
    def grip_referenced(self) -> bool:
        """Whether the shear is measured against pre-lift grip references."""
        return any(t is not None and t.grip is not None for t in self.tares)

    def regrasp(self, delta: float, delta_std: float = 0.0, **kwargs: Any) -> None:
        """A re-grasp moved the grasp point by ``delta`` [m] along the estimate's axis.

        The slip detectors' shear references are reset (a new contact), and so are the
        grip references (:meth:`set_grip_reference` takes new ones before the lift).
        """
        self.filter.shift(delta, delta_std, **kwargs)
        self.tares = tuple(None if t is None else t.without_grip() for t in self.tares)
        for d in self.detectors:
            d.reset()

    @property
    def estimate(self) -> ObjectEstimate:
        """The current :class:`ObjectEstimate`."""
        return self.filter.estimate
