"""Grasp matrix, contact wrenches and the primitive wrenches of the grasp wrench space.

Model
-----
* Rigid object, quasi-static; contact ``i`` at ``p_i`` [m] (object frame, about the
  COG) applies the force ``f_i`` [N] (and, for a soft finger, the torsional moment
  ``M_i`` [N m] about its normal ``n_i``). The wrench on the object about the COG is
  ``w = sum_i [f_i; p_i x f_i + M_i n_i] = G x`` with ``x`` the stacked unknowns
  (per contact: its force components, then its torsion if soft).
* Planar grasps use ``[fx, fy, mz]`` with ``mz = p_x f_y - p_y f_x``.
* Primitive wrenches (Ferrari & Canny 1992; the L1 grasp wrench space): per unit
  normal force, each pyramid edge ``e_k`` gives ``[e_k; (p x e_k) / s]`` with ``s`` the
  ``torque_scale`` [m]. For a soft finger, ``soft_primitives`` chooses

  - ``"pure_torque"`` (default, the convention of issue 3 and of Dex-Net): the
    point-contact primitives plus ``[0; +/- gamma n / s]`` (torsion counted as its own
    unit of effort);
  - ``"normal_bound"``: ``[e_k; (p x e_k +/- gamma n) / s]`` - the vertices of
    ``{f in pyramid, |M| <= gamma f_n, f_n = 1}``, exactly the linear soft-finger
    model the force QP uses (torsion needs normal force). For an antipodal pinch its
    hull contains the pure-torque one (``[0; gamma n]`` is the mean of two of its
    primitives), so its epsilon is larger there; not in general (three soft contacts
    can give the pure-torque set the larger epsilon, or closure where this set has
    none). The force-closure test (:func:`~tactile_grasp.grasp.force_closure`) and the
    task measure (:func:`task_quality`) use it by default: they ask what forces the
    contacts can apply.

  The grasp wrench space (GWS) is ``conv{0, w_j}``: wrenches reachable with a total
  normal force of at most 1 N.
"""

from __future__ import annotations

import numpy as np

from tactile_grasp._checks import MAX_OBJECT_DISTANCE, as_array, check_length, check_name
from tactile_grasp.contact.friction import check_n_edges, pyramid_edges
from tactile_grasp.exceptions import InputError

from .contact import check_contacts

__all__ = [
    "grasp_matrix",
    "contact_wrench",
    "primitive_wrenches",
    "wrench_dim",
    "check_torque_scale",
    "SOFT_PRIMITIVES",
]

SOFT_PRIMITIVES = ("normal_bound", "pure_torque")


def check_torque_scale(torque_scale) -> float:
    """``torque_scale`` [m] in (0, ``MAX_OBJECT_DISTANCE``] (1 m): a length of the
    hand-held object (its radius, say), as the planner's ``torque_scale``; 20 typed for
    20 mm divided the torques by 20 m and the epsilon came out a thousand times off."""
    return check_length(
        "torque_scale", torque_scale, MAX_OBJECT_DISTANCE, "a length dividing the torques"
    )


def wrench_dim(contacts) -> int:
    """6 for a spatial grasp, 3 for a planar one."""
    return 6 if check_contacts(contacts)[0].dim == 3 else 3


def _cross_cols(p: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``p x v`` for rows ``v`` (k, 3) or the planar scalar for (k, 2)."""
    if p.shape[0] == 2:
        return (p[0] * v[:, 1] - p[1] * v[:, 0])[:, None]
    return np.cross(p[None, :], v)


def grasp_matrix(contacts) -> np.ndarray:
    """Grasp matrix ``G`` mapping the stacked contact unknowns to the wrench on the object.

    Args:
        contacts: sequence of :class:`Contact` (one dimension).

    Returns:
        ``G`` (6, k) for a spatial grasp or (3, k) for a planar one, with
        ``k = sum_i (dim + [soft])``; columns per contact: its force components
        (object-frame axes, [N] -> [N] and [N m]), then its torsion (soft only,
        [N m] -> [N m] about ``n_i``).
    """
    cs = check_contacts(contacts)
    d = cs[0].dim
    cols = []
    for c in cs:
        eye = np.eye(d)
        block = np.vstack([eye, _cross_cols(c.position, eye).T])
        cols.append(block)
        if c.is_soft:
            cols.append(np.concatenate([np.zeros(3), c.normal])[:, None])
    return np.hstack(cols)


def contact_wrench(contacts, forces, torsions=None) -> np.ndarray:
    """Wrench ``[force; torque]`` on the object about the COG from contact forces.

    Args:
        contacts: sequence of :class:`Contact`.
        forces: contact forces on the object [N], (n_contacts, dim), object frame.
        torsions: torsional moments about the normals [N m], (n_contacts,); entries of
            point contacts must be 0. Default: none.

    Returns:
        (6,) [N, N m] or planar (3,) [N, N, N m].
    """
    cs = check_contacts(contacts)
    d = cs[0].dim
    f = as_array("forces", forces, (len(cs), d))
    tau = np.zeros(len(cs)) if torsions is None else as_array("torsions", torsions, (len(cs),))
    for k, (c, t) in enumerate(zip(cs, tau)):
        if t != 0.0 and not c.is_soft:
            raise InputError(
                f"torsions[{k}]", float(t), "0 for a point contact (only soft contacts twist)"
            )
    force = f.sum(axis=0)
    if d == 2:
        torque = sum(float(c.position[0] * fi[1] - c.position[1] * fi[0]) for c, fi in zip(cs, f))
        return np.array([force[0], force[1], torque])
    torque = np.zeros(3)
    for c, fi, ti in zip(cs, f, tau):
        torque += np.cross(c.position, fi) + ti * c.normal
    return np.concatenate([force, torque])


def primitive_wrenches(
    contacts,
    n_edges: int = 8,
    torque_scale: float = 1.0,
    soft_primitives: str = "pure_torque",
) -> np.ndarray:
    """Primitive wrenches of the L1 grasp wrench space, one per row.

    Args:
        contacts: sequence of :class:`Contact`.
        n_edges: pyramid edges per contact (>= 3, checked in 2-D too, where the planar
            cones are exact with their 2 edges).
        torque_scale: length ``s`` [m] dividing the torques, in (0, 1], so all entries are
            forces [N] per 1 N of normal force.
        soft_primitives: ``"normal_bound"`` or ``"pure_torque"`` (module docstring).

    Returns:
        (n_primitives, 6) or planar (n_primitives, 3).
    """
    cs = check_contacts(contacts)
    m = check_n_edges(n_edges)
    s = check_torque_scale(torque_scale)
    mode = check_name("soft_primitives", soft_primitives, SOFT_PRIMITIVES)
    out = []
    for c in cs:
        e = pyramid_edges(c.normal, c.mu, m)
        tq = _cross_cols(c.position, e) / s
        if c.is_soft and mode == "normal_bound":
            tg = c.torsion_coefficient * c.normal / s
            out.append(np.hstack([e, tq + tg]))
            out.append(np.hstack([e, tq - tg]))
        else:
            out.append(np.hstack([e, tq]))
            if c.is_soft:
                tg = c.torsion_coefficient * c.normal / s
                out.append(np.array([[0.0, 0.0, 0.0, *tg], [0.0, 0.0, 0.0, *(-tg)]]))
    return np.vstack(out)
