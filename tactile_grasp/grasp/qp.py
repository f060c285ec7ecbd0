"""Contact-force QP: forces that balance a wrench inside linearised friction cones.

Problem
-------
Unknowns per contact ``i``: the force ``f_i`` [N] (object frame; 3 components, 2 in the
plane) and, for a soft finger, the torsion expressed as an equivalent normal force
``nu_i = M_i / gamma_i`` [N] (the torsion is ``M_i = gamma_i nu_i`` [N m]). With the
external wrench ``w = [w_force; w_torque]`` on the object about the COG (gravity,
disturbances, task loads):

* balance:    ``sum_i f_i = -w_force``,  ``sum_i p_i x f_i + M_i n_i = -w_torque``;
* friction:   ``a_ik . f_i >= 0`` for the ``m`` facets of the inner pyramid
  (:func:`tactile_grasp.contact.friction.pyramid_facets`; exact 2-D cone in the plane);
* torsion:    ``|M_i| <= gamma_i f_n,i``  (``n_i . f_i - |nu_i| >= 0``);
* normal force bounds: ``f_min,i <= n_i . f_i <= f_max,i`` (stay in contact; sensor
  range or object damage).

Objectives
----------
* ``"min_norm"``: minimise ``sum_i |f_i|^2 + nu_i^2`` (least squeezing).
* ``"max_margin"`` (wrench-space coverage): for a grip budget ``B`` [N],
  ``sum_i f_n,i <= B``, maximise the smallest friction margin ``s`` [N] - the
  tangential force every contact can still take in its weakest direction before it
  reaches a pyramid facet: ``a_ik . f_i >= s``, ``s >= 0``. The LP is regularised into
  a strictly convex QP: minimise ``-B s + (rho/2) sum_i (|f_i|^2 + nu_i^2)`` with
  ``rho = 1e-2`` (dimensionless), which picks the smallest forces among the optimal
  margins; the LP optimum sits at a vertex, so for small ``rho`` the margin ``s`` is
  the LP's on most grasps (checked against a HiGHS LP in the tests). Where the LP's
  optimal face is flat in ``s`` the regulariser trades a little margin for smaller
  forces: on 20 feasible random 3-4-contact grasps (f_max 15 N) 3 fell short of the LP
  margin, by at most 0.36 % (conservative: the forces stay admissible).

Solvers
-------
The problem is solved through qpsolvers (``solver`` names the backend; OSQP is the
default). In a control loop the same structure is solved with slowly changing numbers,
so the optimal active set rarely changes: with OSQP, :class:`ContactForceQP` first
solves the dense KKT system of the previous solve's active set (a few dozen unknowns)
and accepts it only when it is primal feasible and every multiplier has its bound's
sign, which makes it the exact optimum; a few primal-dual active-set steps repair small
changes of the set; failing that, OSQP runs (``ForceSolution.solver`` says which). :class:`ContactForceQP` keeps one OSQP workspace with a fixed sparsity
pattern: new contact positions/normals/patches change only the numbers
(``update(Ax=...)``), a new wrench or new bounds change ``l``/``u``, and each solve is
warm-started from the previous one. ADMM runs to ``eps = 1e-3`` and the solution is
then polished (an exact KKT solve on the guessed active set), so the balance and the
cones hold to ~1e-12 N. Every returned OSQP solution is certified by the KKT
conditions, which for this convex QP make it the optimum: primal feasibility
(balance, facets, torsion, bounds to 1e-6 N, relative to the wrench when it exceeds
1), stationarity ``P x + q + A^T y = 0`` to the same tolerance (polishing can report
success on a point a millinewton off it), and the multipliers' signs. One that fails
continues ADMM to ``1e-6`` and polishes again, then to ``1e-10`` (where ADMM's own
point is taken if it passes, polished or not), and is finally re-solved cold with an
independent solver (Clarabel when installed). Torque rows are divided by the largest lever arm inside OSQP so all rows
are in N; with ``f_min = 0`` the normal-force rows are left free there (the facets
already imply ``f_n >= 0``, and redundant active rows slow ADMM). The compiled
OSQP solver is called directly when available (osqp >= 1.0), because the Python
wrapper's bookkeeping costs more than these small solves.

Infeasibility
-------------
When the solver reports infeasibility, a phase-1 LP (HiGHS) with exact balance and an
elastic slack per friction cone, torsion limit, normal-force bound and grip budget
finds the smallest total relaxation [N]; the constraints that must be relaxed are
named in ``ForceSolution.reason``. If even the balance cannot hold (the wrench is
outside the range of the grasp matrix), the reason says ``balance``. Infeasible
solutions carry NaN forces, never forces outside the cones. A total relaxation within
the phase-1 tolerance (1e-7 N, relative to the wrench when it exceeds 1) counts as
feasible: where the exact QP has no point (a grip limit 1e-7 N short of the load), it
is solved with every bound relaxed by that tolerance, and its forces meet the exact
bounds to it.
"""

from __future__ import annotations

import functools
import math
import time
import warnings
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from tactile_grasp._arrays import jsonable
from tactile_grasp._checks import as_array, check_name, check_positive
from tactile_grasp.contact.friction import check_n_edges
from tactile_grasp.exceptions import (
    ConfigurationError,
    InfeasibleError,
    InputError,
    NegativeValueError,
    OptionalDependencyError,
    SolverError,
)

from .contact import Contact, check_contacts

__all__ = [
    "OBJECTIVES",
    "ForceSolution",
    "ContactForceQP",
    "build_contact_force_problem",
    "solve_contact_forces",
]

OBJECTIVES = ("min_norm", "max_margin")
_RHO = 1e-2
_INF = np.inf
_PHASE1_TOL = 1e-7  # [N] total relaxation below which the phase-1 LP calls it feasible
_ACCURACY = 1e-6  # [N] balance / cone / bound accuracy a returned solution must meet
_OSQP_INF = 1e30  # OSQP_INFTY
_REFINE_EPS = (1e-6, 1e-10)  # ADMM tolerances tried when a polished solution fails
_AS_STEPS = 3  # primal-dual active-set steps before falling back to OSQP
_AS_TOL = 1e-9  # [-] feasibility / multiplier-sign tolerance, times the wrench scale


@dataclass(frozen=True)
class _Layout:
    """Where a solution's quantities sit in the QP's rows (shared by its solutions)."""

    n_contacts: int
    n_wrench: int
    n_facets: int
    norm_rows: np.ndarray
    fric_rows: np.ndarray


