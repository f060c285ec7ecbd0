"""Fingertip placement optimiser on a bar-shaped object (casadi + IPOPT).

Chooses where the pads touch the object, in surface coordinates, together with the hand
configuration, and re-plans quickly from the current placement (warm start).

Object surface. A bar / tool handle is a cylinder of radius r about the object-frame z
axis, graspable for s ∈ [s_min, s_max]. Surface coordinates (s, φ) map to

    c(s, φ) = (r cos φ, r sin φ, s)  [m],  outward normal  n(φ) = (cos φ, sin φ, 0),

and the contact normal (CONTRIBUTING: into the object) is −n(φ). Hex and star keys are
taken as their circumscribed cylinder (a flat pad then rests on a face's ridge line).

Decision variables: x = (q, (sᵢ, φᵢ)ᵢ, λᵢ): the configuration [rad or m], each pad's
surface coordinates [m, rad], and each pad's share λᵢ (dimensionless, Σλᵢ = N_pads,
λᵢ ≥ λ_min) of the squeeze, its normal force being λᵢ·F_grip.

Objective (each term dimensionless):

- centre: (c̄_z − cog_z)² / ℓ², the grasp centre c̄ (mean contact point) at the estimated
  centre of gravity along the handle's axis (object z); ℓ = ``weights.length_scale``
  [m]. Only the axial part is what a re-grasp can change: a COG off the axis (an
  L-shaped key's, a few mm) cannot be reached by pads on the surface, and rewarding the
  radial part made both pads tilt to ``normal_tolerance`` (contacts 4 deg from
  antipodal, exploiting the point-pad model: flat pads touch a cylinder antipodally)
  and, along the closing direction, rolled the wrist 1.5 rad for 0.35 mm;
- quality: ‖Σλᵢ nᵢ‖² + ‖Σλᵢ (cᵢ − c̄) × nᵢ‖² / ℓ_q², the net wrench of the squeeze
  forces (unit normals nᵢ into the object), a smooth surrogate of the wrench-space
  measure: it vanishes when pure normal forces hold the object in equilibrium
  (frictionless force balance, the force-closure energy of DexGraspNet, Wang et al.
  2023, with positive force shares), which for two pads means an antipodal pinch whose
  pinch axis passes through the contacts;
- effort: Σⱼ (τⱼ/τⱼ,max)², τ = Σᵢ Jᵢ(q)ᵀ (λᵢ F_grip R nᵢ) (the torque map of
  :meth:`~tactile_grasp.hand.model.Hand.joint_torques`, base frame);
- alignment: Σᵢ (aᵢ · e_z)², the pad's in-plane axis ``align_axis`` (x: along the finger)
  across the bar axis, so fingers straddle the handle;
- motion: ‖W (q − q_now)‖², W = 1/rad for revolute and 1/(0.1 m) for prismatic joints:
  small moves from the current configuration.

Constraints: each pad origin on the surface (Rᵀ(pᵢ(q) − t) = c(sᵢ, φᵢ), 3 per pad); its
outward normal opposed to the surface normal (zᵢ · Rn(φᵢ) ≤ −cos α_tol); joint limits
(bounds on q); s within the handle, inset by half the pad's longer side less the
overhang allowed, ``_constants.MAX_PAD_OVERHANG`` (2 mm), so that a pad whose side
lies along the axis reaches at most that far past an end (a pad turned about its
normal reaches farther: up to half its diagonal; the half-width and the allowance are
those :meth:`~tactile_grasp.sim.world.PinchWorld.place` warns with; the screwdriver's 15.6 mm of handle on either side of its COG takes the 16 mm
pads; a shorter surface raises :class:`InfeasibleError` instead of letting a 16 mm pad
pinch a 5 mm handle); no pad–pad collision, each
finger being a sphere of radius ρ (half the pad diagonal) just behind its pad
(‖(pᵢ − ρzᵢ) − (pⱼ − ρzⱼ)‖ ≥ 2ρ); reachability is the surface constraint itself.

The NLP is built once per (hand, pads, weights) with the object pose, radius, COG,
current q and grip force as parameters, so a re-plan only calls IPOPT, warm-started
from the current placement and the previous multipliers.

Assumptions: rigid cylinder, known pose in the hand base frame; pads are points at the
pad centre (the elastomer's indentation, ~0.1 mm, is neglected); quasi-static.
"""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from .._arrays import frozen as _frozen
from .._checks import (
    MAX_OBJECT_DISTANCE,
    as_array,
    check_grip_force,
    check_length,
    check_name,
    check_nonnegative,
    check_point_within,
    check_positive,
    check_range,
)
from .._constants import MAX_PAD_OVERHANG
from ..exceptions import InfeasibleError, InputError, SolverError

