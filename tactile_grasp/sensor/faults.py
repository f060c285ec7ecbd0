"""Sensor non-idealities: :class:`FaultConfig` and the stateful :class:`TactileSensor`.

A :class:`TactileSensor` turns ideal (physically simulated) frames into measured ones.
It draws, once and from its seed, a per-taxel realisation of the faults (which taxels
are dead or shorted, offsets, gains, temperature coefficients) and keeps the offset
drift state between reads. Per taxel ``i`` and axis ``a`` (x, y, n), with full scale
``FS_a`` (the pad's shear / normal range) and ``ΔT = T - T_ref``, the reading is

    m = clip( g_i(T)·(f_i + c·Σ_{j∈N4(i)} f_j) + o_i(T, t) + σ·FS_a·ε , ±FS_a )
    g_i(T) = (1 + γ_i)·(1 + β_i·ΔT),     o_i(T, t) = FS_a·(o_i + α_i·ΔT) + d_i(t)

with crosstalk ``c`` to the four neighbours (zero beyond the border), static gain
error ``γ_i ~ N(0, gain_std)``, gain temperature coefficient
``β_i ~ N(temp_gain_mean, temp_gain_std)`` [1/K], static offset
``o_i ~ N(0, offset_std)``, offset temperature coefficient ``α_i ~ N(0, temp_offset_std)``
[1/K] (fractions of full scale), a random-walk drift ``d_i(t)`` with
``d_i(t+Δt) = d_i(t) + drift_rate·FS_a·sqrt(Δt)·ε`` and white noise of ``σ = noise``
of full scale. Then shorted pairs (4-neighbour pairs) both read the mean of the two
signals, and dead taxels read NaN (``dead_mode="nan"``: the driver flags them) or 0
on all axes (``dead_mode="zero"``: stuck, unflagged). Saturation clips every axis at
its full scale and is recorded in ``frame.saturated`` (never silent).

Assumptions: linear transduction (gain and offset per taxel and axis), linear
temperature dependence of both around ``T_ref``; crosstalk is static, symmetric and
nearest-neighbour (mechanical spreading in the elastomer and electrical coupling);
noise is white, Gaussian and independent between taxels and axes.

Presets (``FAULT_PRESETS``): ``"none"`` (ideal), ``"default"`` (2 % FS noise, 5 % dead
taxels flagged NaN, temperature effects on, 1 % crosstalk, small offset/gain spread
and drift; the closed-loop issue uses exactly this), ``"harsh"`` (5 % noise, 10 % dead
taxels stuck at 0, 4 % crosstalk, 2 % of taxels shorted, stronger temperature and
drift effects).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, replace
from typing import Any

import numpy as np

from .._arrays import neighbour_sum as _neighbour_sum
from .._checks import (
    as_array,
    as_finite_float,
    check_flag,
    check_name,
    check_nonnegative,
    check_range,
    check_seed,
)
from ..exceptions import InputError, OutOfRangeError
from .frame import TEMPERATURE_RANGE, TactileFrame
from .pad import TactilePad, get_pad

__all__ = ["FaultConfig", "FAULT_PRESETS", "get_faults", "TactileSensor"]

_DEAD_MODES = ("nan", "zero")


@dataclass(frozen=True)
class FaultConfig:
    """Switchable sensor non-idealities (fractions are of the per-axis full scale).

    ``noise``, ``offset_std`` and ``gain_std`` are fractions in [0, 1) (2 for 2 % is
    refused); the temperature coefficients lie within 0.05 per kelvin.

    Attributes:
        noise: white-noise standard deviation, fraction of full scale [-].
        crosstalk: fraction of each 4-neighbour's force added to a taxel [-].
        saturation: clip readings at the per-taxel range (recorded in ``saturated``).
        dead_fraction: fraction of taxels that are dead [-].
        dead_mode: ``"nan"`` (flagged by the driver) or ``"zero"`` (stuck at 0).
        shorted_fraction: fraction of taxels in shorted neighbour pairs [-].
        offset_std: static offset spread at ``reference_temperature``, fraction FS [-].
        gain_std: static relative gain spread [-].
        drift_rate: offset random walk, fraction FS per sqrt(second) [1/sqrt(s)].
        temp_offset_std: spread of the offset temperature coefficient, fraction FS per
            kelvin [1/K].
        temp_gain_mean: mean relative gain temperature coefficient [1/K].
        temp_gain_std: spread of the relative gain temperature coefficient [1/K].
        reference_temperature: temperature at which the temperature terms vanish [K], in
            ``TEMPERATURE_RANGE`` (200-400 K: 20 is no 20 degC).
    """

    noise: float = 0.0
    crosstalk: float = 0.0
    saturation: bool = True
    dead_fraction: float = 0.0
    dead_mode: str = "nan"
    shorted_fraction: float = 0.0
    offset_std: float = 0.0
    gain_std: float = 0.0
    drift_rate: float = 0.0
    temp_offset_std: float = 0.0
    temp_gain_mean: float = 0.0
    temp_gain_std: float = 0.0
    reference_temperature: float = 293.15

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        for name in ("noise", "offset_std", "gain_std"):
            # fractions (of full scale; the gain's relative): 1 is an error as large as
            # the whole range, and 2 for 2 % a percentage (the CLI's --noise: [0, 1))
            value = check_nonnegative(name, getattr(self, name))
            if value >= 1.0:
                hint = f"a percentage? {value:g} % = {value / 100:g}" if value < 100 else ""
                raise OutOfRangeError(name, getattr(self, name), "a fraction in [0, 1)", hint)
            set_(self, name, value)
        set_(self, "drift_rate", check_nonnegative("drift_rate", self.drift_rate))
        for name in ("temp_offset_std", "temp_gain_std"):  # temp_gain_mean's bound
            set_(self, name, check_range(name, getattr(self, name), 0.0, 0.05, unit="1/K"))
        set_(self, "crosstalk", check_range("crosstalk", self.crosstalk, 0.0, 0.2))
        set_(self, "dead_fraction", check_range("dead_fraction", self.dead_fraction, 0.0, 1.0))
        set_(
            self,
            "shorted_fraction",
            check_range("shorted_fraction", self.shorted_fraction, 0.0, 1.0),
        )
        set_(
            self,
            "temp_gain_mean",
            check_range("temp_gain_mean", self.temp_gain_mean, -0.05, 0.05, unit="1/K"),
        )
        # in kelvin, in the range frames and readings are taken at: 20 (a room
        # temperature in degC) put every reading 273 K off its reference
        t_ref = as_finite_float("reference_temperature", self.reference_temperature)
        lo, hi = TEMPERATURE_RANGE
        if not lo <= t_ref <= hi:
            raise OutOfRangeError(
                "reference_temperature",
                self.reference_temperature,
                f"a temperature in K in [{lo:g}, {hi:g}] (TEMPERATURE_RANGE)",
                f"in degC? {t_ref:g} degC = {t_ref + 273.15:g} K" if -60 <= t_ref <= 120 else "",
            )
        set_(self, "reference_temperature", t_ref)
        check_name("dead_mode", self.dead_mode, _DEAD_MODES)
        check_flag("saturation", self.saturation)

    @property
    def additive_std(self) -> float:
        """The additive error of one untared reading at the reference temperature, white
        noise and static offset spread together, ``hypot(noise, offset_std)`` [full
        scale]: what a single-frame model (the detector's gate, the line verifier's
        weights) takes as its noise."""
        return math.hypot(self.noise, self.offset_std)

    @property
    def temperature_effects(self) -> bool:
        """Whether any temperature term is on."""
        return bool(self.temp_offset_std or self.temp_gain_mean or self.temp_gain_std)

    def with_(self, **changes: Any) -> FaultConfig:
        """A copy with some switches changed."""
        return replace(self, **changes)

    def to_dict(self) -> dict:
        return asdict(self)


FAULT_PRESETS: dict[str, FaultConfig] = {
    "none": FaultConfig(saturation=True),
    "default": FaultConfig(
        noise=0.02,
        crosstalk=0.01,
        dead_fraction=0.05,
        dead_mode="nan",
        offset_std=0.01,
        gain_std=0.03,
        drift_rate=0.001,
        temp_offset_std=0.003,
        temp_gain_mean=-0.002,
        temp_gain_std=0.001,
    ),
    "harsh": FaultConfig(
        noise=0.05,
        crosstalk=0.04,
        dead_fraction=0.10,
        dead_mode="zero",
        shorted_fraction=0.02,
        offset_std=0.03,
        gain_std=0.08,
        drift_rate=0.005,
        temp_offset_std=0.006,
        temp_gain_mean=-0.004,
        temp_gain_std=0.002,
    ),
}


def get_faults(faults: str | FaultConfig | None) -> FaultConfig:
    """A :class:`FaultConfig` from a preset name (``None`` means ``"none"``)."""
    if faults is None:
        return FAULT_PRESETS["none"]
    if isinstance(faults, FaultConfig):
        return faults
    check_name("faults", faults, FAULT_PRESETS)
    return FAULT_PRESETS[faults]


class TactileSensor:
    """A pad with one seeded realisation of its faults and its drift state.

    Args:
        pad: the pad (or a preset name).
        faults: a :class:`FaultConfig` or a preset name (``"none"``, ``"default"``,
            ``"harsh"``).
        seed: seed of the fault realisation and of the noise/drift stream (default 0;
            None: fresh entropy, a different sensor each time, unlike ``simulate``'s
            seed=None, which is 0).

    Attributes:
        dead: (rows, cols) bool, dead taxels.
        shorted_pairs: (k, 2, 2) int, ``[[r1, c1], [r2, c2]]`` of each shorted pair.
        gain0, offset0: (rows, cols, 3) static gain factor [-] and offset [N].
        gain_tc: (rows, cols, 3) relative gain temperature coefficient [1/K].
        offset_tc: (rows, cols, 3) offset temperature coefficient [N/K].
        drift: (rows, cols, 3) current drift offset [N].
    """

    def __init__(
        self,
        pad: TactilePad | str,
        faults: FaultConfig | str | None = "default",
        seed: int | None = 0,
    ):
        self.pad = get_pad(pad)
        self.faults = get_faults(faults)
        self.seed = check_seed("seed", seed, allow_none=True)
        ss = np.random.SeedSequence(seed)
        real_ss, noise_ss = ss.spawn(2)
        self._noise_seed = noise_ss
        rng = np.random.default_rng(real_ss)
        fc = self.faults
        pad_ = self.pad
        shape3 = (pad_.rows, pad_.cols, 3)
        fs = pad_.full_scale
        n = pad_.rows * pad_.cols
        order = rng.permutation(n)
        n_dead = int(round(fc.dead_fraction * n))
        dead = np.zeros(n, bool)
        dead[order[:n_dead]] = True
        self.dead = dead.reshape(pad_.shape)
        self.shorted_pairs = self._draw_shorts(rng, int(round(fc.shorted_fraction * n / 2)))
        self.gain0 = 1.0 + fc.gain_std * rng.standard_normal(shape3)
        self.offset0 = fc.offset_std * fs * rng.standard_normal(shape3)
        self.gain_tc = fc.temp_gain_mean + fc.temp_gain_std * rng.standard_normal(shape3)
        self.offset_tc = fc.temp_offset_std * fs * rng.standard_normal(shape3)
        for a in (
            self.dead,
            self.shorted_pairs,
            self.gain0,
            self.offset0,
            self.gain_tc,
            self.offset_tc,
        ):
            a.setflags(write=False)
        self.reset()

    def _draw_shorts(self, rng: np.random.Generator, k: int) -> np.ndarray:
        rows, cols = self.pad.shape
        if k <= 0:
            return np.zeros((0, 2, 2), dtype=int)
        pairs: list[tuple[tuple[int, int], tuple[int, int]]] = []
        used = np.array(self.dead, copy=True)  # dead taxels are not also shorted
        cand = [((r, c), (r, c + 1)) for r in range(rows) for c in range(cols - 1)]
        cand += [((r, c), (r + 1, c)) for r in range(rows - 1) for c in range(cols)]
        for i in rng.permutation(len(cand)) if cand else []:
            if len(pairs) >= k:
                break
            a, b = cand[i]
            if used[a] or used[b]:
                continue
            used[a] = used[b] = True
            pairs.append((a, b))
        return np.array(pairs, dtype=int).reshape(-1, 2, 2)

    def reset(self) -> None:
        """Restart the noise/drift stream (same seed → same sequence of readings)."""
        self._rng = np.random.default_rng(self._noise_seed)
        self.drift = np.zeros((self.pad.rows, self.pad.cols, 3))
        self._last_time: float | None = None

    @property
    def last_timestamp(self) -> float | None:
        """Timestamp of the latest reading [s] (None before the first); a later reading
        must not be older."""
        return self._last_time

    @property
    def shorted(self) -> np.ndarray:
        """(rows, cols) bool, taxels in a shorted pair."""
        m = np.zeros(self.pad.shape, bool)
        for (r1, c1), (r2, c2) in self.shorted_pairs:
            m[r1, c1] = m[r2, c2] = True
        return m

    def gain(self, temperature: float) -> np.ndarray:
        """(rows, cols, 3) total gain factor at ``temperature`` [K]."""
        dT = temperature - self.faults.reference_temperature
        return self.gain0 * (1.0 + self.gain_tc * dT)

    def offset(self, temperature: float) -> np.ndarray:
        """(rows, cols, 3) offset [N] at ``temperature`` [K] (without drift)."""
        dT = temperature - self.faults.reference_temperature
        return self.offset0 + self.offset_tc * dT

    def measure(
        self, forces: np.ndarray, temperature: float, timestamp: float
    ) -> tuple[np.ndarray, np.ndarray]:
        """Measured forces and saturation mask for ideal taxel ``forces`` [N].

        Args:
            forces: (rows, cols, 3) ideal forces (fx, fy, fn) [N], finite.
            temperature: pad temperature [K] in ``TEMPERATURE_RANGE``.
            timestamp: time of the reading [s], not earlier than the previous one.

        Returns:
            (measured (rows, cols, 3) [N], saturated (rows, cols) bool).
        """
        pad, fc = self.pad, self.faults
        # finite numbers: an inf was read as a saturated full-scale taxel, a NaN spread
        # to the four neighbours by the crosstalk (an ideal force is never NaN)
        f = as_array("forces", forces, (pad.rows, pad.cols, 3)).copy()
        T = check_range("temperature", temperature, *TEMPERATURE_RANGE, unit="K")
        t = as_finite_float("timestamp", timestamp)
        if self._last_time is not None and t < self._last_time:
            raise InputError(
                "timestamp", t, f"a time >= the previous reading's {self._last_time} s"
            )
        fs = pad.full_scale
        if fc.drift_rate > 0.0 and self._last_time is not None:
            dt = t - self._last_time
            self.drift = self.drift + fc.drift_rate * fs * np.sqrt(dt) * self._rng.standard_normal(
                self.drift.shape
            )
        self._last_time = t
        m = f
        if fc.crosstalk > 0.0:
            m = m + fc.crosstalk * _neighbour_sum(m)
        m = self.gain(T) * m + self.offset(T) + self.drift
        if fc.noise > 0.0:
            m = m + fc.noise * fs * self._rng.standard_normal(m.shape)
        for (r1, c1), (r2, c2) in self.shorted_pairs:
            mean = 0.5 * (m[r1, c1] + m[r2, c2])
            m[r1, c1] = mean
            m[r2, c2] = mean
        if fc.saturation:
            clipped = np.clip(m, -fs, fs)
            sat = (clipped != m).any(axis=-1)
            m = clipped
        else:
            sat = (np.abs(m) > fs).any(axis=-1)
        if fc.dead_mode == "nan":
            m[self.dead] = np.nan
        else:
            m[self.dead] = 0.0
        sat &= ~self.dead
        return m, sat

    def read(
        self, frame: TactileFrame, temperature: float | None = None, timestamp: float | None = None
    ) -> TactileFrame:
        """The measured version of an ideal ``frame`` (its truth is kept).

        Args:
            frame: ideal frame of this sensor's pad.
            temperature: pad temperature [K] in ``TEMPERATURE_RANGE`` (default: the frame's).
            timestamp: time [s] (default: the frame's).
        """
        if not isinstance(frame, TactileFrame):
            raise InputError("frame", frame, "a TactileFrame")
        if frame.pad != self.pad:
            raise InputError("frame", frame.pad.name, f"a frame of pad {self.pad.name!r}")
        if frame.measured:
            # read again, a measured frame got the faults twice (noise, gains, offsets,
            # crosstalk, dead taxels), without a word
            raise InputError(
                "frame",
                "<a measured TactileFrame>",
                "an ideal frame (frame.measured False): this one has been read by a "
                "sensor already; new ideal forces on it: frame.with_forces(f, measured=False)",
            )
        if temperature is None:
            T = frame.temperature  # in range: TactileFrame checks it
        else:
            T = check_range("temperature", temperature, *TEMPERATURE_RANGE, unit="K")
        t = frame.timestamp if timestamp is None else timestamp
        m, sat = self.measure(frame.forces, T, t)
        meta = dict(frame.meta)
        meta["faults"] = self.faults.to_dict()
        meta["sensor_seed"] = self.seed
        return frame.with_forces(
            m, temperature=T, timestamp=t, saturated=sat, measured=True, meta=meta
        )
