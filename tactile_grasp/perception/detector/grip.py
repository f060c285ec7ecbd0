"""A grasp's pre-lift grip evidence for the detector: :class:`GripMean`.

A pick-up closes the pads on the tool while its support still carries the weight, and
only then lifts. The frames it reads in between (the *grip frames*) hold the contact
without the weight's shear or torsion; their mean, less the unloaded pad's mean (the
*tare*), is a quiet picture of the contact: the white noise falls as
``sqrt(1 / grip_frames + 1 / tare_frames)`` and the static offsets cancel.
:meth:`~.detector.Detector.detect` takes it as ``grip=`` and tells a hex key from a
Torx key from it (``detector.py``, module docstring).

The pose estimator keeps the same record as its grip reference
(:meth:`tactile_grasp.estimation.Tare.with_grip`); :meth:`GripMean.of` reads one, so a
pick-up that set one passes it on as it is (``grip=estimator.tares[pad]``).

Assumptions: the tare and grip frames are of one sensor, read shortly one after the
other (the offsets' drift between them is below the noise: 0.1 % of full scale per
square-root second in the ``default`` preset), at one temperature, and the grip frames
are of the same grasp as the frame to be named (a re-grasp changes the contact).
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

import numpy as np

from tactile_grasp._arrays import unloaded_mean, valid_mean
from tactile_grasp.exceptions import InputError

__all__ = ["GripMean"]


#: The grip frames must show a contact: their mean normal force above the tare,
#: summed over the valid taxels, above this many standard deviations of that sum's
#: white noise [-] (the estimator's ``Tare.with_grip`` default).
MIN_LOAD_SIGMAS = 10.0


def _stack(name: str, frames: Iterable[Any], shape: tuple | None) -> np.ndarray:
    arrs = []
    for i, f in enumerate(frames):
        try:
            arrs.append(np.asarray(getattr(f, "forces", f), dtype=float))
        except (TypeError, ValueError):
            raise InputError(
                f"{name}[{i}]", f"<{type(f).__name__}>", "a (rows, cols, 3) array of forces [N]"
            ) from None
    if len(arrs) < 2:
        raise InputError(name, len(arrs), "at least 2 frames")
    want = arrs[0].shape if shape is None else shape
    if len(want) != 3 or want[-1] != 3:
        raise InputError(name, want, "frames of shape (rows, cols, 3)")
    for a in arrs:
        if a.shape != want:
            raise InputError(name, a.shape, f"frames of shape {want}")
    stack = np.stack(arrs)
    if np.isinf(stack).any():
        raise InputError(name, "<inf values>", "finite readings or NaN")
    return stack


@dataclass(frozen=True, eq=False)
class GripMean:
    """The tared mean of a grasp's grip frames (module docstring).

    Attributes:
        forces: (rows, cols, 3) the grip frames' mean less the tare's [N] (NaN where the
            tare's mean is, and at the taxels valid in fewer than half the grip frames).
        noise_std: (3,) white-noise standard deviation of ``forces`` per axis
            (fx, fy, fn) [N]: the tare's measured noise times
            ``sqrt(1 / grip_frames + 1 / tare_frames)``.
        grip_frames: grip frames averaged [-].
        tare_frames: unloaded frames averaged [-].
    """

    forces: np.ndarray
    noise_std: np.ndarray
    grip_frames: int
    tare_frames: int

    def __post_init__(self) -> None:
        f = np.array(self.forces, dtype=float)
        if f.ndim != 3 or f.shape[-1] != 3:
            raise InputError("forces", f.shape, "a (rows, cols, 3) mean of forces [N]")
        if np.isinf(f).any():
            raise InputError("forces", "<inf values>", "finite forces or NaN")
        sd = np.array(self.noise_std, dtype=float)
        if sd.shape != (3,) or not np.all(np.isfinite(sd) & (sd >= 0.0)):
            raise InputError("noise_std", sd.tolist(), "three finite standard deviations >= 0 [N]")
        for name in ("grip_frames", "tare_frames"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 1:
                raise InputError(name, v, "a number of frames >= 1")
        f.setflags(write=False)
        sd.setflags(write=False)
        object.__setattr__(self, "forces", f)
        object.__setattr__(self, "noise_std", sd)
        object.__setattr__(self, "grip_frames", int(self.grip_frames))
        object.__setattr__(self, "tare_frames", int(self.tare_frames))

    @classmethod
    def from_frames(cls, tare_frames: Iterable[Any], grip_frames: Iterable[Any]) -> GripMean:
        """From raw readings (``TactileFrame`` s or (rows, cols, 3) arrays [N]): the pad
        unloaded, then gripping the object before the lift.

        The tare is the per-taxel mean of the unloaded frames (a taxel NaN in one of
        them is invalid), its noise the square root of the median over the valid taxels
        of their per-axis sample variance; a grip taxel's value is the mean of the
        frames it read validly, invalid when that is fewer than half of them; the grip
        frames must show a contact (``MIN_LOAD_SIGMAS``). These are the estimator's
        rules (:meth:`tactile_grasp.estimation.Tare.from_frames`, ``with_grip``), which
        give the same record for the frames they accept; unlike ``Tare.from_frames``
        this does not check that the unloaded frames are unloaded (it knows no full
        scale).

        Raises:
            InputError: fewer than two frames of either kind, shapes that differ, frames
                that are not arrays of numbers, inf readings, no taxel valid in the
                tare, or grip frames that show no contact.
        """
        tare = _stack("tare_frames", tare_frames, None)
        grip = _stack("grip_frames", grip_frames, tare.shape[1:])
        offset, _, noise = unloaded_mean(tare)
        if noise is None:
            raise InputError("tare_frames", "<all NaN>", "frames with valid taxels")
        forces = valid_mean(grip, 0.5) - offset
        load = forces[..., 2]
        good = np.isfinite(load)
        total = float(load[good].sum())
        sd = float(noise[2]) * math.sqrt(np.count_nonzero(good) / grip.shape[0])
        if not total > MIN_LOAD_SIGMAS * sd:
            raise InputError(
                "grip_frames",
                f"<normal force {total:.3g} N above the tare>",
                f"frames of the pad gripping the object: more than {MIN_LOAD_SIGMAS:g} x "
                f"the {sd:.3g} N noise of their summed normal force",
            )
        return cls._made(forces, noise, grip.shape[0], tare.shape[0])

    @classmethod
    def of(cls, grip: Any, name: str = "grip") -> GripMean:
        """``grip`` itself, or the record of an estimator's grip reference (an object
        with the :class:`tactile_grasp.estimation.Tare` fields ``offset``,
        ``noise_std``, ``n_frames``, ``grip``, ``grip_load`` and ``grip_frames``, the
        grip set), or an InputError naming ``name``."""
        if isinstance(grip, cls):
            return grip
        fields = ("offset", "noise_std", "n_frames", "grip", "grip_load", "grip_frames")
        if not all(hasattr(grip, f) for f in fields) or (
            grip.grip is not None and grip.grip_load is None
        ):
            raise InputError(
                name,
                f"<{type(grip).__name__}>",
                "a GripMean (GripMean.from_frames(unloaded, gripping)) or a Tare with a "
                "grip reference (Tare.from_frames(unloaded).with_grip(gripping))",
            )
        if grip.grip is None:
            raise InputError(
                name, "<Tare without a grip>", "a Tare with a grip reference (with_grip)"
            )
        offset = np.asarray(grip.offset, dtype=float)
        shear = np.asarray(grip.grip, dtype=float) - offset[..., :2]
        forces = np.concatenate([shear, np.asarray(grip.grip_load, dtype=float)[..., None]], -1)
        return cls._made(forces, grip.noise_std, int(grip.grip_frames), int(grip.n_frames))

    @classmethod
    def _made(cls, forces, tare_noise, grip_frames: int, tare_frames: int) -> GripMean:
        std = np.asarray(tare_noise, dtype=float) * math.sqrt(1.0 / grip_frames + 1.0 / tare_frames)
        return cls(forces, std, int(grip_frames), int(tare_frames))
