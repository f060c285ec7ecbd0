"""Calibration and temperature compensation of a tactile sensor.

Procedure (:func:`calibrate`), as on a calibration rig with a climate chamber: at
each of a few temperatures, known per-taxel force vectors (a no-load tare and random
loads within ``load_fraction`` of full scale, drawn from ``seed``) are applied and
read ``repeats`` times. For every taxel and axis the linear model

    m = o + o_T·ΔT + (g + g_T·ΔT)·(f + c·n),        ΔT = T - T_cal

is fitted by least squares (offset ``o`` [N], offset temperature coefficient ``o_T``
[N/K], gain ``g`` [-] and gain temperature coefficient ``g_T`` [1/K] relative to the
unit input; ``n`` the known loads of the taxel's four neighbours on that axis, summed,
and ``c`` the pad's crosstalk). ``c`` comes first, as the median over the taxels of
each one's n coefficient over its gain in a fit with ``n`` and ``ΔT·n`` free; left
out, the crosstalk went into the offsets, the neighbours' mean normal load not being
zero. Taxels are flagged

- **dead** when they read NaN (driver flag) or do not respond to load
  (``|g| < min_gain`` on any axis: stuck at zero);
- **shorted** when two 4-neighbours read identical values over every calibration
  frame (their signals are one).

:meth:`Calibration.compensate` inverts the model at the frame's temperature,
``f̂ = (m - o - o_T·ΔT) / (g + g_T·ΔT)``, and writes NaN into flagged taxels (they
carry no usable information). It needs the pad temperature, which the frame carries
(a thermistor on the pad). Saturated readings are kept (and stay flagged).

Assumptions: the sensor is linear in load at fixed temperature and its gain and offset
vary linearly with temperature over the calibrated range; the crosstalk is nearest-
neighbour, as the sensor model's; it is fitted (``Calibration.crosstalk``) but not
inverted by :meth:`Calibration.compensate` (static and small, it remains as error
under a contact, none on an unloaded pad); drift after calibration is not
removed (re-tare with :meth:`Calibration.retare` at no load).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from .._arrays import grow4
from .._checks import as_array, as_finite_float, check_int, check_positive, check_range, check_seed
from ..exceptions import InputError
from .faults import TactileSensor, _neighbour_sum
from .frame import TEMPERATURE_RANGE, TactileFrame
from .pad import TactilePad

__all__ = ["Calibration", "calibrate", "compensation_error"]


@dataclass(frozen=True, eq=False)
class Calibration:
    """Per-taxel, per-axis linear temperature model of a sensor.

    Attributes:
        pad: the calibrated pad.
        reference_temperature: calibration temperature T_cal [K].
        offset: (rows, cols, 3) offset o at T_cal [N].
        offset_tc: (rows, cols, 3) offset temperature coefficient o_T [N/K].
        gain: (rows, cols, 3) gain g at T_cal [-].
        gain_tc: (rows, cols, 3) gain temperature coefficient g_T [1/K].
        dead: (rows, cols) bool, dead taxels.
        shorted: (rows, cols) bool, taxels in a shorted pair.
        residual_rms: (3,) RMS fit residual per axis over usable taxels [N].
        temperatures: calibration temperatures [K].
        crosstalk: the fitted fraction of each 4-neighbour's force a taxel reads [-]
            (median over the usable taxels whose 4-neighbours on the pad are usable;
            NaN: none, or too few loads and temperatures to tell it from the gain,
            e.g. ``n_loads=1`` at fewer than four temperatures: fitted as 0).
            Fitted so that it does not bias the offsets; :meth:`compensate` does not
            invert it (``tactile_grasp.perception.remove_crosstalk`` does, given it).
    """

    pad: TactilePad
    reference_temperature: float
    offset: np.ndarray
    offset_tc: np.ndarray
    gain: np.ndarray
    gain_tc: np.ndarray
    dead: np.ndarray
    shorted: np.ndarray
    residual_rms: np.ndarray
    temperatures: tuple[float, ...]
    crosstalk: float = float("nan")

    @property
    def usable(self) -> np.ndarray:
        """(rows, cols) bool, taxels neither dead nor shorted."""
        return ~(self.dead | self.shorted)

    def compensate(self, frame: TactileFrame) -> TactileFrame:
        """Offset-, gain- and temperature-compensated copy of a measured ``frame``."""
        if not isinstance(frame, TactileFrame):
            raise InputError("frame", frame, "a TactileFrame")
        if frame.pad != self.pad:
            raise InputError("frame", frame.pad.name, f"a frame of pad {self.pad.name!r}")
        if frame.meta.get("compensated"):  # twice would divide the gains in again
            raise InputError("frame", "<a compensated frame>", "a raw frame of the sensor")
        dT = frame.temperature - self.reference_temperature
        g = self.gain + self.gain_tc * dT
        with np.errstate(invalid="ignore", divide="ignore"):
            f = (frame.forces - self.offset - self.offset_tc * dT) / g
        f[~self.usable] = np.nan
        meta = dict(frame.meta)
        meta["compensated"] = True
        return frame.with_forces(f, saturated=frame.saturated, meta=meta)

    def retare(self, frame: TactileFrame) -> Calibration:
        """A calibration whose offsets are re-zeroed on a no-load raw ``frame``."""
        if not isinstance(frame, TactileFrame):
            raise InputError("frame", frame, "a TactileFrame")
        if frame.pad != self.pad:
            raise InputError("frame", frame.pad.name, f"a frame of pad {self.pad.name!r}")
        if frame.meta.get("compensated"):
            raise InputError("frame", "<a compensated frame>", "a raw frame of the sensor")
        dT = frame.temperature - self.reference_temperature
        new_offset = np.where(
            np.isfinite(frame.forces), frame.forces - self.offset_tc * dT, self.offset
        )
        return replace(self, offset=new_offset)


def _random_loads(pad: TactilePad, rng: np.random.Generator, n: int, fraction: float):
    fs = pad.full_scale
    shape = (n, pad.rows, pad.cols, 3)
    u = rng.uniform(-1.0, 1.0, shape)
    u[..., 2] = 0.5 * (u[..., 2] + 1.0)  # normal in [0, 1]
    return fraction * fs * u


def calibrate(
    sensor: TactileSensor,
    *,
    temperatures: tuple[float, ...] | None = None,
    n_loads: int = 12,
    repeats: int = 3,
    load_fraction: float = 0.6,
    min_gain: float = 0.2,
    start_time: float = 0.0,
    frame_interval: float = 0.01,
    seed: int = 0,
) -> Calibration:
    """Run the calibration procedure on a (simulated) sensor.

    Args:
        sensor: the sensor to calibrate (its drift state advances).
        temperatures: chamber temperatures [K] (>= 2 distinct, each in
            ``TEMPERATURE_RANGE``: 20 is no 20 degC); default
            ``T_ref + (-10, 0, 10, 20, 30)`` K with ``T_ref`` the sensor's reference;
            ``T_cal`` is the second entry of three or more (the default's ``T_ref``),
            the first of two.
        n_loads: random known loads per temperature (plus one no-load tare).
        repeats: readings per load (averaging the noise).
        load_fraction: loads within this fraction of full scale (normal in
            ``[0, load_fraction·FS]``, shear in ``±load_fraction·FS``).
        min_gain: taxels with a fitted gain below this on any axis are dead [-], in
            (0, 1).
        start_time: timestamp of the first reading [s], not before the sensor's last
            reading (a second calibration of one sensor starts after the first).
        frame_interval: time between readings [s].
        seed: seed of the known loads.
    """
    if not isinstance(sensor, TactileSensor):
        raise InputError("sensor", sensor, "a TactileSensor")
    pad = sensor.pad
    t_ref = sensor.faults.reference_temperature
    if temperatures is None:
        temperatures = tuple(t_ref + d for d in (-10.0, 0.0, 10.0, 20.0, 30.0))
        t_cal = t_ref
    else:
        temps = as_array("temperatures", temperatures, (None,))
        lo, hi = TEMPERATURE_RANGE
        if len(np.unique(temps)) < 2 or np.any(temps < lo) or np.any(temps > hi):
            raise InputError(
                "temperatures",
                temperatures,
                f"at least 2 distinct temperatures in [{lo:g}, {hi:g}] K (kelvin, not degC)",
            )
        temperatures = tuple(float(t) for t in temps)
        t_cal = temperatures[1] if len(temperatures) > 2 else temperatures[0]
    check_int("n_loads", n_loads, 1, "known loads per temperature")
    check_int("repeats", repeats, 1, "readings per load")
    load_fraction = check_range("load_fraction", load_fraction, 0.0, 1.0, inclusive=False)
    min_gain = check_range("min_gain", min_gain, 0.0, 1.0, inclusive=False)
    check_positive("frame_interval", frame_interval, "s")
    start_time = as_finite_float("start_time", start_time)
    last = sensor.last_timestamp
    if last is not None and start_time < last:
        raise InputError(
            "start_time",
            start_time,
            f"a time >= the sensor's last reading, {last:g} s (calibrate(sensor, "
            f"start_time={last + frame_interval:g}) calibrates it again)",
        )
    rng = np.random.default_rng(check_seed("seed", seed, allow_none=True))
    inputs, readings, dts = [], [], []
    t = float(start_time)
    for T in temperatures:
        loads = np.concatenate(
            [np.zeros((1, pad.rows, pad.cols, 3)), _random_loads(pad, rng, n_loads, load_fraction)]
        )
        for f in loads:
            for _ in range(repeats):
                m, _ = sensor.measure(f, T, t)
                t += frame_interval
                inputs.append(f)
                readings.append(m)
                dts.append(T - t_cal)
    F = np.asarray(inputs)  # (K, rows, cols, 3)
    M = np.asarray(readings)
    dT = np.asarray(dts)[:, None, None, None] * np.ones_like(F)
    nan_taxel = np.isnan(M).any(axis=(0, 3))
    Mz = np.where(np.isnan(M), 0.0, M)
    same_x = np.all(Mz[:, :, 1:] == Mz[:, :, :-1], axis=(0, 3))
    same_y = np.all(Mz[:, 1:] == Mz[:, :-1], axis=(0, 3))
    # the known loads of each taxel's 4-neighbours, same axis (zero beyond the border):
    # the crosstalk's input. Left out, it went into the offsets (the neighbours' mean
    # normal load times 4c: an unloaded pad read -4 mN a taxel after compensation,
    # -0.96 N over the default sensor's 16 x 16 pad at 1 % crosstalk).
    Nb = np.moveaxis(_neighbour_sum(np.moveaxis(F, 0, 2)), 2, 0)  # taxel axes first
    one = np.ones_like(F)
    # 1. [1, ΔT, f, ΔT·f, n, ΔT·n]: exact under the sensor model, m = g(T)·(f + c·n) + o(T);
    # the n coefficient over the gain is the taxel's crosstalk c
    coef, _, rank = _least_squares(
        np.stack([one, dT, F, dT * F, Nb, dT * Nb], axis=-1), Mz, rank=True
    )
    usable = ~(nan_taxel | (np.abs(coef[..., 2]) < min_gain).any(axis=-1))
    usable &= ~_shorted(same_x, same_y, ~usable)
    # too few loads and temperatures (n_loads=1 at two or three) leave the six columns
    # dependent: the n coefficient is then arbitrary (an ideal sensor fitted c = -0.16)
    usable &= (rank == 6).all(axis=-1)
    inner = usable & ~grow4(~usable)  # taxels whose (in-pad) 4-neighbours are usable too
    crosstalk = (
        float(np.median(coef[inner][..., 4] / coef[inner][..., 2])) if inner.any() else np.nan
    )
    # 2. one c for the pad (the model's: static and symmetric; the median keeps each
    # taxel's noisy share out), and [1, ΔT, f + c·n, ΔT·(f + c·n)] as before: a free
    # ΔT·n column would double the spread of o_T (n's mean correlates it with ΔT)
    Fc = F + (0.0 if np.isnan(crosstalk) else crosstalk) * Nb
    coef, resid, _ = _least_squares(np.stack([one, dT, Fc, dT * Fc], axis=-1), Mz)
    offset, offset_tc, gain, gain_tc = (coef[..., i] for i in range(4))
    stuck = (np.abs(gain) < min_gain).any(axis=-1)
    dead = nan_taxel | stuck
    shorted = _shorted(same_x, same_y, dead)
    usable = ~(dead | shorted)
    if usable.any():
        rms = np.sqrt(np.mean(resid[:, usable] ** 2, axis=(0, 1)))
    else:
        rms = np.full(3, np.nan)
    safe_gain = np.where(np.abs(gain) < min_gain, 1.0, gain)
    return Calibration(
        pad=pad,
        reference_temperature=float(t_cal),
        offset=offset,
        offset_tc=offset_tc,
        gain=safe_gain,
        gain_tc=gain_tc,
        dead=dead,
        shorted=shorted,
        residual_rms=rms,
        temperatures=tuple(float(x) for x in temperatures),
        crosstalk=crosstalk,
    )


def _least_squares(
    X: np.ndarray, M: np.ndarray, *, rank: bool = False
) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """Per taxel-axis least squares of readings ``M`` (K, r, c, 3) on the design ``X``
    (K, r, c, 3, P), by batched P x P normal equations: (coefficients, residuals, and
    with ``rank`` the (r, c, 3) rank of each design, P where it determines them all)."""
    A = np.einsum("kijap,kijaq->ijapq", X, X)
    ranks = np.linalg.matrix_rank(A, hermitian=True) if rank else None
    b = np.einsum("kijap,kija->ijap", X, M)
    A = A + 1e-12 * np.eye(X.shape[-1]) * np.trace(A, axis1=-2, axis2=-1)[..., None, None]
    coef = np.linalg.solve(A, b[..., None])[..., 0]
    return coef, M - np.einsum("kijap,ijap->kija", X, coef), ranks


def _shorted(same_x: np.ndarray, same_y: np.ndarray, dead: np.ndarray) -> np.ndarray:
    """Taxels in a 4-neighbour pair of live taxels that read identically throughout
    (``same_x``: each with its right neighbour, ``same_y``: with the one below)."""
    same_x = same_x & ~dead[:, 1:] & ~dead[:, :-1]
    same_y = same_y & ~dead[1:] & ~dead[:-1]
    shorted = np.zeros(dead.shape, bool)
    shorted[:, 1:] |= same_x
    shorted[:, :-1] |= same_x
    shorted[1:] |= same_y
    shorted[:-1] |= same_y
    return shorted


def compensation_error(
    calibration: Calibration, measured: TactileFrame, truth_forces: np.ndarray
) -> float:
    """RMS error [N] of the compensated ``measured`` frame against ideal forces.

    Over usable, unsaturated taxels and all three axes.
    """
    f = as_array("truth_forces", truth_forces, (calibration.pad.rows, calibration.pad.cols, 3))
    comp = calibration.compensate(measured)
    ok = calibration.usable & ~measured.saturated & np.isfinite(comp.forces).all(axis=-1)
    if not ok.any():
        return float("nan")
    return float(np.sqrt(np.mean((comp.forces[ok] - f[ok]) ** 2)))
