"""tactile_grasp: grasp planning driven by 3-axis tactile vector arrays.

Subpackages follow the loop (see the README): ``contact`` and ``objects`` (physics and
the catalogue), ``hand`` (Pinocchio), ``sensor`` (the tactile pad simulator), ``grasp``
(wrench space and the force QP), ``perception``, ``dataset``, ``estimation``,
``planning``, ``tasks``, ``sim`` and ``viz``. Import what you need from each; the top
level stays light so that ``import tactile_grasp`` is fast.
"""

from .exceptions import TactileGraspError

__version__ = "0.1.0"

__all__ = ["TactileGraspError", "__version__"]