__all__ = [
    "CylinderSurface",
    "PlacementWeights",
    "PlacementProblem",
    "PlacementResult",
    "PlacementOptimizer",
    "plan_placement",
]


#: largest handle radius [m]: a hand grasps bars up to about 10 cm across (a 20 cm
#: diameter is beyond any pinch); 10 typed for 10 mm is refused
MAX_HANDLE_RADIUS = 0.1


@dataclass(frozen=True)
class CylinderSurface:
    """A bar / handle: cylinder of ``radius`` about the object z axis.

    Attributes:
        radius: r [m] in (0, ``MAX_HANDLE_RADIUS`` = 0.1 m].
        s_min: lower end of the graspable length along z [m], in [-1, 1] m
            (``MAX_OBJECT_DISTANCE``: a hand-held object).
        s_max: upper end [m] (> s_min), in [-1, 1] m.
    """

    radius: float
    s_min: float
    s_max: float

    def __post_init__(self) -> None:
        r = check_length("radius", self.radius, MAX_HANDLE_RADIUS, "a handle radius")
        # finite numbers (no text, bools, NaN, inf or arrays), within 1 m of the origin
        lo = check_range("s_min", self.s_min, -MAX_OBJECT_DISTANCE, MAX_OBJECT_DISTANCE, unit="m")
        hi = check_range("s_max", self.s_max, -MAX_OBJECT_DISTANCE, MAX_OBJECT_DISTANCE, unit="m")
        if not hi > lo:
            raise InputError("s_max", self.s_max, f"a number > s_min = {lo:g} m")
        object.__setattr__(self, "radius", r)
        object.__setattr__(self, "s_min", lo)
        object.__setattr__(self, "s_max", hi)

    @classmethod
    def centred(cls, radius: float, length: float) -> CylinderSurface:
        """A handle of ``length`` [m] centred on the object origin."""
        check_positive("length", length, "m")
        return cls(radius, -0.5 * length, 0.5 * length)

    def point(self, s: Any, phi: Any) -> np.ndarray:
        """Surface point(s) c(s, φ) in the object frame [m], shape (..., 3)."""
        s, phi = np.asarray(s, float), np.asarray(phi, float)
        r = self.radius
        return np.stack([r * np.cos(phi), r * np.sin(phi), s + 0 * phi], axis=-1)

    def outward_normal(self, phi: Any) -> np.ndarray:
        """Outward unit normal(s) n(φ) in the object frame, shape (..., 3)."""
        phi = np.asarray(phi, float)
        return np.stack([np.cos(phi), np.sin(phi), 0 * phi], axis=-1)

    def coordinates(self, point_in_object: Any) -> tuple[float, float]:
        """Surface coordinates (s [m], φ [rad]) of the point nearest to ``point_in_object``."""
        p = as_array("point_in_object", point_in_object, (3,))
        return float(np.clip(p[2], self.s_min, self.s_max)), float(np.arctan2(p[1], p[0]))


