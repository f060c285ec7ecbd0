"""casadi expressions of a hand's kinematics (pad poses as functions of q).

The PyPI ``pin`` wheel has no ``pinocchio.casadi``, so the chain is rebuilt here from the
Pinocchio model: for joint i with parent λ(i),

    ⁰Mᵢ(q) = ⁰M_λ(i)(q) · jointPlacementᵢ · Jᵢ(qᵢ),
    Jᵢ = (Rodrigues(aᵢ, qᵢ), 0)  for a revolute joint with unit axis aᵢ,
    Jᵢ = (I, aᵢ qᵢ)             for a prismatic joint,

and a frame f fixed to joint j has ⁰M_f = ⁰M_j · placement_f (Featherstone 2008, ch. 4).
Axes come from each joint's motion subspace S (Pinocchio), so aligned (RX, PY, ...) and
unaligned joints are handled alike. The expressions work on casadi ``SX`` and ``MX``
alike; their derivatives come from casadi's algorithmic differentiation.

Assumptions: as :class:`~tactile_grasp.hand.model.Hand` (fixed base, one-DoF revolute or
prismatic joints). Units: m, rad.
"""

from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np

from .._checks import check_name

__all__ = ["SymbolicKinematics", "rodrigues"]


def _skew(a: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


def rodrigues(axis: np.ndarray, angle: Any):
    """casadi rotation matrix about the unit ``axis`` (3,) by ``angle`` [rad] (symbolic)."""
    k = _skew(np.asarray(axis, dtype=float))
    return ca.DM.eye(3) + ca.sin(angle) * ca.DM(k) + (1.0 - ca.cos(angle)) * ca.DM(k @ k)


class SymbolicKinematics:
    """casadi kinematics of a :class:`~tactile_grasp.hand.model.Hand`.

    Attributes:
        q: the ``SX`` symbol (nq, 1) the stored functions are built on.
        pad_poses_function: ``casadi.Function`` q ↦ (p₁, R₁, p₂, R₂, ...) for the pads in
            ``pad_names`` order (p: (3, 1) [m], R: (3, 3), z column = outward normal).
        position_jacobians_function: q ↦ (∂p₁/∂q, ...), each (3, nq) [m/rad or 1].
    """

    def __init__(self, hand) -> None:
        model = hand.model
        self.hand = hand
        self.nq = hand.nq
        self.pad_names = hand.pad_names
        self._parents = [int(p) for p in model.parents]
        self._idx_q = [int(model.joints[i].idx_q) for i in range(model.njoints)]
        self._placements = [
            (np.array(m.rotation), np.array(m.translation)) for m in model.jointPlacements
        ]
        self._axes = np.asarray(hand.joint_axes)
        self._prismatic = np.asarray(hand.prismatic)
        self._frames = {}
        for name in hand.frame_names:
            f = model.frames[hand.frame_id(name)]
            self._frames[name] = (
                int(f.parentJoint),
                np.array(f.placement.rotation),
                np.array(f.placement.translation),
            )
        self.q = ca.SX.sym("q", self.nq)
        outs = []
        for _name, (p, r) in self.pad_poses_expr(self.q).items():
            outs += [p, r]
        self.pad_poses_function = ca.Function("pad_poses", [self.q], outs)
        jacs = [ca.jacobian(outs[2 * i], self.q) for i in range(len(self.pad_names))]
        self.position_jacobians_function = ca.Function("pad_position_jacobians", [self.q], jacs)

    # ------------------------------------------------------------------ expressions
    def joint_poses_expr(self, q) -> list[tuple[Any, Any]]:
        """(p, R) of every joint frame in the base frame, index = Pinocchio joint id."""
        out: list[tuple[Any, Any]] = [(ca.DM.zeros(3, 1), ca.DM.eye(3))]
        for jid in range(1, len(self._parents)):
            p_par, r_par = out[self._parents[jid]]
            r_pl, p_pl = self._placements[jid]
            r0 = ca.mtimes(r_par, ca.DM(r_pl))
            p0 = p_par + ca.mtimes(r_par, ca.DM(p_pl))
            qi = q[self._idx_q[jid]]
            axis = self._axes[jid - 1]
            if self._prismatic[jid - 1]:
                out.append((p0 + ca.mtimes(r0, ca.DM(axis)) * qi, r0))
            else:
                out.append((p0, ca.mtimes(r0, rodrigues(axis, qi))))
        return out

    def frame_pose_expr(self, frame: str, q, joint_poses=None) -> tuple[Any, Any]:
        """(p (3, 1), R (3, 3)) of a model frame as casadi expressions of ``q``."""
        check_name("frame", frame, self._frames)
        joint, r_f, p_f = self._frames[frame]
        jp = self.joint_poses_expr(q) if joint_poses is None else joint_poses
        p_j, r_j = jp[joint]
        return p_j + ca.mtimes(r_j, ca.DM(p_f)), ca.mtimes(r_j, ca.DM(r_f))

    def pad_poses_expr(self, q) -> dict[str, tuple[Any, Any]]:
        """Pad name -> (p (3, 1) [m], R (3, 3)) as casadi expressions of ``q`` (SX or MX)."""
        jp = self.joint_poses_expr(q)
        return {n: self.frame_pose_expr(n, q, jp) for n in self.pad_names}

    # ------------------------------------------------------------------ numbers
    def evaluate(self, q: Any) -> dict:
        """Numeric pad poses from the casadi functions: name -> :class:`Pose`."""
        from .model import Pose

        q = self.hand.check_q(q)
        outs = self.pad_poses_function(q)
        return {
            n: Pose(np.array(outs[2 * i]).reshape(3), np.array(outs[2 * i + 1]))
            for i, n in enumerate(self.pad_names)
        }

    def position_jacobians(self, q: Any) -> dict[str, np.ndarray]:
        """Pad name -> ∂p/∂q (3, nq) from casadi's algorithmic differentiation."""
        q = self.hand.check_q(q)
        outs = self.position_jacobians_function(q)
        if len(self.pad_names) == 1:
            outs = [outs]
        return {n: np.array(outs[i]) for i, n in enumerate(self.pad_names)}
