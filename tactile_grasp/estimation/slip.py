"""Slip detection from the tactile stream of one pad: :class:`SlipDetector`.

Two tests per frame, on the :class:`~.measure.ContactMeasurement` of the contact strip:

* **Friction utilisation** (the tangential/normal ratio approaching μ). For a
  soft-finger contact the limit surface is approximated by the ellipse
  ``u = √((|F|/(μ·N))² + (|M|/(μ·C))²)`` with ``F`` the tangential force, ``N`` the
  normal force, ``M`` the torsion about the centre of pressure and
  ``C = Σ fn_i·|r_i - cop|`` the torsion a fully sliding pure rotation would transmit
  per unit μ. ``u → 1`` at gross slip (the whole contact at ``|q| = μ·p``; the ellipse
  is exact for pure translation and pure rotation and close for combinations,
  Goyal et al. 1991). ``u >= slip_ratio`` (default 0.9) is a slip; ``u >= warn_ratio``
  (0.75) a warning.
* **Change of the shear field**: the strip's shear against the mean of the last
  ``history`` slip-free frames, normalised by the white-noise level,
  ``c = Σ |q - q̄|² / (2 σ² N (1 + 1/n))``; without change ``c`` follows χ²(2N)/(2N)
  (mean 1, std ``1/√N``); ``c > 1 + change_sigmas/√N`` flags a change (slip, or a
  load change that resets the reference).

A slip is reported on the first frame where a test fires ``confirm`` frames in a row,
so the detection latency is at most ``confirm - 1`` frames after the first frame that
shows it (:attr:`SlipDetector.latency_frames`). Assumptions: quasi-static loading, a
known friction coefficient (catalogue material of the named object, or given).
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np

from .._checks import check_positive, check_range
from ..exceptions import InputError
from ._kernels import strip_change as _strip_change
from .measure import ContactMeasurement, fast_new

__all__ = ["SlipStatus", "SlipDetector"]


@dataclass(frozen=True)
class SlipStatus:
    """Slip state after one frame.

    Attributes:
        index: frame counter of the detector [-].
        utilisation: friction utilisation ``u`` [-] (1 = gross slip).
        change: normalised shear-field change ``c`` [-] (≈ 1 without change; NaN
            before a reference exists).
        warning: ``u >= warn_ratio``.
        slipping: a slip was confirmed on this frame.
        onset_index: frame index where the confirmed slip's tests first fired (-1).
        reason: what fired.
    """

    index: int
    utilisation: float
    change: float
    warning: bool
    slipping: bool
    onset_index: int = -1
    reason: str = ""


class SlipDetector:
    """Streaming slip detector of one pad (module docstring).

    Args:
        mu: friction coefficient object/pad [-].
        slip_ratio: utilisation at which a frame counts as slipping [-].
        warn_ratio: utilisation of a warning [-].
        change_sigmas: shear-change threshold in standard deviations of ``c`` [-]
            (0 disables the change test).
        history: slip-free frames averaged as the shear reference [-].
        confirm: consecutive firing frames needed to report a slip [-].
    """

    def __init__(
        self,
        mu: float,
        *,
        slip_ratio: float = 0.9,
        warn_ratio: float = 0.75,
        change_sigmas: float = 8.0,
        history: int = 5,
        confirm: int = 1,
    ):
        self.mu = check_positive("mu", mu)
        self.slip_ratio = check_range("slip_ratio", slip_ratio, 0.0, 2.0, inclusive=False)
        self.warn_ratio = check_range("warn_ratio", warn_ratio, 0.0, self.slip_ratio)
        self.change_sigmas = check_range("change_sigmas", change_sigmas, 0.0, 1e6)
        if int(history) < 1:
            raise InputError("history", history, "an integer >= 1")
        if int(confirm) < 1:
            raise InputError("confirm", confirm, "an integer >= 1")
        self.history = int(history)
        self.confirm = int(confirm)
        self.reset()

    @property
    def latency_frames(self) -> int:
        """Largest delay between the first frame showing a slip and its report [frames]."""
        return self.confirm - 1

    def reset(self) -> None:
        """Forget the reference and the counters."""
        self._ref: deque[np.ndarray] = deque()
        self._ref_sum: np.ndarray | None = None
        self._run = 0
        self._run_start = -1
        self.index = 0

    def utilisation(self, m: ContactMeasurement) -> float:
        """Friction utilisation ``u`` of a measurement [-]."""
        if m.normal_force <= 0.0:
            return float("inf")
        sfx, sfy = m.shear_force.tolist()
        fu = math.hypot(sfx, sfy) / (self.mu * m.normal_force)
        mu_c = self.mu * m.torsion_capacity
        tu = abs(m.torsion) / mu_c if mu_c > 0 else 0.0
        return math.hypot(fu, tu)

    def update(self, m: ContactMeasurement) -> SlipStatus:
        """Test one frame's measurement; returns its :class:`SlipStatus`."""
        if not isinstance(m, ContactMeasurement):
            raise InputError("m", m, "a ContactMeasurement")
        u = self.utilisation(m)
        change = float("nan")
        changed = False
        if self._ref and self.change_sigmas > 0:
            k = len(self._ref)
            n = m.n_strip
            s_x, s_y = m.noise_std[:2].tolist()
            sig2 = 0.5 * (s_x * s_x + s_y * s_y)
            if n > 0 and sig2 > 0:
                # Σ over the strip's taxels of |field - mean of the reference|²
                d2 = _strip_change(m.shear_field, self._ref_sum, 1.0 / k, m.strip)
                change = d2 / (2.0 * sig2 * n * (1.0 + 1.0 / k))
                changed = change > 1.0 + self.change_sigmas / math.sqrt(n)
        fired = u >= self.slip_ratio or changed
        if fired:
            if self._run == 0:
                self._run_start = self.index
            self._run += 1
        else:
            self._run = 0
        slipping = self._run >= self.confirm
        reason = ""
        if fired:
            parts = []
            if u >= self.slip_ratio:
                parts.append(f"friction utilisation {u:.2f} >= {self.slip_ratio:.2f}")
            if changed:
                parts.append(f"shear field changed (c = {change:.2f})")
            reason = "; ".join(parts)
        if fired:
            self._ref.clear()  # a new load state: rebuild the reference after it
            self._ref_sum = None
        else:
            q = m.shear_field
            self._ref.append(q)
            if self._ref_sum is None:
                self._ref_sum = q.copy()
            else:
                self._ref_sum += q
            if len(self._ref) > self.history:
                self._ref_sum -= self._ref.popleft()
        status = fast_new(
            SlipStatus,
            {
                "index": self.index,
                "utilisation": u,
                "change": change,
                "warning": u >= self.warn_ratio,
                "slipping": slipping,
                "onset_index": self._run_start if slipping else -1,
                "reason": reason,
            },
        )
        self.index += 1
        return status
