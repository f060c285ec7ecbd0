"""Grasp analysis: contacts, grasp matrix, force closure, quality, task wrench sets and
the contact-force QP.

Conventions (see :mod:`tactile_grasp.grasp.contact`): contact positions are in the
object frame relative to the COG [m]; normals are unit vectors pointing into the
object; wrenches are ``[force; torque]`` about the COG [N, N m]; planar grasps use
``[fx, fy, mz]``. Quality metrics divide torques by a length ``torque_scale`` [m].
"""

from .closure import ClosureResult, force_closure, is_force_closure
from .contact import CONTACT_MODELS, Contact, check_contacts
from .matrix import SOFT_PRIMITIVES, contact_wrench, grasp_matrix, primitive_wrenches, wrench_dim
from .qp import (
    OBJECTIVES,
    ContactForceQP,
    ForceSolution,
    build_contact_force_problem,
    solve_contact_forces,
)
from .quality import (
    GraspQuality,
    WrenchHull,
    ferrari_canny,
    grasp_quality,
    wrench_hull,
    wrench_space_volume,
)
from .task_wrench import (
    TaskQuality,
    TaskWrenchSet,
    button_push_task,
    gravity_task,
    knob_torque_task,
    minkowski_sum,
    task_quality,
)

__all__ = [
    "CONTACT_MODELS",
    "OBJECTIVES",
    "SOFT_PRIMITIVES",
    "Contact",
    "check_contacts",
    "grasp_matrix",
    "contact_wrench",
    "primitive_wrenches",
    "wrench_dim",
    "ClosureResult",
    "force_closure",
    "is_force_closure",
    "GraspQuality",
    "WrenchHull",
    "wrench_hull",
    "grasp_quality",
    "ferrari_canny",
    "wrench_space_volume",
    "TaskWrenchSet",
    "TaskQuality",
    "gravity_task",
    "button_push_task",
    "knob_torque_task",
    "minkowski_sum",
    "task_quality",
    "ForceSolution",
    "ContactForceQP",
    "build_contact_force_problem",
    "solve_contact_forces",
]