@dataclass(frozen=True, eq=False)
class ForceSolution:
    """Result of a contact-force solve.

    Attributes:
        forces: (n_contacts, dim) contact forces on the object [N], object frame
            (NaN when infeasible).
        torsions: (n_contacts,) torsional moments about the normals [N m] (0 for point
            contacts; NaN when infeasible).
        status: ``"optimal"`` or ``"infeasible"``.
        reason: for an infeasible problem, the constraints that bind (contact index
            and bound, or ``balance``); empty when optimal.
        max_violation: largest violation of any balance row, facet, torsion limit,
            normal-force bound or budget [N or N m] (NaN when infeasible).
        objective: ``"min_norm"`` or ``"max_margin"``.
        solve_time_s: wall time of the update + solve [s].
        iterations: solver iterations (0 when unknown).
        solver: backend name.
        warm: whether a kept workspace was warm-started.
        binding: machine-readable names of the binding constraints, e.g.
            ``("friction[1]", "f_max[0]")`` (see ``reason``).

    Computed on first access (so the control loop pays only for what it reads), NaN
    when infeasible: ``residual`` ``|G x + w|`` [N and N m, 2-norm of the mixed
    vector], ``residual_force`` [N], ``residual_torque`` [N m], ``normal_forces``
    ``n_i . f_i`` [N], ``friction_margins`` (smallest pyramid facet margin
    ``min_k a_ik . f_i`` [N], >= 0 inside the linearised cone), ``cone_margins``
    (exact cone ``mu f_n - |f_t|`` [N]), ``torsion_margins`` (``gamma f_n - |M|`` [N m],
    inf for point contacts), ``objective_value``.
    """

    forces: np.ndarray
    torsions: np.ndarray
    status: str
    reason: str
    max_violation: float
    objective: str
    solve_time_s: float
    iterations: int
    solver: str
    warm: bool = False
    binding: tuple[str, ...] = field(default_factory=tuple)
    # raw data behind the lazily computed attributes
    _rows: np.ndarray | None = field(default=None, repr=False)
    _wrench: np.ndarray | None = field(default=None, repr=False)
    _layout: _Layout | None = field(default=None, repr=False)
    _normals: np.ndarray | None = field(default=None, repr=False)
    _mu: np.ndarray | None = field(default=None, repr=False)
    _gamma: np.ndarray | None = field(default=None, repr=False)
    _x: np.ndarray | None = field(default=None, repr=False)
    _cost: tuple | None = field(default=None, repr=False)  # (P diagonal, q) or None

    @property
    def ok(self) -> bool:
        """``status == "optimal"``."""
        return self.status == "optimal"

    def _nan(self) -> np.ndarray:
        return np.full(len(self.forces), np.nan)

    @functools.cached_property
    def _balance(self) -> np.ndarray | None:
        if self._rows is None:
            return None
        return self._rows[: self._layout.n_wrench] + self._wrench

    @functools.cached_property
    def residual(self) -> float:
        """``|G x + w|`` [N and N m] (NaN when infeasible)."""
        return math.nan if self._balance is None else float(np.linalg.norm(self._balance))

    @functools.cached_property
    def residual_force(self) -> float:
        """Norm of the force rows of ``G x + w`` [N]."""
        if self._balance is None:
            return math.nan
        return float(np.linalg.norm(self._balance[: self.forces.shape[1]]))

    @functools.cached_property
    def residual_torque(self) -> float:
        """Norm of the torque rows of ``G x + w`` [N m]."""
        if self._balance is None:
            return math.nan
        return float(np.linalg.norm(self._balance[self.forces.shape[1] :]))

    @functools.cached_property
    def normal_forces(self) -> np.ndarray:
        """(n_contacts,) normal forces ``n_i . f_i`` [N]."""
        return self._nan() if self._rows is None else self._rows[self._layout.norm_rows]

    @functools.cached_property
    def friction_margins(self) -> np.ndarray:
        """(n_contacts,) smallest pyramid facet margins ``min_k a_ik . f_i`` [N]."""
        if self._rows is None:
            return self._nan()
        lay = self._layout
        return self._rows[lay.fric_rows].reshape(lay.n_contacts, lay.n_facets).min(axis=1)

    @functools.cached_property
    def cone_margins(self) -> np.ndarray:
        """(n_contacts,) exact-cone margins ``mu f_n - |f_t|`` [N] (NaN when infeasible)."""
        if self._rows is None:
            return self._nan()
        fn = self.normal_forces
        ft = self.forces - fn[:, None] * self._normals
        return self._mu * fn - np.sqrt((ft * ft).sum(axis=1))

    @functools.cached_property
    def torsion_margins(self) -> np.ndarray:
        """(n_contacts,) ``gamma f_n - |M|`` [N m] (inf for point contacts)."""
        if self._rows is None:
            return self._nan()
        out = self._gamma * self.normal_forces - np.abs(self.torsions)
        out[self._gamma == 0.0] = _INF
        return out

    @functools.cached_property
    def objective_value(self) -> float:
        """The QP objective at the solution (module docstring; NaN when infeasible)."""
        x = self._x
        if x is None:
            return math.nan
        if self._cost is None:  # min-norm: P = I, q = 0
            return 0.5 * float(x @ x)
        pdiag, q = self._cost
        return float(0.5 * (pdiag * x) @ x + q @ x)

    @property
    def min_margin(self) -> float:
        """Smallest friction margin over the contacts [N]."""
        return float(np.min(self.friction_margins))

    def raise_if_infeasible(self) -> ForceSolution:
        """Return self, or raise :class:`InfeasibleError` carrying ``reason``."""
        if not self.ok:
            raise InfeasibleError(
                f"contact-force QP infeasible: {self.reason}",
                reason=self.reason,
                solver=self.solver,
            )
        return self

    def as_dict(self) -> dict:
        """JSON-friendly summary (SI units; the NaN of an infeasible solve as None)."""
        return jsonable(
            {
                "status": self.status,
                "reason": self.reason,
                "binding": list(self.binding),
                "forces_N": self.forces.tolist(),
                "torsions_Nm": self.torsions.tolist(),
                "normal_forces_N": self.normal_forces.tolist(),
                "friction_margins_N": self.friction_margins.tolist(),
                "residual": self.residual,
                "max_violation": self.max_violation,
                "objective": self.objective,
                "objective_value": self.objective_value,
                "solve_time_s": self.solve_time_s,
                "iterations": self.iterations,
                "solver": self.solver,
            }
        )


# --------------------------------------------------------------------------- structure


