"""Contacts between fingertips and the object, as the grasp analysis sees them.

Conventions
-----------
* ``position`` [m] is in the **object frame, relative to the object's centre of
  gravity** (COG); wrenches are ``[force; torque]`` about the COG. The object is
  hand-held: a contact more than ``MAX_OBJECT_DISTANCE`` (1 m) from the COG is refused
  (a position in mm), and so is a torsion coefficient above ``mu * MAX_PATCH_RADIUS``
  (a fingertip patch has a radius of at most 0.05 m; ``gamma <= mu a`` for any
  pressure distribution).
* ``normal`` is the unit contact normal pointing **into** the object (the direction in
  which the finger can push).
* A 3-D contact (3-vectors) belongs to a spatial grasp (6-D wrenches
  ``[fx, fy, fz, mx, my, mz]``); a 2-D contact (2-vectors) to a planar grasp (3-D
  wrenches ``[fx, fy, mz]``, paper Figs. 14-15). All contacts of one grasp share the
  dimension.

Contact models
--------------
* ``"point"``: point contact with Coulomb friction, 3 force components (2 in the plane).
* ``"soft"``: soft finger, adds a torsional moment ``M`` about the normal with
  ``|M| <= gamma f_n``; ``gamma`` [m] is the torsion coefficient, for a Hertz patch of
  radius ``a`` ``gamma = (3 pi/16) mu a`` (:func:`Contact.soft_from_patch`). Only
  spatial contacts can be soft (in the plane the torsion axis, the normal, lies in
  the plane and its moment has no ``mz`` component).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tactile_grasp._checks import as_array, check_name, check_object_point, check_patch_radius
from tactile_grasp.contact.friction import check_mu, check_torsion_coefficient, torsion_coefficient
from tactile_grasp.exceptions import ConfigurationError, InputError, ShapeError

__all__ = ["Contact", "CONTACT_MODELS", "check_contacts"]

CONTACT_MODELS = ("point", "soft")
_UNIT_TOL = 1e-6


@dataclass(frozen=True, eq=False)
class Contact:
    """One contact of a grasp.

    Args:
        position: contact point in the object frame relative to the COG [m], (3,) or (2,),
            within 1 m of it (``MAX_OBJECT_DISTANCE``).
        normal: unit normal pointing into the object, same shape as ``position``
            (norm 1 within 1e-6; it is renormalised exactly).
        mu: Coulomb friction coefficient (dimensionless, > 0).
        model: ``"point"`` or ``"soft"`` (soft finger, spatial only).
        torsion_coefficient: ``gamma`` [m] in (0, ``mu`` * 0.05 m] for a soft contact, so
            that the torsional moment obeys ``|M| <= gamma f_n``; required when
            ``model="soft"``, must be ``None`` for a point contact.
    """

    position: np.ndarray
    normal: np.ndarray
    mu: float
    model: str = "point"
    torsion_coefficient: float | None = None

    def __post_init__(self) -> None:
        p = as_array("position", self.position)
        if p.ndim != 1 or p.shape[0] not in (2, 3):
            raise ShapeError("position", p.shape, "(3,) or (2,)")
        p = check_object_point("position", p)
        n = as_array("normal", self.normal)
        if n.shape != p.shape:
            raise ShapeError("normal", n.shape, f"({p.shape[0]},) like position")
        norm = float(np.linalg.norm(n))
        if abs(norm - 1.0) > _UNIT_TOL:
            raise InputError(
                "normal",
                self.normal,
                f"a unit vector (norm 1 within {_UNIT_TOL:g})",
                f"norm is {norm:.6g}",
            )
        n = n / norm
        mu = check_mu(self.mu)
        model = check_name("model", self.model, CONTACT_MODELS)
        gamma = self.torsion_coefficient
        if model == "soft":
            if p.shape[0] != 3:
                raise InputError(
                    "model", model, "'point' for a planar (2-D) contact", "soft needs 3-D"
                )
            if gamma is None:
                raise InputError(
                    "torsion_coefficient",
                    gamma,
                    "a positive length in m for a soft contact "
                    "(e.g. contact.friction.torsion_coefficient(mu, patch_radius))",
                )
            gamma = check_torsion_coefficient(gamma, mu)
        elif gamma is not None:
            raise InputError("torsion_coefficient", gamma, "None for a point contact")
        p = p.copy()
        p.flags.writeable = False
        n.flags.writeable = False
        object.__setattr__(self, "position", p)
        object.__setattr__(self, "normal", n)
        object.__setattr__(self, "mu", mu)
        object.__setattr__(self, "model", model)
        object.__setattr__(self, "torsion_coefficient", gamma)

    @classmethod
    def soft_from_patch(cls, position, normal, mu, patch_radius) -> Contact:
        """A soft contact whose ``gamma = (3 pi/16) mu a`` comes from the patch radius.

        Args:
            position: contact point relative to the COG [m], (3,).
            normal: unit normal into the object, (3,).
            mu: friction coefficient (> 0).
            patch_radius: contact patch radius ``a`` [m] in (0, 0.05] (``MAX_PATCH_RADIUS``).
        """
        check_patch_radius("patch_radius", patch_radius)
        return cls(position, normal, mu, "soft", torsion_coefficient(mu, patch_radius))

    @property
    def dim(self) -> int:
        """2 for a planar contact, 3 for a spatial one."""
        return int(self.position.shape[0])

    @property
    def is_soft(self) -> bool:
        return self.model == "soft"

    @property
    def n_unknowns(self) -> int:
        """Force components (+1 torsion for a soft contact)."""
        return self.dim + (1 if self.is_soft else 0)

    def moved(self, rotation, translation=None) -> Contact:
        """This contact after the rigid motion ``x -> R x + t`` of the object frame.

        Args:
            rotation: rotation matrix (dim, dim).
            translation: translation [m] (dim,), default 0. Note that positions are
                relative to the COG, so moving the whole grasp rigidly means rotating
                about the COG (``translation`` = 0).
        """
        d = self.dim
        r = as_array("rotation", rotation, (d, d))
        if not np.allclose(r @ r.T, np.eye(d), atol=1e-9) or np.linalg.det(r) < 0:
            raise InputError("rotation", rotation, "a proper rotation matrix")
        t = np.zeros(d) if translation is None else as_array("translation", translation, (d,))
        return Contact(
            r @ self.position + t, r @ self.normal, self.mu, self.model, self.torsion_coefficient
        )


def check_contacts(contacts, name: str = "contacts") -> tuple[Contact, ...]:
    """A non-empty tuple of :class:`Contact` that share one dimension (2 or 3)."""
    if isinstance(contacts, Contact):
        contacts = (contacts,)
    try:
        out = tuple(contacts)
    except TypeError as exc:
        raise InputError(name, contacts, "a sequence of Contact") from exc
    if not out:
        raise InputError(name, contacts, "at least one Contact")
    for i, c in enumerate(out):
        if not isinstance(c, Contact):
            raise InputError(f"{name}[{i}]", c, "a Contact")
    dims = {c.dim for c in out}
    if len(dims) != 1:
        raise ConfigurationError(
            f"{name}: mixes planar (2-D) and spatial (3-D) contacts; use one dimension"
        )
    return out