@dataclass(frozen=True)
class PlacementWeights:
    """Objective weights (dimensionless) and scales.

    Attributes:
        centre: weight of the grasp-centre-to-COG term (along the handle's axis).
        quality: weight of the net-wrench (force-closure) surrogate.
        effort: weight of Σ (τ/τ_max)².
        alignment: weight of the pad-axis-across-the-bar term.
        motion: weight of the move from the current configuration.
        length_scale: ℓ of the centre term [m].
        torque_length: ℓ_q dividing torques in the quality term [m].
        align_axis: ``"x"`` or ``"y"``: the pad axis that should cross the bar axis,
            or ``None`` to drop the term.
    """

    centre: float = 1.0
    quality: float = 1.0
    effort: float = 0.1
    alignment: float = 0.1
    motion: float = 1e-3
    length_scale: float = 0.005
    torque_length: float = 0.01
    align_axis: str | None = "x"

    def __post_init__(self) -> None:
        for name in ("centre", "quality", "effort", "alignment", "motion"):
            check_nonnegative(name, getattr(self, name))
        check_positive("length_scale", self.length_scale, "m")
        check_positive("torque_length", self.torque_length, "m")
        if self.align_axis is not None:
            check_name("align_axis", self.align_axis, ("x", "y"))


#: Farthest a COG may lie from the grasp surface [m] (:class:`PlacementProblem`): the
#: package's one bound for a hand-held object's geometry.
MAX_COG_DISTANCE = MAX_OBJECT_DISTANCE


@dataclass(frozen=True)
class PlacementProblem:
    """One re-plan request.

    Attributes:
        surface: the object's graspable surface (:class:`CylinderSurface`).
        transform_object_to_hand: 4×4 pose of the object in the hand base frame (maps
            object-frame points to base-frame points) [m]; its origin within 1 m
            (``MAX_OBJECT_DISTANCE``) of the base frame's.
        cog_in_object: estimated centre of gravity in the object frame [m], (3,).
        grip_force: squeeze force per pad used in the effort term [N], in (0, 1000]
            (more is a force in mN).
    """

    surface: CylinderSurface
    transform_object_to_hand: np.ndarray
    cog_in_object: np.ndarray
    grip_force: float = 5.0

    def __post_init__(self) -> None:
        if not isinstance(self.surface, CylinderSurface):
            raise InputError("surface", self.surface, "a CylinderSurface")
        t = as_array("transform_object_to_hand", self.transform_object_to_hand, (4, 4))
        r = t[:3, :3]
        if (
            not np.allclose(r.T @ r, np.eye(3), atol=1e-8)
            or np.linalg.det(r) <= 0
            or not np.allclose(t[3], [0, 0, 0, 1])
        ):
            raise InputError(
                "transform_object_to_hand", t.tolist(), "a 4x4 rigid transform (proper rotation)"
            )
        # a hand reaches objects within a metre of its base: 120 (mm typed as m) put
        # the object 120 m away, and IPOPT reported the pads off its surface
        check_point_within(
            "transform_object_to_hand translation",
            t[:3, 3],
            MAX_OBJECT_DISTANCE,
            "the hand base frame's origin",
            (3,),
        )
        object.__setattr__(self, "transform_object_to_hand", _frozen(t))
        cog = as_array("cog_in_object", self.cog_in_object, (3,))
        # distance of the COG from the graspable segment: a hand-held object's COG lies
        # within a metre of its handle; 30 (mm typed as m) is a unit slip
        sf = self.surface
        s = min(max(float(cog[2]), sf.s_min), sf.s_max)
        far = float(np.linalg.norm(cog - np.array([0.0, 0.0, s])))
        if far > MAX_COG_DISTANCE:
            raise InputError(
                "cog_in_object",
                cog.tolist(),
                f"a COG within {MAX_COG_DISTANCE:g} m of the grasp surface in the object "
                "frame (a position in mm?)",
                f"{far:.3g} m from it",
            )
        object.__setattr__(self, "cog_in_object", _frozen(cog))
        # 1000 (mN typed as N) planned 160 x the Allegro's torques
        object.__setattr__(self, "grip_force", check_grip_force("grip_force", self.grip_force))