class _Structure:
    """Fixed sparsity pattern and row/column layout of one problem family."""

    def __init__(self, contacts: tuple[Contact, ...], n_edges: int, objective: str):
        self.nc = len(contacts)
        self.d = contacts[0].dim
        self.nw = 6 if self.d == 3 else 3
        self.m = n_edges if self.d == 3 else 2
        self.soft = np.array([c.is_soft for c in contacts])
        self.models = tuple(c.model for c in contacts)
        self.max_margin = objective == "max_margin"
        d, m = self.d, self.m
        # columns
        self.fcol = []
        self.tcol = []
        col = 0
        for c in contacts:
            self.fcol.append(np.arange(col, col + d))
            col += d
            if c.is_soft:
                self.tcol.append(col)
                col += 1
            else:
                self.tcol.append(-1)
        self.nx = col  # forces and torsions
        self.fidx = np.array(self.fcol)
        self.tidx = np.array([t if t >= 0 else 0 for t in self.tcol])
        self.scol = col if self.max_margin else -1
        self.nv = col + (1 if self.max_margin else 0)
        # rows
        row = self.nw
        self.rfric = []
        self.rnorm = []
        self.rtors = []
        for _ in contacts:
            self.rfric.append(np.arange(row, row + m))
            row += m
        for _ in contacts:
            self.rnorm.append(row)
            row += 1
        for c in contacts:
            if c.is_soft:
                self.rtors.append(np.array([row, row + 1]))
                row += 2
            else:
                self.rtors.append(None)
        self.rbudget = row if self.max_margin else -1
        self.rs = row + 1 if self.max_margin else -1
        self.nrows = row + (2 if self.max_margin else 0)
        self.fric_rows = np.concatenate(self.rfric)
        self.norm_rows = np.array(self.rnorm)
        self.layout = _Layout(self.nc, self.nw, self.m, self.norm_rows, self.fric_rows)
        # pattern: fill with ones
        self.dense = np.zeros((self.nrows, self.nv))
        self._fill_pattern()
        mask = self.dense != 0.0
        cols, rows = np.nonzero(mask.T)  # column-major order = CSC order
        self.pat_rows, self.pat_cols = rows, cols
        indptr = np.zeros(self.nv + 1, dtype=np.int64)
        np.add.at(indptr, cols + 1, 1)
        self.indptr = np.cumsum(indptr)
        self.dense[:] = 0.0
        self.fric_scale = math.cos(math.pi / m) if self.d == 3 else 1.0

    def _fill_pattern(self) -> None:
        a, d = self.dense, self.d
        for i in range(self.nc):
            fc = self.fcol[i]
            a[np.arange(d), fc] = 1.0  # identity force block
            a[d:, fc] = 1.0  # torque block p x (.)
            if d == 3:
                a[3 + np.arange(3), fc] = 0.0  # skew matrix: structural zero diagonal
            a[self.rfric[i][:, None], fc[None, :]] = 1.0
            a[self.rnorm[i], fc] = 1.0
            if self.tcol[i] >= 0:
                a[d:, self.tcol[i]] = 1.0
                a[self.rtors[i][:, None], fc[None, :]] = 1.0
                a[self.rtors[i], self.tcol[i]] = 1.0
            if self.max_margin:
                a[self.rbudget, fc] = 1.0
        if self.max_margin:
            a[self.fric_rows, self.scol] = 1.0
            a[self.rs, self.scol] = 1.0

    def check_same(self, contacts: tuple[Contact, ...]) -> None:
        if len(contacts) != self.nc or contacts[0].dim != self.d:
            raise ConfigurationError(
                f"contacts: the QP was built for {self.nc} contacts of dimension {self.d}, "
                f"got {len(contacts)} of dimension {contacts[0].dim}; build a new ContactForceQP"
            )
        models = tuple(c.model for c in contacts)
        if models != self.models:
            raise ConfigurationError(
                f"contacts: contact models {models} differ from {self.models} the QP was "
                "built for; build a new ContactForceQP"
            )


_EYE3 = np.eye(3)
# skew matrices [e_j]x of the coordinate axes: [e_j]x n = e_j x n
_AXIS_SKEW = np.array(
    [
        [[0.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]],
        [[0.0, 0.0, 1.0], [0.0, 0.0, 0.0], [-1.0, 0.0, 0.0]],
        [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 0.0]],
    ]
)


def _bases(normals: np.ndarray) -> np.ndarray:
    """Vectorised tangent bases (friction.tangent_basis's rule): (k, 2, 3) [t1; t2].

    ``t1 = (e x n) / s`` and ``t2 = n x t1 = (e - n (n . e)) / s`` with
    ``s = |e x n| = sqrt(1 - (n . e)^2)``, ``e`` the axis of smallest ``|n . e|``.
    """
    k = normals.shape[0]
    idx = np.abs(normals).argmin(axis=1)
    ne = normals[np.arange(k), idx]
    inv = 1.0 / np.sqrt(1.0 - ne * ne)
    out = np.empty((k, 2, 3))
    out[:, 0] = (_AXIS_SKEW[idx] @ normals[:, :, None])[:, :, 0] * inv[:, None]
    out[:, 1] = (_EYE3[idx] - normals * ne[:, None]) * inv[:, None]
    return out


_SKEW_SRC = np.array([2, 1, 2, 0, 1, 0])  # p component of each skew entry
_SKEW_SIGN = np.array([-1.0, 1.0, 1.0, -1.0, -1.0, 1.0])
_SKEW_AT = ((0, 1), (0, 2), (1, 0), (1, 2), (2, 0), (2, 1))  # (torque row, force col)


class _Numbers:
    """The numbers of one instance: contacts -> A (dense and CSC data), facets, gammas.

    The static entries (identity, +-1) are written once by the first instance; later
    instances only scatter the entries that depend on the contacts.
    """

    def __init__(self, st: _Structure, contacts: tuple[Contact, ...]):
        self.positions = np.array([c.position for c in contacts])
        self.normals = n = np.array([c.normal for c in contacts])
        self.mu = np.array([c.mu for c in contacts])
        self.gamma = np.array([c.torsion_coefficient or 0.0 for c in contacts])
        if not hasattr(st, "flat_skew"):
            _index_blocks(st)
        d, flat = st.d, st.dense.reshape(-1)
        if d == 3:
            # facets (nc, m, 3): mu cos(pi/m) n - (cos ph t1 + sin ph t2)
            self.facets = ((st.fric_scale * self.mu)[:, None] * n)[:, None, :] - st.cs @ _bases(n)
            flat[st.flat_skew] = (self.positions[:, _SKEW_SRC] * _SKEW_SIGN).reshape(-1)
            if self.gamma.any():
                soft_n = n[st.soft]
                flat[st.flat_gn] = (self.gamma[st.soft][:, None] * soft_n).reshape(-1)
                flat[st.flat_tors] = np.repeat(soft_n, 2, axis=0).reshape(-1)
        else:
            t = np.stack([-n[:, 1], n[:, 0]], axis=1)
            mn = self.mu[:, None] * n
            self.facets = np.stack([mn - t, mn + t], axis=1)
            p = self.positions
            flat[st.flat_skew] = np.stack([-p[:, 1], p[:, 0]], axis=1).reshape(-1)
        flat[st.flat_fric] = self.facets.reshape(-1)
        flat[st.flat_norm] = n.reshape(-1)
        if st.max_margin:
            flat[st.flat_budget] = n.reshape(-1)
        self.ax = flat[st.flat_pat]


