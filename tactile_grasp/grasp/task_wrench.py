"""Task wrench sets and the task-oriented grasp measure alpha.

Model
-----
* A task wrench set (TWS) is the convex hull of a few **external** wrenches on the
  object about its COG [N, N m] (the same convention as the ``wrench`` argument of
  :func:`~tactile_grasp.grasp.solve_contact_forces`): gravity, disturbances, the
  reaction of a pushed button, the resisting torque of a knob. The grasp must apply
  the negated wrenches. The set is convex, so checking its vertices is enough.
* Task measure (after Li & Sastry 1988, Borst et al. 2004): the largest ``alpha`` such
  that ``alpha * (-w)`` lies in the L1 grasp wrench space (GWS, total normal force
  <= 1 N, torques divided by ``torque_scale``) for every ``w`` in the TWS. Then every
  task wrench is held with a total normal force of at most ``1/alpha`` [N]:
  ``required_normal_force``. ``alpha`` is in 1/N.
* With the GWS facets ``a_f . x <= b_f`` (origin inside), ``alpha = min over vertices v
  and facets with a_f . t_v > 0 of b_f / (a_f . t_v)``, ``t_v = -w_v``. When the GWS is
  degenerate or the origin is on its boundary, one LP per vertex is solved instead:
  ``max alpha s.t. sum_j lambda_j w_j = alpha t_v, sum_j lambda_j <= 1, lambda >= 0``.
* Builders use rigid-body statics: gravity ``m g`` acts at the true COG (offset
  ``cog_offset`` [m] from the frame origin); a button pushed along ``d`` with force
  ``F`` pushes back on the tool tip with ``-F d`` (plus tip friction up to
  ``lateral_ratio * F``); a knob resists turning with a torque of up to ``torque``
  [N m] about its axis, in either direction.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import linprog

from tactile_grasp._checks import (
    as_array,
    check_gravity,
    check_int,
    check_nonnegative,
    check_object_point,
    check_positive,
)
from tactile_grasp._constants import GRAVITY
from tactile_grasp.exceptions import ConfigurationError, InputError, ShapeError, SolverError

from .contact import check_contacts
from .matrix import wrench_dim
from .quality import wrench_hull

__all__ = [
    "TaskWrenchSet",
    "TaskQuality",
    "gravity_task",
    "button_push_task",
    "knob_torque_task",
    "minkowski_sum",
    "task_quality",
]

_G = (0.0, 0.0, -GRAVITY)  # standard gravity [m/s²], as the planner and simulators


@dataclass(frozen=True, eq=False)
class TaskWrenchSet:
    """Convex hull of external wrenches on the object (about the COG).

    Args:
        vertices: (k, 6) ``[fx, fy, fz, mx, my, mz]`` or planar (k, 3) ``[fx, fy, mz]``
            [N, N m].
        name: label for reports.
    """

    vertices: np.ndarray
    name: str = ""

    def __post_init__(self) -> None:
        v = as_array("vertices", self.vertices)
        if v.ndim == 1:
            v = v[None, :]
        if v.ndim != 2 or v.shape[1] not in (3, 6) or v.shape[0] == 0:
            raise ShapeError("vertices", v.shape, "(k, 6) or planar (k, 3)")
        v = v.copy()
        v.flags.writeable = False
        object.__setattr__(self, "vertices", v)

    @property
    def dim(self) -> int:
        """Wrench dimension (6 or 3)."""
        return int(self.vertices.shape[1])

    def __add__(self, other: TaskWrenchSet) -> TaskWrenchSet:
        return minkowski_sum(self, other)


def _unit(name: str, value, dims=(2, 3)) -> np.ndarray:
    v = as_array(name, value)
    if v.ndim != 1 or v.shape[0] not in dims:
        raise ShapeError(name, v.shape, " or ".join(f"({d},)" for d in dims))
    n = float(np.linalg.norm(v))
    if n == 0.0:
        raise InputError(name, value, "a non-zero direction")
    return v / n


def _wrench(force: np.ndarray, point: np.ndarray) -> np.ndarray:
    """Wrench about the COG of ``force`` [N] applied at ``point`` [m]."""
    if force.shape[0] == 2:
        return np.array([force[0], force[1], point[0] * force[1] - point[1] * force[0]])
    return np.concatenate([force, np.cross(point, force)])


def _box_corners(half_widths: np.ndarray) -> np.ndarray:
    axes = [(-h, h) if h > 0 else (0.0,) for h in half_widths]
    return np.array(list(itertools.product(*axes)), dtype=float)


def minkowski_sum(*sets: TaskWrenchSet) -> TaskWrenchSet:
    """Minkowski sum of task wrench sets (all vertex sums; duplicates removed)."""
    if not sets:
        raise InputError("sets", sets, "at least one TaskWrenchSet")
    for i, s in enumerate(sets):
        if not isinstance(s, TaskWrenchSet):
            raise InputError(f"sets[{i}]", s, "a TaskWrenchSet")
    dims = {s.dim for s in sets}
    if len(dims) != 1:
        raise ConfigurationError("minkowski_sum: mixes planar (3) and spatial (6) wrench sets")
    out = sets[0].vertices
    for s in sets[1:]:
        out = (out[:, None, :] + s.vertices[None, :, :]).reshape(-1, out.shape[1])
    out = np.unique(np.round(out, 12), axis=0)
    return TaskWrenchSet(out, " + ".join(s.name for s in sets if s.name))


def gravity_task(
    mass,
    gravity=_G,
    cog_offset=None,
    force_disturbance=0.0,
    torque_disturbance=0.0,
) -> TaskWrenchSet:
    """Gravity on the object plus a box of disturbances.

    Args:
        mass: object mass [kg] (> 0).
        gravity: gravity vector in the object frame [m/s^2], (3,) or planar (2,).
        cog_offset: true COG relative to the frame origin [m] (estimate error), within
            1 m (``MAX_OBJECT_DISTANCE``: a hand-held object); default 0.
        force_disturbance: half-width of the disturbance box per force axis [N] (>= 0).
        torque_disturbance: half-width per torque axis [N m] (>= 0).

    Returns:
        :class:`TaskWrenchSet` with up to 64 (planar 8) vertices.
    """
    m = check_positive("mass", mass, "kg")
    # its norm too: a unit direction (0, 0, -1) made the weight 1/9.81 of the mass's
    g = check_gravity("gravity", gravity, dims=(3, 2))
    d = g.shape[0]
    c = np.zeros(d) if cog_offset is None else check_object_point("cog_offset", cog_offset, (d,))
    df = check_nonnegative("force_disturbance", force_disturbance, "N")
    dt = check_nonnegative("torque_disturbance", torque_disturbance, "N m")
    w0 = _wrench(m * g, c)
    half = np.array([df] * d + [dt] * (3 if d == 3 else 1))
    return TaskWrenchSet(w0[None, :] + _box_corners(half), "gravity")


def button_push_task(
    tip_position, push_direction, force, lateral_ratio=0.0, n_lateral: int = 4
) -> TaskWrenchSet:
    """Reaction of a button pushed by a tool tip, from 0 up to ``force``.

    Args:
        tip_position: tool tip in the object frame, relative to the COG [m], (3,) or (2,),
            within 1 m of it.
        push_direction: direction the tip pushes the button (normalised), same shape.
        force: largest push force [N] (> 0), e.g. the switch force ``P A`` (paper Eq. 4).
        lateral_ratio: tip friction, largest tangential / normal reaction (>= 0).
        n_lateral: directions of the tangential reaction (>= 3; 2 in the plane).

    Returns:
        :class:`TaskWrenchSet`: the zero wrench (button released) and the reactions.
    """
    d = _unit("push_direction", push_direction)
    p = check_object_point("tip_position", tip_position, (d.shape[0],))
    f = check_positive("force", force, "N")
    mu = check_nonnegative("lateral_ratio", lateral_ratio)
    # checked whether it is used or not (2-D, or no friction): a wrong value is a slip
    n_lateral = check_int("n_lateral", n_lateral, 3, "directions of the tangential reaction")
    reactions = [-f * d]
    if mu > 0:
        if d.shape[0] == 2:
            t = np.array([-d[1], d[0]])
            reactions = [-f * d + mu * f * t, -f * d - mu * f * t]
        else:
            e = np.zeros(3)
            e[int(np.argmin(np.abs(d)))] = 1.0
            t1 = np.cross(e, d)
            t1 /= np.linalg.norm(t1)
            t2 = np.cross(d, t1)
            # circumscribe the friction cone so the pyramid covers it
            r = mu * f / math.cos(math.pi / n_lateral)
            th = 2 * math.pi * np.arange(n_lateral) / n_lateral
            reactions = [-f * d + r * (math.cos(a) * t1 + math.sin(a) * t2) for a in th]
    rows = [np.zeros(3 if d.shape[0] == 2 else 6)] + [_wrench(fr, p) for fr in reactions]
    return TaskWrenchSet(np.array(rows), "button push")


def knob_torque_task(axis, torque, axis_point=None, axial_force=0.0) -> TaskWrenchSet:
    """A knob that resists turning (either way), optionally pushed along its axis.

    Args:
        axis: knob rotation axis in the object (hand-held tool) frame, (3,), normalised.
        torque: largest resisting torque (detent) [N m] (> 0).
        axis_point: a point of the axis relative to the COG [m] (where the axial
            reaction acts), within 1 m of it; default the COG.
        axial_force: push along ``axis`` onto the knob [N] (>= 0); the knob pushes back.

    Returns:
        :class:`TaskWrenchSet` with 2 vertices.
    """
    a = _unit("axis", axis, dims=(3,))
    tq = check_positive("torque", torque, "N m")
    p = np.zeros(3) if axis_point is None else check_object_point("axis_point", axis_point, (3,))
    fa = check_nonnegative("axial_force", axial_force, "N")
    base = _wrench(-fa * a, p)
    couple = np.concatenate([np.zeros(3), tq * a])
    return TaskWrenchSet(np.array([base + couple, base - couple]), "knob torque")


@dataclass(frozen=True, eq=False)
class TaskQuality:
    """Task-oriented quality of a grasp.

    Attributes:
        alpha: largest scale with ``alpha * (-w)`` in the L1 GWS for every task
            wrench ``w`` [1/N] (0: some task wrench cannot be held at all; inf: the
            task set is only the zero wrench).
        required_normal_force: ``1/alpha``, the total normal force that holds every
            task wrench [N] (inf when alpha is 0).
        limiting_wrench: the task vertex (external wrench [N, N m]) that sets alpha.
        method: ``"facets"`` (qhull facets) or ``"lp"`` (one LP per vertex).
        torque_scale: ``s`` [m].
    """

    alpha: float
    required_normal_force: float
    limiting_wrench: np.ndarray
    method: str
    torque_scale: float


def _alpha_lp(w: np.ndarray, t: np.ndarray) -> float:
    """max alpha: W^T lambda = alpha t, sum lambda <= 1, lambda >= 0."""
    n = w.shape[0]
    c = np.zeros(n + 1)
    c[-1] = -1.0
    a_eq = np.hstack([w.T, -t[:, None]])
    a_ub = np.concatenate([np.ones(n), [0.0]])[None, :]
    res = linprog(
        c,
        A_ub=a_ub,
        b_ub=[1.0],
        A_eq=a_eq,
        b_eq=np.zeros(t.shape[0]),
        bounds=[(0.0, None)] * (n + 1),
        method="highs",
    )
    if res.status != 0:
        raise SolverError(f"task-measure LP failed: {res.message}", solver="highs", info=res.status)
    return float(-res.fun)


def task_quality(
    contacts,
    task: TaskWrenchSet,
    n_edges: int = 8,
    torque_scale: float = 1.0,
    soft_primitives: str = "normal_bound",
) -> TaskQuality:
    """Task-oriented measure ``alpha`` of a grasp for a task wrench set.

    Args:
        contacts: sequence of :class:`~tactile_grasp.grasp.Contact`.
        task: :class:`TaskWrenchSet` of external wrenches [N, N m], or their vertices as
            a (k, 6) / planar (k, 3) array.
        n_edges: pyramid edges per contact (>= 3).
        torque_scale: length dividing the torques [m], in (0, 1].
        soft_primitives: ``"normal_bound"`` (the force QP's model) or ``"pure_torque"``.
    """
    cs = check_contacts(contacts)
    if not isinstance(task, TaskWrenchSet):
        if isinstance(task, (str, bytes)) or not hasattr(task, "__len__"):
            raise InputError("task", task, "a TaskWrenchSet or a (k, 6) / (k, 3) array")
        task = TaskWrenchSet(task)
    d = wrench_dim(cs)
    if task.dim != d:
        raise ConfigurationError(
            f"task: {task.dim}-D wrenches for a grasp with {d}-D wrenches (planar vs spatial)"
        )
    hull = wrench_hull(cs, n_edges, torque_scale, soft_primitives)
    s = hull.torque_scale
    k = 3 if d == 6 else 2
    t = -task.vertices.copy()
    t[:, k:] /= s
    nonzero = np.linalg.norm(t, axis=1) > 0
    alphas = np.full(t.shape[0], math.inf)
    if hull.epsilon > 0.0:
        method = "facets"
        proj = t @ hull.normals.T  # (k, n_facets)
        with np.errstate(divide="ignore"):
            ratio = np.where(proj > 1e-15, hull.offsets[None, :] / proj, math.inf)
        alphas = ratio.min(axis=1)
    else:
        method = "lp"
        for i in np.nonzero(nonzero)[0]:
            alphas[i] = _alpha_lp(hull.primitives, t[i])
    i_min = int(np.argmin(alphas))
    alpha = float(alphas[i_min])
    return TaskQuality(
        alpha=alpha,
        required_normal_force=(1.0 / alpha) if alpha > 0 else math.inf,
        limiting_wrench=task.vertices[i_min].copy(),
        method=method,
        torque_scale=s,
    )