@dataclass(frozen=True)
class PlacementResult:
    """Outcome of a placement solve (object-frame quantities unless named otherwise).

    Attributes:
        pads: pad names, the row order of the per-pad arrays.
        q: hand configuration [rad or m], (nq,).
        surface_coords: (s [m], φ [rad]) per pad, (n, 2).
        contact_points_in_object: c(sᵢ, φᵢ) [m], (n, 3).
        contact_normals_in_object: unit normals into the object, (n, 3).
        pad_positions_in_hand: pad origins at q, base frame [m], (n, 3).
        force_shares: λᵢ (dimensionless, Σ = n).
        grasp_centre_in_object: mean contact point [m], (3,).
        cog_in_object: the COG estimate the solve aimed at [m], (3,).
        cog_distance: ‖grasp centre − COG‖ [m]; ``success`` says the solve found its
            optimum, not that it reached the COG: one beyond the surface's ends, or off
            its axis, leaves this distance (the best placement is the nearest one).
        net_wrench: the quality surrogate's residual [Σλn; Σλ(c−c̄)×n/ℓ_q] (dimensionless).
        joint_torques: τ at the solution for the problem's grip force [N m or N], (nv,).
        torque_ratio: ``max |τⱼ| / τⱼ,max`` over the hand's torque limits [-]: above 1
            the joints cannot squeeze with the problem's grip force at this placement
            (the limits enter the objective only, so ``success`` does not say so).
        objective: IPOPT objective value; terms: the value of each objective term.
        max_violation: largest constraint violation [m or dimensionless].
        success: IPOPT reported an optimal point and constraints hold to 1e-6.
        status: IPOPT's return status.
        iterations: IPOPT iterations.
        solve_time_s: wall time of the solve [s].
        binding: name of the most violated (or, when feasible, most active) constraint.
    """

    pads: tuple[str, ...]
    q: np.ndarray
    surface_coords: np.ndarray
    contact_points_in_object: np.ndarray
    contact_normals_in_object: np.ndarray
    pad_positions_in_hand: np.ndarray
    force_shares: np.ndarray
    grasp_centre_in_object: np.ndarray
    cog_in_object: np.ndarray
    cog_distance: float
    net_wrench: np.ndarray
    joint_torques: np.ndarray
    objective: float
    torque_ratio: float = 0.0
    terms: Mapping[str, float] = field(default_factory=dict)
    max_violation: float = 0.0
    success: bool = False
    status: str = ""
    iterations: int = 0
    solve_time_s: float = 0.0
    binding: str = ""

    def raise_if_failed(self) -> PlacementResult:
        """Return self, or raise :class:`InfeasibleError` naming the binding constraint."""
        if not self.success:
            raise InfeasibleError(
                f"placement failed ({self.status}); worst constraint: {self.binding} "
                f"(violation {self.max_violation:.3g})",
                reason=self.binding,
                solver="ipopt",
                info=self.status,
            )
        return self

    def contacts(
        self, mu: float, model: str = "point", torsion_coefficient: float | None = None
    ) -> list:
        """The contacts as :class:`tactile_grasp.grasp.Contact` (positions relative to the COG).

        Args:
            mu: friction coefficient (> 0).
            model: ``"point"`` or ``"soft"``.
            torsion_coefficient: γ [m] for soft contacts.
        """
        from ..grasp import Contact  # late import (grasp is a lower floor, optional here)

        return [
            Contact(p - self.cog_in_object, n, mu, model, torsion_coefficient)
            for p, n in zip(self.contact_points_in_object, self.contact_normals_in_object)
        ]

    def epsilon(
        self,
        mu: float,
        torque_scale: float = 0.01,
        n_edges: int = 8,
        model: str = "point",
        torsion_coefficient: float | None = None,
    ) -> float:
        """Ferrari–Canny ε of the planned contacts (friction ``mu``).

        Point contacts (the default) give 0 for any two-pad pinch: two points cannot
        resist a torsion about the line through them. Soft pads (``model="soft"`` with
        their ``torsion_coefficient`` γ [m], e.g. from the Hertz patch:
        :func:`tactile_grasp.contact.friction.torsion_coefficient`) use the
        normal-bound primitives, the force QP's model.

        Args:
            mu: friction coefficient (> 0).
            torque_scale: length dividing the torques [m].
            n_edges: friction-pyramid edges.
            model: ``"point"`` or ``"soft"``.
            torsion_coefficient: γ [m] for soft contacts.
        """
        from ..grasp import ferrari_canny

        cs = self.contacts(mu, model, torsion_coefficient)
        return float(ferrari_canny(cs, n_edges, torque_scale, "normal_bound"))