def _index_blocks(st: _Structure) -> None:
    """Static entries into ``st.dense`` and flat indices of the contact-dependent ones."""
    a, d, nv = st.dense, st.d, st.nv
    a[:] = 0.0

    def flat(rows, cols):
        return (np.asarray(rows) * nv + np.asarray(cols)).reshape(-1)

    skew, fric, norm, gn, tors, budget = [], [], [], [], [], []
    for i in range(st.nc):
        fc = st.fcol[i]
        a[np.arange(d), fc] = 1.0
        if d == 3:
            skew.append(flat([3 + r for r, _ in _SKEW_AT], [fc[c] for _, c in _SKEW_AT]))
        else:
            skew.append(flat([2, 2], fc))
        fric.append(flat(st.rfric[i][:, None], fc[None, :]))
        norm.append(flat(st.rnorm[i], fc))
        if st.tcol[i] >= 0:
            tc = st.tcol[i]
            gn.append(flat([3, 4, 5], [tc] * 3))
            tors.append(flat(st.rtors[i][:, None], fc[None, :]))
            a[st.rtors[i], tc] = [-1.0, 1.0]
        if st.max_margin:
            budget.append(flat(st.rbudget, fc))
    if st.max_margin:
        a[st.fric_rows, st.scol] = -1.0
        a[st.rs, st.scol] = 1.0

    def cat(parts):
        return np.concatenate(parts) if parts else np.zeros(0, dtype=np.int64)

    st.flat_skew, st.flat_fric, st.flat_norm = cat(skew), cat(fric), cat(norm)
    st.flat_gn, st.flat_tors, st.flat_budget = cat(gn), cat(tors), cat(budget)
    st.flat_pat = st.pat_rows * nv + st.pat_cols
    ph = 2.0 * np.pi * np.arange(st.m) / st.m + np.pi / st.m
    st.cs = np.stack([np.cos(ph), np.sin(ph)], axis=1)  # (m, 2)
    st.dense_x = a[:, : st.nx]  # a view: always the current numbers


def _per_contact(name: str, value, nc: int) -> np.ndarray:
    want = f"a number or an array of {nc} numbers in N"
    try:
        raw = np.asarray(value)
        if raw.dtype.kind not in "iuf":  # text ("2" was read as 2 N), bools, objects
            raise TypeError(raw.dtype)
        arr = np.array(np.broadcast_to(raw.astype(float, copy=False), (nc,)))
    except (TypeError, ValueError) as exc:  # ragged, not numeric, not broadcastable
        raise InputError(name, value, want) from exc
    if np.any(np.isnan(arr)):
        raise InputError(name, value, "numbers in N, not NaN")
    return arr


def _broadcast_bounds(st: _Structure, f_min, f_max) -> tuple[np.ndarray, np.ndarray]:
    lo = _per_contact("f_min", f_min, st.nc)
    hi = _per_contact("f_max", f_max, st.nc)
    if not np.all(np.isfinite(lo)):
        raise InputError("f_min", f_min, "finite normal forces >= 0 in N")
    if np.any(lo < 0):
        raise NegativeValueError("f_min", f_min, "normal forces >= 0 in N")
    if np.any(hi <= 0):
        raise NegativeValueError("f_max", f_max, "normal forces > 0 in N (inf allowed)")
    if np.any(lo > hi):
        raise InputError("f_max", f_max, f"f_max >= f_min = {f_min!r} for every contact")
    return lo, hi


# --------------------------------------------------------------------------- the QP


class ContactForceQP:
    """A contact-force QP that keeps its solver workspace for repeated solves.

    Build it once for a grasp's structure (number of contacts, dimension, contact
    models, ``n_edges``, objective); then :meth:`solve` with new wrenches and, when the
    contacts move, new contacts with the same structure. With ``solver="osqp"`` the
    OSQP workspace is kept and warm-started (only the numbers are updated); any other
    qpsolvers backend is called cold on each solve.

    Args:
        contacts: sequence of :class:`~tactile_grasp.grasp.Contact`.
        f_min: minimum normal force per contact [N] (>= 0), scalar or (n_contacts,).
        f_max: maximum normal force per contact [N] (> 0, inf allowed).
        objective: ``"min_norm"`` or ``"max_margin"``.
        n_edges: friction-pyramid edges (>= 3; planar cones are exact).
        grip_budget: total normal force budget ``B`` [N] for ``"max_margin"``; default
            ``sum(f_max)`` when finite.
        solver: qpsolvers backend name (``"osqp"`` keeps a warm workspace).
        eps_abs: absolute ADMM tolerance of OSQP before polishing [N].
        eps_rel: relative ADMM tolerance of OSQP before polishing (dimensionless).
        active_set: reuse the previous solve's active set (OSQP backend only): the
            KKT system of that set is solved directly and accepted only if it is
            primal feasible and its multipliers have the right signs (then it is the
            exact optimum); otherwise OSQP runs warm. ``False``: OSQP on every solve.
    """

    def __init__(
        self,
        contacts,
        f_min=0.0,
        f_max=_INF,
        objective: str = "min_norm",
        n_edges: int = 8,
        grip_budget: float | None = None,
        solver: str = "osqp",
        eps_abs: float = 1e-3,
        eps_rel: float = 1e-3,
        active_set: bool = True,
    ):
        cs = check_contacts(contacts)
        self.objective = check_name("objective", objective, OBJECTIVES)
        self.n_edges = check_n_edges(n_edges)
        self.solver = _check_solver(solver)
        self.eps_abs = check_positive("eps_abs", eps_abs, "N")
        self.eps_rel = check_positive("eps_rel", eps_rel)
        st = self._st = _Structure(cs, self.n_edges, self.objective)
        self._contacts = cs
        self._num = _Numbers(st, cs)
        # torque rows are divided by a lever length [m] so every row is in N
        lever = max(float(np.linalg.norm(c.position)) for c in cs)
        self._row_scale = np.ones(st.nrows)
        self._row_scale[st.d : st.nw] = 1.0 / (lever if lever > 0 else 1.0)
        self._ax_scale = self._row_scale[st.pat_rows]
        self.f_min, self.f_max = _broadcast_bounds(st, f_min, f_max)
        self.grip_budget = self._budget(grip_budget)
        self._osqp = None
        self._fast = False
        self.active_set = bool(active_set)
        self._a_stale = False  # OSQP's A lags the contacts (see update_contacts)
        self._wset: np.ndarray | None = None  # rows of the last optimal active set
        self._wlow: np.ndarray | None = None  # True where that row is at its lower bound
        self._base_bounds()
        self._set_wrench(np.zeros(st.nw))
        self._p, self._q = self._p_q()
        self._pdiag = self._p.diagonal()

    # ----------------------------------------------------------------- configuration
    @property
    def contacts(self) -> tuple[Contact, ...]:
        """The contacts of the last solve (or of the constructor)."""
        return self._contacts

    @property
    def n_variables(self) -> int:
        """Number of QP unknowns."""
        return self._st.nv

    @property
    def n_constraints(self) -> int:
        """Number of constraint rows (balance, facets, normal bounds, torsion, budget)."""
        return self._st.nrows

    def _budget(self, grip_budget) -> float:
        if self.objective != "max_margin":
            if grip_budget is not None:
                try:
                    b = float(grip_budget)
                except (TypeError, ValueError) as exc:
                    raise InputError("grip_budget", grip_budget, "None or a number") from exc
                if b != _INF:  # NaN too
                    raise InputError(
                        "grip_budget", grip_budget, "None (or inf) unless objective='max_margin'"
                    )
            return _INF
        if grip_budget is None:
            total = float(np.sum(self.f_max))
            if not np.isfinite(total):
                raise InputError(
                    "grip_budget",
                    grip_budget,
                    "a total normal force in N for objective='max_margin' "
                    "(or finite f_max, whose sum is the default)",
                )
            return total
        return check_positive("grip_budget", grip_budget, "N")

    def _base_bounds(self) -> None:
        """Bounds of every row but the balance (unscaled, exact; and scaled for OSQP)."""
        st = self._st
        lo = np.zeros(st.nrows)
        hi = np.full(st.nrows, _INF)
        lo[st.norm_rows] = self.f_min
        hi[st.norm_rows] = self.f_max
        if st.max_margin:
            lo[st.rbudget] = -_INF
            hi[st.rbudget] = self.grip_budget
        self._lo, self._hi = lo, hi
        self._lo_bal, self._hi_bal = lo[: st.nw], hi[: st.nw]  # views
        # OSQP copy: the facets already imply f_n >= 0, so f_min = 0 rows are left free
        # (redundant active rows slow ADMM and make polishing degenerate)
        lo_s = lo * self._row_scale
        lo_s[st.norm_rows[self.f_min == 0.0]] = -_INF
        self._l = np.clip(lo_s, -_OSQP_INF, _OSQP_INF)
        self._u = np.clip(hi * self._row_scale, -_OSQP_INF, _OSQP_INF)
        self._l_bal, self._u_bal = self._l[: st.nw], self._u[: st.nw]  # views
        # rows by bound type, for the multiplier sign test (balance rows excluded)
        fin_l = self._l > -_OSQP_INF
        fin_u = self._u < _OSQP_INF
        rest = np.arange(st.nrows) >= st.nw
        # +1 where y must be <= 0 (lower bound only), -1 where y must be >= 0 (upper only)
        self._sign_test = np.where(rest & ~fin_u, 1.0, 0.0) - np.where(rest & ~fin_l, 1.0, 0.0)
        both = rest & fin_l & fin_u & (self._l < self._u)
        self._two_sided = np.nonzero(both)[0]
        row_contact = np.full(st.nrows, -1)
        row_contact[st.norm_rows] = np.arange(st.nc)
        self._two_sided_contact = row_contact[self._two_sided]
        self._neg_bal_scale = -self._row_scale[: st.nw]

    def _set_wrench(self, w: np.ndarray) -> None:
        """The balance rows' bounds ``l = u = -w`` (unscaled copy and scaled OSQP rows)."""
        self._wrench = w
        self._wscale = max(1.0, float(np.abs(w).max()))  # [N], for the tolerances
        self._lo_bal[:] = self._hi_bal[:] = -w  # unscaled, for the checks
        ws = w * self._neg_bal_scale
        self._l_bal[:] = self._u_bal[:] = ws

    def _p_q(self) -> tuple[sp.csc_matrix, np.ndarray]:
        st = self._st
        diag = np.ones(st.nv)
        q = np.zeros(st.nv)
        if st.max_margin:
            diag[: st.nx] = _RHO
            diag[st.scol] = 0.0
            q[st.scol] = -self.grip_budget
        return sp.diags(diag, format="csc"), q

    def _a_matrix(self, scaled: bool = False) -> sp.csc_matrix:
        st = self._st
        data = self._num.ax * self._ax_scale if scaled else self._num.ax.copy()
        return sp.csc_matrix((data, st.pat_rows.copy(), st.indptr.copy()), shape=(st.nrows, st.nv))

    def update_contacts(self, contacts) -> None:
        """New contact numbers (positions, normals, mu, gamma), same structure."""
        cs = check_contacts(contacts)
        self._st.check_same(cs)
        self._contacts = cs
        self._num = _Numbers(self._st, cs)
        # OSQP gets the new matrix only when it runs (the active-set path may not need it)
        self._a_stale = self._osqp is not None

    def _push_matrix(self) -> None:
        ax = self._num.ax * self._ax_scale
        if self._fast:
            self._osqp._solver.update_data_mat(P_x=None, P_i=None, A_x=ax, A_i=None)
        else:
            self._osqp.update(Ax=ax)
        self._a_stale = False

    def set_bounds(self, f_min=None, f_max=None, grip_budget=None) -> None:
        """New normal-force bounds [N] and/or grip budget [N] (``None`` keeps them)."""
        lo, hi = _broadcast_bounds(
            self._st,
            self.f_min if f_min is None else f_min,
            self.f_max if f_max is None else f_max,
        )
        self.f_min, self.f_max = lo, hi
        if self.objective == "max_margin":
            self.grip_budget = self._budget(
                grip_budget if grip_budget is not None else self.grip_budget
            )
        elif grip_budget is not None:
            self._budget(grip_budget)  # raises: a budget needs objective="max_margin"
        w = self._wrench
        self._base_bounds()
        self._set_wrench(w)
        self._p, self._q = self._p_q()
        self._pdiag = self._p.diagonal()
        if self._osqp is not None:
            self._osqp.update(q=self._q)

    # ----------------------------------------------------------------- inspection
    def problem(self, wrench):
        """The qpsolvers ``Problem`` for ``wrench`` (for inspection or other solvers).

        Rows with equal bounds become equalities ``A x = b``; the others ``G x <= h``.

        Args:
            wrench: external wrench on the object about the COG [N, N m], (6,) or (3,).
        """
        import qpsolvers

        w = _check_wrench(wrench, self._st.nw)
        self._set_wrench(w)
        lo, hi = self._lo, self._hi
        a = self._a_matrix().toarray()
        eq = lo == hi
        up = ~eq & np.isfinite(hi)
        low = ~eq & np.isfinite(lo)
        return qpsolvers.Problem(
            P=sp.csc_matrix(self._p),
            q=self._q.copy(),
            G=sp.csc_matrix(np.vstack([a[up], -a[low]])),
            h=np.concatenate([hi[up], -lo[low]]),
            A=sp.csc_matrix(a[eq]),
            b=lo[eq].copy(),
        )

    # ----------------------------------------------------------------- solving
    def _setup_osqp(self) -> None:
        import osqp

        version = getattr(osqp, "__version__", "0")
        if int(version.split(".")[0]) < 1:
            raise OptionalDependencyError(
                "the warm contact-force QP (osqp >= 1.0 API)", "osqp>=1.0"
            )
        solver = osqp.OSQP()
        try:
            solver.setup(
                sp.triu(self._p, format="csc"),
                self._q,
                self._a_matrix(scaled=True),
                self._l,
                self._u,
                eps_abs=self.eps_abs,
                eps_rel=self.eps_rel,
                eps_prim_inf=1e-7,
                eps_dual_inf=1e-7,
                rho=1.0,
                polishing=True,
                polish_refine_iter=3,
                max_iter=4000,
                check_termination=5,
                warm_starting=True,
                verbose=False,
            )
        except Exception as exc:  # OSQP raises its own ValueError/OSQPException
            raise SolverError(f"OSQP setup failed: {exc}", solver="osqp") from exc
        self._osqp = solver
        # osqp >= 1.0: call the compiled solver directly (the Python wrapper's update/
        # solve bookkeeping costs more than the solve itself on these small problems)
        inner = getattr(solver, "_solver", None)
        self._fast = all(
            hasattr(inner, a) for a in ("update_data_vec", "update_data_mat", "solve", "solution")
        )

    def _osqp_solve(self) -> tuple[np.ndarray, np.ndarray, int, int, int]:
        """(x, y, status_val, status_polish, iterations) of one warm OSQP solve."""
        o = self._osqp
        if self._fast:
            inner = o._solver
            inner.update_data_vec(q=None, l=self._l, u=self._u)
            inner.solve()
            info, sol = inner.info, inner.solution
            return np.array(sol.x), np.array(sol.y), info.status_val, info.status_polish, info.iter
        o.update(l=self._l, u=self._u)
        res = o.solve(raise_error=False)
        info = res.info
        return np.array(res.x), np.array(res.y), info.status_val, info.status_polish, info.iter

    def _multipliers_ok(self, y: np.ndarray, out: ForceSolution) -> bool:
        """KKT sign test of a polished solution.

        Polishing solves the KKT system of a guessed active set exactly, so stationarity
        holds; it is optimal iff every multiplier has the sign of its bound (OSQP:
        ``y < 0`` at a lower bound, ``y > 0`` at an upper one) and two-sided rows are
        at the bound their multiplier points to. A wrong guess fails this test.
        """
        # y scales like the forces: tolerance relative to the wrench [N]. Rows that are
        # free in OSQP (f_min = 0, f_max = inf) are never in a polished active set, so
        # their multipliers are exactly 0.
        tol = 1e-7 * self._wscale
        if (self._sign_test * y).max() > tol:
            return False
        if self._two_sided.size:
            yt = y[self._two_sided]
            fn = out.normal_forces[self._two_sided_contact]
            ftol = _ACCURACY * self._wscale
            hi = self.f_max[self._two_sided_contact]
            lo = self.f_min[self._two_sided_contact]
            if ((yt > tol) & (fn < hi - ftol)).any() or ((yt < -tol) & (fn > lo + ftol)).any():
                return False
        return True

    def solve(self, wrench, contacts=None) -> ForceSolution:
        """Solve for the forces that balance ``wrench``.

        Args:
            wrench: external wrench on the object about the COG [N, N m], (6,) or
                planar (3,) ``[fx, fy, mz]``; the contacts supply ``-wrench``.
            contacts: new contacts of the same structure (optional).

        Returns:
            :class:`ForceSolution` (``status="infeasible"`` with a reason when no
            admissible forces exist).
        """
        t0 = time.perf_counter()
        w = _check_wrench(wrench, self._st.nw)
        if contacts is not None:
            self.update_contacts(contacts)
        self._set_wrench(w)
        if self.solver != "osqp":
            return self._solve_qpsolvers(w, t0)
        if self.active_set and self._wset is not None:
            out = self._active_set_solve(t0)
            if out is not None:
                return out
        self._wset = None  # set again by a certified OSQP solution
        warm = self._osqp is not None
        if not warm:
            self._setup_osqp()
        elif self._a_stale:
            self._push_matrix()
        try:
            x, y, status, polished, iters = self._osqp_solve()
            elapsed = time.perf_counter() - t0
            if status == 1:  # OSQP_SOLVED
                out = self._result(x, elapsed, int(iters), "osqp", warm)
                if self._certified(out, y, polished):
                    self._remember(y)
                    return out
                # the polished active set was wrong: tighter ADMM, then polish again
                try:
                    for eps in _REFINE_EPS:
                        self._osqp.update_settings(eps_abs=eps, eps_rel=eps)
                        x, y, status, polished, more = self._osqp_solve()
                        iters += more
                        if status != 1:
                            break
                        out = self._result(x, time.perf_counter() - t0, int(iters), "osqp", warm)
                        if self._certified(out, y, polished):
                            self._remember(y)
                            return out
                    if status == 1 and self._certified(out, y, None):
                        return out  # ADMM's point at 1e-10; its active set is not kept
                finally:
                    self._osqp.update_settings(eps_abs=self.eps_abs, eps_rel=self.eps_rel)
                elapsed = time.perf_counter() - t0
        except SolverError:
            raise
        except Exception as exc:  # pragma: no cover - defensive: never leak OSQP errors
            raise SolverError(f"OSQP solve failed: {exc}", solver="osqp") from exc
        if status in (3, 4):  # primal infeasible (inaccurate)
            diag = self._infeasible(w, elapsed, "osqp")
            if diag is not None:
                return diag
        # not converged or not accurate: an independent cold solve, then diagnose
        return self._solve_qpsolvers(w, t0, fallback=True)

    def _remember(self, y: np.ndarray) -> None:
        """Keep the active set of a certified polished OSQP solution.

        Polishing zeroes the multipliers of the rows it guessed inactive, so the active
        rows are the balance rows and those with ``y != 0`` (``y < 0``: lower bound).
        """
        act = y != 0.0
        act[: self._st.nw] = True
        rows = np.flatnonzero(act)
        if rows.size > self._st.nv:  # degenerate vertex (e.g. max-margin ties): no reuse
            self._wset = None
            return
        self._wset, self._wlow = rows, y[rows] < 0.0

    def _active_set_solve(self, t0: float) -> ForceSolution | None:
        """Exact solve on the previous active set, updated by primal-dual steps.

        With the working set ``W`` (balance rows and the bounds taken as equalities) the
        KKT system ``[P -A_W^T; A_W 0] [x; lam] = [-q; b_W]`` is solved densely. The
        point is the optimum iff every other row holds (to ``1e-9`` of the wrench
        scale) and each multiplier has its bound's sign (``lam >= 0`` at a lower bound,
        ``<= 0`` at an upper one). Otherwise ``W`` keeps the rows with the right sign
        and gains the violated ones (a primal-dual active-set step, which converges in
        a few steps when the wrench moves smoothly), at most ``_AS_STEPS`` times; then
        None (the caller runs OSQP). Rank-deficient sets (more active rows than
        unknowns, e.g. a contact at the cone apex or the ties of a max-margin vertex)
        give None as well, and are not kept.
        """
        st = self._st
        nv, nw = st.nv, st.nw
        a, lo, hi = st.dense, self._lo, self._hi
        tol = _AS_TOL * self._wscale
        w_rows, low = self._wset, self._wlow
        for step in range(1, _AS_STEPS + 1):
            k = w_rows.size
            if k > nv:
                break
            aw = a[w_rows]
            n = nv + k
            kkt = np.zeros((n, n))
            kkt.flat[: nv * (n + 1) : n + 1] = self._pdiag
            kkt[:nv, nv:] = -aw.T
            kkt[nv:, :nv] = aw
            rhs = np.empty(n)
            rhs[:nv] = -self._q
            rhs[nv:] = np.where(low, lo[w_rows], hi[w_rows])
            try:
                sol = np.linalg.solve(kkt, rhs)
            except np.linalg.LinAlgError:
                break
            r = a @ sol[:nv]
            below, above = lo - r, r - hi
            bad_row = np.maximum(below, above) > tol
            signed = np.where(low, sol[nv:], -sol[nv:])
            signed[:nw] = 0.0  # balance rows: free multipliers
            bad_lam = signed < -tol
            if not bad_row.any() and not bad_lam.any():
                if not np.abs(kkt @ sol - rhs).max() <= tol:  # (catches NaN too)
                    break
                self._wset, self._wlow = w_rows, low
                return self._result(sol[:nv], time.perf_counter() - t0, step, "active-set", True)
            new = np.flatnonzero(bad_row)
            w_rows = np.concatenate([w_rows[~bad_lam], new])
            low = np.concatenate([low[~bad_lam], below[new] > above[new]])
            order = np.argsort(w_rows, kind="stable")
            w_rows, low = w_rows[order], low[order]
        return None

    def _certified(self, out: ForceSolution, y: np.ndarray, polished: int) -> bool:
        """Primal feasible to 1e-6 N, stationary and KKT multiplier signs right; polished
        (``polished == 1``), or ADMM's own point when ``polished`` is None (the last,
        1e-10 tolerance, where polishing can fail on a degenerate active set)."""
        return (
            (polished is None or polished == 1)
            and self._accurate(out)
            and self._stationary(out._x, y)
            and self._multipliers_ok(y, out)
        )

    def _stationary(self, x: np.ndarray, y: np.ndarray) -> bool:
        """``P x + q + A^T y = 0`` to ``1e-6`` of the wrench scale [N].

        OSQP's polish solves the guessed active set's KKT system with its own
        regularisation and refinement steps; it can report success on a point whose
        gradient is off by a millinewton (a random 4-contact grasp: 1.8e-3), which the
        sign test alone does not see. ``y`` belongs to OSQP's row-scaled ``A``.
        """
        st = self._st
        g = self._pdiag * x + self._q + st.dense.T @ (self._row_scale * y)
        return bool(np.abs(g).max() <= _ACCURACY * self._wscale)

    def _accurate(self, out: ForceSolution) -> bool:
        return out.max_violation <= _ACCURACY * self._wscale

    def _solve_qpsolvers(self, w: np.ndarray, t0: float, fallback: bool = False):
        import qpsolvers

        problem = self.problem(w)
        name = self.solver
        if fallback:
            name = "clarabel" if "clarabel" in qpsolvers.available_solvers else "osqp"
        kwargs = {}
        if name == "osqp":
            kwargs = {"eps_abs": 1e-9, "eps_rel": 1e-9, "polishing": True, "max_iter": 100000}
        try:
            with warnings.catch_warnings():
                # status warnings of the backend: the status is handled below
                warnings.simplefilter("ignore")
                sol = qpsolvers.solve_problem(problem, solver=name, **kwargs)
        except Exception as exc:  # qpsolvers/backends raise many types
            raise SolverError(f"{name} failed on the contact-force QP: {exc}", solver=name) from exc
        elapsed = time.perf_counter() - t0
        if sol.found and sol.x is not None and np.all(np.isfinite(sol.x)):
            out = self._result(np.asarray(sol.x, dtype=float), elapsed, 0, name, False)
            if self._accurate(out):
                return out
        diag = self._infeasible(w, elapsed, name)
        if diag is not None:
            return diag
        # feasible to the phase-1 tolerance but not exactly (a grip limit a fraction of
        # a micronewton short): the QP with every bound relaxed by that tolerance holds
        # the phase-1 point, and its optimum meets the exact bounds to the tolerance
        out = self._relaxed_solve(w, t0, name, kwargs)
        if out is not None:
            return out
        raise SolverError(
            f"{name} did not solve the contact-force QP to {_ACCURACY:g} N "
            "although the phase-1 LP finds it feasible",
            solver=name,
        )

    def _relaxed_solve(self, w, t0, name, kwargs) -> ForceSolution | None:
        """The QP with every bound but the balance relaxed by the phase-1 tolerance
        ``_PHASE1_TOL`` (times the wrench scale) [N], which the phase-1 LP's point
        meets when it calls the problem feasible; the solution, judged on the exact
        bounds, is returned when it meets them to ``_ACCURACY``, else None."""
        import qpsolvers

        st = self._st
        delta = _PHASE1_TOL * self._wscale
        lo, hi = self._lo[st.nw :].copy(), self._hi[st.nw :].copy()
        try:
            self._lo[st.nw :] -= delta
            self._hi[st.nw :] += delta
            problem = self.problem(w)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                sol = qpsolvers.solve_problem(problem, solver=name, **kwargs)
        except Exception as exc:  # qpsolvers/backends raise many types
            raise SolverError(f"{name} failed on the contact-force QP: {exc}", solver=name) from exc
        finally:
            self._lo[st.nw :], self._hi[st.nw :] = lo, hi
        if not (sol.found and sol.x is not None and np.all(np.isfinite(sol.x))):
            return None
        out = self._result(np.asarray(sol.x, dtype=float), time.perf_counter() - t0, 0, name, False)
        return out if self._accurate(out) else None

    # ----------------------------------------------------------------- results
    def _result(self, x, elapsed, iters, solver, warm) -> ForceSolution:
        st, num = self._st, self._num
        # one product gives the balance, facet, normal and torsion rows; the
        # violation of every row is checked here, the rest is derived on access
        r = st.dense_x @ x[: st.nx]
        viol = float(np.maximum(self._lo - r, r - self._hi).max())
        return ForceSolution(
            forces=x[st.fidx],
            torsions=x[st.tidx] * num.gamma,  # gamma = 0 for point contacts
            status="optimal",
            reason="",
            max_violation=max(viol, 0.0),
            objective=self.objective,
            solve_time_s=elapsed,
            iterations=iters,
            solver=solver,
            warm=warm,
            _rows=r,
            _wrench=self._wrench,
            _layout=st.layout,
            _normals=num.normals,
            _mu=num.mu,
            _gamma=num.gamma,
            _x=x,
            _cost=(self._pdiag, self._q) if st.max_margin else None,
        )

    def _infeasible(self, w, elapsed, solver) -> ForceSolution | None:
        """An infeasible ForceSolution, or None when the phase-1 LP finds it feasible."""
        binding, reason = self.diagnose(w)
        if not binding:
            return None
        st = self._st
        return ForceSolution(
            forces=np.full((st.nc, st.d), np.nan),
            torsions=np.full(st.nc, np.nan),
            status="infeasible",
            reason=reason,
            max_violation=math.nan,
            objective=self.objective,
            solve_time_s=elapsed,
            iterations=0,
            solver=solver,
            binding=binding,
        )

    def diagnose(self, wrench) -> tuple[tuple[str, ...], str]:
        """Phase-1 LP: which constraints must be relaxed for ``wrench`` to be held.

        Args:
            wrench: external wrench on the object about the COG [N, N m].

        Returns:
            ``(binding, reason)``: names like ``"friction[1]"``, ``"f_max[0]"``,
            ``"balance"`` and a readable sentence; ``((), "")`` when feasible.
        """
        from scipy.optimize import linprog

        st, num = self._st, self._num
        w = _check_wrench(wrench, st.nw)
        a = st.dense[:, : st.nx]
        nc = st.nc
        soft_idx = [i for i in range(nc) if st.soft[i]]
        hi_idx = [i for i in range(nc) if np.isfinite(self.f_max[i])]
        use_budget = np.isfinite(self.grip_budget)
        names = (
            [f"friction[{i}]" for i in range(nc)]
            + [f"torsion[{i}]" for i in soft_idx]
            + [f"f_min[{i}]" for i in range(nc)]
            + [f"f_max[{i}]" for i in hi_idx]
            + (["grip_budget"] if use_budget else [])
        )
        ns = len(names)
        nv = st.nx + ns
        rows, rhs = [], []

        def add(row_x, slack_j, b):
            r = np.zeros(nv)
            r[: st.nx] = row_x
            r[st.nx + slack_j] = -1.0
            rows.append(r)
            rhs.append(b)

        j = 0
        for i in range(nc):  # -(a_k . f) - s_i <= 0
            for r in st.rfric[i]:
                add(-a[r], j, 0.0)
            j += 1
        for i in soft_idx:
            for r in st.rtors[i]:
                add(-a[r], j, 0.0)
            j += 1
        for i in range(nc):  # -n.f - s <= -f_min
            add(-a[st.rnorm[i]], j, -self.f_min[i])
            j += 1
        for i in hi_idx:  # n.f - s <= f_max
            add(a[st.rnorm[i]], j, self.f_max[i])
            j += 1
        if use_budget:
            add(a[st.norm_rows].sum(axis=0), j, self.grip_budget)
            j += 1
        a_eq = np.zeros((st.nw, nv))
        a_eq[:, : st.nx] = a[: st.nw]
        c = np.zeros(nv)
        c[st.nx :] = 1.0
        bounds = [(None, None)] * st.nx + [(0.0, None)] * ns
        res = linprog(
            c,
            A_ub=np.array(rows),
            b_ub=np.array(rhs),
            A_eq=a_eq,
            b_eq=-w,
            bounds=bounds,
            method="highs",
        )
        if res.status == 2:
            g = a[: st.nw]
            x_ls, *_ = np.linalg.lstsq(g, -w, rcond=None)
            r = g @ x_ls + w
            rank = int(np.linalg.matrix_rank(g))
            return (
                ("balance",),
                f"balance: the contacts cannot produce the wrench at all (grasp matrix rank "
                f"{rank} of {st.nw}; least-squares residual {np.linalg.norm(r):.3g} in N, N m)",
            )
        if res.status != 0:
            raise SolverError(f"phase-1 LP failed: {res.message}", solver="highs", info=res.status)
        slack = res.x[st.nx :]
        if float(slack.sum()) <= _PHASE1_TOL * max(1.0, float(np.abs(w).max())):
            return (), ""
        order = np.argsort(-slack)
        binding, parts = [], []
        fn = a[st.norm_rows] @ res.x[: st.nx]
        for k in order:
            if slack[k] <= _PHASE1_TOL:
                break
            name = names[k]
            binding.append(name)
            kind, _, idx = name.partition("[")
            i = int(idx[:-1]) if idx else -1
            if kind == "friction":
                if self._contacts[0].dim == 2:  # the planar cone is exact
                    txt = f"friction cone of contact {i} short by {slack[k]:.3g} N of tangential force"
                else:
                    txt = (
                        f"friction pyramid of contact {i} overrun by {slack[k]:.3g} N of "
                        "tangential force across one facet (along an edge direction the "
                        f"shortfall is up to {slack[k] / math.cos(math.pi / self.n_edges):.3g} N)"
                    )
                if np.isfinite(self.f_max[i]) and fn[i] >= self.f_max[i] - 1e-9:
                    txt += f" with its normal force at f_max = {self.f_max[i]:.3g} N"
            elif kind == "torsion":
                txt = (
                    f"torsion limit of contact {i} short by "
                    f"{slack[k] * num.gamma[i]:.3g} N m (gamma f_n)"
                )
            elif kind == "f_min":
                txt = f"f_min bound of contact {i} ({self.f_min[i]:.3g} N) undercut by {slack[k]:.3g} N"
            elif kind == "f_max":
                txt = f"f_max bound of contact {i} ({self.f_max[i]:.3g} N) exceeded by {slack[k]:.3g} N"
            else:
                txt = f"grip budget ({self.grip_budget:.3g} N) exceeded by {slack[k]:.3g} N"
            parts.append(txt)
        return tuple(binding), "; ".join(parts)