_DEFAULT_IPOPT = {
    "ipopt.print_level": 0,
    "ipopt.sb": "yes",
    "print_time": False,
    "ipopt.tol": 1e-9,
    "ipopt.constr_viol_tol": 1e-9,
    "ipopt.max_iter": 300,
}


class PlacementOptimizer:
    """Builds the placement NLP once and solves re-plans, warm-started.

    Args:
        hand: the :class:`~tactile_grasp.hand.model.Hand`.
        pads: the pads that touch the object (default: all of the hand's pads).
        weights: :class:`PlacementWeights`.
        normal_tolerance: largest angle between a pad's normal and the inward surface
            normal [rad].
        min_share: lower bound λ_min of each pad's squeeze share (dimensionless).
        ipopt_options: extra casadi/IPOPT options (merged over quiet defaults).
    """

    def __init__(
        self,
        hand,
        pads: Sequence[str] | None = None,
        *,
        weights: PlacementWeights | None = None,
        normal_tolerance: float = np.deg2rad(2.0),
        min_share: float = 0.25,
        ipopt_options: Mapping[str, Any] | None = None,
    ) -> None:
        self.hand = hand
        pads = tuple(hand.pad_names if pads is None else pads)
        if len(pads) < 2:
            raise InputError("pads", pads, "at least two pad names (a grasp needs two contacts)")
        for p in pads:
            check_name("pads", p, hand.pad_names)
        if len(set(pads)) != len(pads):
            raise InputError("pads", pads, "distinct pad names")
        self.pads = pads
        self.weights = weights or PlacementWeights()
        self.normal_tolerance = check_range(
            "normal_tolerance", normal_tolerance, 0.0, np.pi / 2, unit="rad"
        )
        self.min_share = check_range("min_share", min_share, 0.0, 1.0)
        self._ipopt = {**_DEFAULT_IPOPT, **(ipopt_options or {})}
        self._build()
        self._warm: dict[str, np.ndarray] | None = None

    # ------------------------------------------------------------------ building
    def _build(self) -> None:
        hand, w = self.hand, self.weights
        nq, n = hand.nq, len(self.pads)
        sym = hand.symbolic()
        q = ca.SX.sym("q", nq)
        u = ca.SX.sym("u", 2 * n)  # (s_i, phi_i)
        lam = ca.SX.sym("lam", n)
        x = ca.vertcat(q, u, lam)
        # parameters: R (9, column-major), t (3), cog (3), q_now (nq), F (1), radius (1)
        p = ca.SX.sym("p", 9 + 3 + 3 + nq + 2)
        rot = ca.reshape(p[0:9], 3, 3)
        trans = p[9:12]
        cog = p[12:15]
        q_now = p[15 : 15 + nq]
        force = p[15 + nq]
        radius = p[16 + nq]

        poses = sym.pad_poses_expr(q)
        g, g_lo, g_hi, g_names = [], [], [], []
        points, normals_in, bubbles = [], [], []
        tau = ca.SX.zeros(nq, 1)
        align = 0
        rho = max(hand.pad(name).half_diagonal for name in self.pads)
        #: the pad centre's inset from the surface's ends [m]: half the longest pad side,
        #: less the overhang allowed (``MAX_PAD_OVERHANG``)
        half_side = 0.5 * max(max(hand.pad(name).size) for name in self.pads)
        self._inset = max(half_side - MAX_PAD_OVERHANG, 0.0)
        cos_tol = float(np.cos(self.normal_tolerance))
        for i, name in enumerate(self.pads):
            pos, r_pad = poses[name]
            s_i, phi_i = u[2 * i], u[2 * i + 1]
            c_i = ca.vertcat(radius * ca.cos(phi_i), radius * ca.sin(phi_i), s_i)
            n_out = ca.vertcat(ca.cos(phi_i), ca.sin(phi_i), 0)
            pos_obj = ca.mtimes(rot.T, pos - trans)
            z_obj = ca.mtimes(rot.T, r_pad[:, 2])
            g.append(pos_obj - c_i)
            g_lo += [0.0] * 3
            g_hi += [0.0] * 3
            g_names += [f"{name} on surface ({ax})" for ax in "xyz"]
            g.append(ca.dot(z_obj, n_out))
            g_lo.append(-1.5)
            g_hi.append(-cos_tol)
            g_names.append(f"{name} normal opposed to surface")
            points.append(c_i)
            normals_in.append(-n_out)
            bubbles.append(pos - rho * r_pad[:, 2])
            jac = ca.jacobian(pos, q)  # (3, nq), base frame
            tau += ca.mtimes(jac.T, lam[i] * force * ca.mtimes(rot, -n_out))
            if w.align_axis is not None:
                col = 0 if w.align_axis == "x" else 1
                a_obj = ca.mtimes(rot.T, r_pad[:, col])
                align += a_obj[2] ** 2
        for i in range(n):
            for j in range(i + 1, n):
                d = bubbles[i] - bubbles[j]
                g.append(ca.dot(d, d) / (2 * rho) ** 2)
                g_lo.append(1.0)
                g_hi.append(ca.inf)
                g_names.append(f"pad-pad clearance {self.pads[i]}/{self.pads[j]}")
        g.append(ca.sum1(lam))
        g_lo.append(float(n))
        g_hi.append(float(n))
        g_names.append("force shares sum")

        centre = sum(points[1:], points[0]) / n
        f_net = sum((lam[i] * normals_in[i] for i in range(1, n)), lam[0] * normals_in[0])
        m_net = (
            sum(
                (lam[i] * ca.cross(points[i] - centre, normals_in[i]) for i in range(n)),
                ca.SX.zeros(3, 1),
            )
            / w.torque_length
        )
        tau_rel = tau / ca.DM(hand.torque_limits)
        q_scale = ca.DM(np.where(hand.prismatic, 10.0, 1.0))
        dq = (q - q_now) * q_scale
        terms = {
            "centre": (centre[2] - cog[2]) ** 2 / w.length_scale**2,
            "quality": ca.sumsqr(f_net) + ca.sumsqr(m_net),
            "effort": ca.sumsqr(tau_rel),
            "alignment": align,
            "motion": ca.sumsqr(dq),
        }
        objective = sum(getattr(w, k) * v for k, v in terms.items())
        self._g_lo = np.array(g_lo)
        self._g_hi = np.array(g_hi)
        self._g_names = g_names
        self._nlp = {"x": x, "p": p, "f": objective, "g": ca.vertcat(*g)}
        self._terms_fn = ca.Function(
            "terms",
            [x, p],
            [ca.vertcat(*terms.values()), centre, f_net, m_net, tau, ca.horzcat(*points).T],
        )
        self._term_names = tuple(terms)
        self._nx = nq + 3 * n
        self._solvers: dict[str, Any] = {}

    def build_nlp(self) -> dict:
        """The casadi NLP ``{"x", "p", "f", "g"}`` (SX) with bounds and names, for inspection."""
        return {**self._nlp, "lbg": self._g_lo, "ubg": self._g_hi, "g_names": self._g_names}

    def _solver(self, warm: bool):
        key = "warm" if warm else "cold"
        if key not in self._solvers:
            opts = dict(self._ipopt)
            if warm:
                opts.update(
                    {
                        "ipopt.warm_start_init_point": "yes",
                        "ipopt.warm_start_bound_push": 1e-9,
                        "ipopt.warm_start_mult_bound_push": 1e-9,
                        "ipopt.mu_init": 1e-6,
                    }
                )
            try:
                self._solvers[key] = ca.nlpsol(f"placement_{key}", "ipopt", self._nlp, opts)
            except RuntimeError as exc:
                raise SolverError(f"cannot build the IPOPT solver: {exc}", solver="ipopt") from exc
        return self._solvers[key]

    # ------------------------------------------------------------------ solving
    def _params(self, problem: PlacementProblem, q_now: np.ndarray) -> np.ndarray:
        t = problem.transform_object_to_hand
        return np.concatenate(
            [
                t[:3, :3].reshape(-1, order="F"),
                t[:3, 3],
                problem.cog_in_object,
                q_now,
                [problem.grip_force, problem.surface.radius],
            ]
        )

    def initial_coordinates(self, problem: PlacementProblem, q: np.ndarray) -> np.ndarray:
        """(s, φ) of each pad's current position projected on the surface, (n, 2)."""
        t = problem.transform_object_to_hand
        poses = self.hand.pad_poses(q)
        out = []
        for name in self.pads:
            p_obj = t[:3, :3].T @ (poses[name].position - t[:3, 3])
            out.append(problem.surface.coordinates(p_obj))
        return np.array(out)

    def solve(
        self,
        problem: PlacementProblem,
        q0: Any,
        *,
        surface_coords0: Any = None,
        warm_start: bool = True,
    ) -> PlacementResult:
        """Re-plan the placement from the current configuration ``q0`` [rad or m].

        Args:
            problem: :class:`PlacementProblem`.
            q0: current configuration (also the motion term's reference), (nq,), within
                the joint limits.
            surface_coords0: current contact coordinates (n, 2) [m, rad]; default: the
                pads' current positions projected on the surface.
            warm_start: reuse the previous solve's multipliers (IPOPT warm start).

        Raises:
            InfeasibleError: the surface is shorter than the pads' longer side.
        """
        hand = self.hand
        if not isinstance(problem, PlacementProblem):
            raise InputError("problem", problem, "a PlacementProblem")
        # within the limits (a configuration in degrees is refused), then onto them
        q0 = np.clip(hand.check_q_limits(q0, "q0"), hand.lower_limits, hand.upper_limits)
        n = len(self.pads)
        if surface_coords0 is None:
            coords = self.initial_coordinates(problem, q0)
        else:
            coords = as_array("surface_coords0", surface_coords0, (n, 2))
        surf = problem.surface
        inset = self._inset
        length = surf.s_max - surf.s_min
        if length < 2.0 * inset:
            raise InfeasibleError(
                f"placement: the graspable surface s in [{surf.s_min:g}, {surf.s_max:g}] m is "
                f"{length * 1e3:.3g} mm long, shorter than the pads' longer side less "
                f"{MAX_PAD_OVERHANG * 1e3:g} mm at either end ({2e3 * inset:.3g} mm): a pad "
                "would reach farther past its ends",
                reason="surface shorter than the pad",
                solver="ipopt",
            )
        s_lo, s_hi = surf.s_min + inset, surf.s_max - inset
        coords = coords.copy()
        coords[:, 0] = np.clip(coords[:, 0], s_lo, s_hi)
        x0 = np.concatenate([q0, coords.reshape(-1), np.ones(n)])
        lbx = np.concatenate(
            [hand.lower_limits, np.tile([s_lo, -4 * np.pi], n), np.full(n, self.min_share)]
        )
        ubx = np.concatenate(
            [hand.upper_limits, np.tile([s_hi, 4 * np.pi], n), np.full(n, float(n))]
        )
        params = self._params(problem, q0)
        args = {"x0": x0, "p": params, "lbx": lbx, "ubx": ubx, "lbg": self._g_lo, "ubg": self._g_hi}
        use_warm = warm_start and self._warm is not None
        if use_warm:
            args["lam_x0"] = self._warm["lam_x"]
            args["lam_g0"] = self._warm["lam_g"]
        t0 = time.perf_counter()
        sol, stats = self._run(use_warm, args)
        if use_warm and not stats.get("success", False):
            # stale multipliers can mislead IPOPT: retry once from a cold start
            args.pop("lam_x0")
            args.pop("lam_g0")
            sol, stats = self._run(False, args)
        elapsed = time.perf_counter() - t0
        x = np.array(sol["x"]).reshape(-1)
        g = np.array(sol["g"]).reshape(-1)
        viol_g = np.maximum(self._g_lo - g, 0) + np.maximum(g - self._g_hi, 0)
        viol_x = np.maximum(lbx - x, 0) + np.maximum(x - ubx, 0)
        max_viol = float(max(viol_g.max(initial=0.0), viol_x.max(initial=0.0)))
        status = str(stats.get("return_status", ""))
        ok = bool(stats.get("success", False)) and max_viol <= 1e-6
        if ok:
            self._warm = {
                "lam_x": np.array(sol["lam_x"]).reshape(-1),
                "lam_g": np.array(sol["lam_g"]).reshape(-1),
            }
        if viol_g.max(initial=0.0) > 0:
            binding = self._g_names[int(np.argmax(viol_g))]
        else:
            lam_g = np.abs(np.array(sol["lam_g"]).reshape(-1))
            binding = self._g_names[int(np.argmax(lam_g))]
        return self._result(problem, x, params, sol, stats, status, ok, max_viol, elapsed, binding)

    def _run(self, warm: bool, args: dict):
        solver = self._solver(warm)
        try:
            sol = solver(**args)
        except RuntimeError as exc:
            raise SolverError(f"IPOPT failed: {exc}", solver="ipopt") from exc
        return sol, solver.stats()

    def _result(self, problem, x, params, sol, stats, status, ok, max_viol, elapsed, binding):
        hand, n, nq = self.hand, len(self.pads), self.hand.nq
        q = x[:nq]
        coords = x[nq : nq + 2 * n].reshape(n, 2)
        coords[:, 1] = np.mod(coords[:, 1] + np.pi, 2 * np.pi) - np.pi
        shares = x[nq + 2 * n :]
        vals, centre, f_net, m_net, tau, pts = (np.array(v) for v in self._terms_fn(x, params))
        surf = problem.surface
        points = surf.point(coords[:, 0], coords[:, 1])
        normals = -surf.outward_normal(coords[:, 1])
        poses = hand.pad_poses(q)
        centre = centre.reshape(3)
        return PlacementResult(
            pads=self.pads,
            q=_frozen(q),
            surface_coords=_frozen(coords),
            contact_points_in_object=_frozen(points),
            contact_normals_in_object=_frozen(normals),
            pad_positions_in_hand=_frozen([poses[p].position for p in self.pads]),
            force_shares=_frozen(shares),
            grasp_centre_in_object=_frozen(centre),
            cog_in_object=problem.cog_in_object,
            cog_distance=float(np.linalg.norm(centre - problem.cog_in_object)),
            net_wrench=_frozen(np.concatenate([f_net.reshape(3), m_net.reshape(3)])),
            joint_torques=_frozen(tau.reshape(-1)),
            torque_ratio=float(np.max(np.abs(tau.reshape(-1)) / np.asarray(hand.torque_limits))),
            objective=float(sol["f"]),
            terms={k: float(v) for k, v in zip(self._term_names, vals.reshape(-1))},
            max_violation=max_viol,
            success=ok,
            status=status,
            iterations=int(stats.get("iter_count", 0)),
            solve_time_s=elapsed,
            binding=binding,
        )

    def reset_warm_start(self) -> None:
        """Forget the previous multipliers (next solve starts cold)."""
        self._warm = None


_CACHE: dict[tuple, PlacementOptimizer] = {}


def plan_placement(
    hand,
    problem: PlacementProblem,
    q0: Any,
    *,
    pads: Sequence[str] | None = None,
    weights: PlacementWeights | None = None,
) -> PlacementResult:
    """One-call placement: builds (and caches per hand, pads and weights) the optimiser.

    Each call starts the solver cold, so its result does not depend on earlier calls.

    Args:
        hand: the :class:`~tactile_grasp.hand.model.Hand`.
        problem: :class:`PlacementProblem`.
        q0: current configuration [rad or m], (nq,).
        pads: contacting pads (default all).
        weights: :class:`PlacementWeights`.
    """
    key = (id(hand), tuple(pads or hand.pad_names), weights or PlacementWeights())
    opt = _CACHE.get(key)
    if opt is None or opt.hand is not hand:
        opt = _CACHE[key] = PlacementOptimizer(hand, pads, weights=weights)
    opt.reset_warm_start()
    return opt.solve(problem, q0)