def _check_wrench(wrench, nw: int) -> np.ndarray:
    """The wrench as a finite float array (nw,); a fast path for float64 arrays."""
    if (
        type(wrench) is np.ndarray
        and wrench.dtype == np.float64
        and wrench.shape == (nw,)
        and np.isfinite(wrench).all()
    ):
        return wrench.copy()
    return as_array("wrench", wrench, (nw,))


def _check_solver(solver: str) -> str:
    try:
        import qpsolvers
    except ImportError as exc:  # pragma: no cover - a core dependency
        raise OptionalDependencyError("the contact-force QP", "qpsolvers") from exc
    return check_name("solver", solver, qpsolvers.available_solvers)


def build_contact_force_problem(
    contacts,
    wrench,
    f_min=0.0,
    f_max=_INF,
    objective: str = "min_norm",
    n_edges: int = 8,
    grip_budget: float | None = None,
):
    """The qpsolvers ``Problem`` of :func:`solve_contact_forces`, for inspection.

    Variables are ordered per contact: force components, then ``nu = M / gamma`` [N]
    for a soft contact; ``"max_margin"`` appends the margin ``s`` [N].
    """
    qp = ContactForceQP(contacts, f_min, f_max, objective, n_edges, grip_budget)
    return qp.problem(wrench)


def solve_contact_forces(
    contacts,
    wrench,
    f_min=0.0,
    f_max=_INF,
    objective: str = "min_norm",
    n_edges: int = 8,
    solver: str = "osqp",
    grip_budget: float | None = None,
) -> ForceSolution:
    """Contact forces that balance ``wrench`` inside the friction pyramids (one cold solve).

    Args:
        contacts: sequence of :class:`~tactile_grasp.grasp.Contact`.
        wrench: external wrench on the object about the COG [N, N m], (6,) or (3,);
            the contacts supply ``-wrench``.
        f_min: minimum normal force per contact [N] (>= 0), scalar or (n_contacts,).
        f_max: maximum normal force per contact [N] (> 0, inf allowed).
        objective: ``"min_norm"`` or ``"max_margin"`` (module docstring).
        n_edges: friction-pyramid edges (>= 3).
        solver: qpsolvers backend (default ``"osqp"``).
        grip_budget: total normal force [N] for ``"max_margin"`` (default ``sum(f_max)``).

    Returns:
        :class:`ForceSolution`.
    """
    qp = ContactForceQP(contacts, f_min, f_max, objective, n_edges, grip_budget, solver)
    return qp.solve(wrench)
