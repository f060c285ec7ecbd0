"""Cell sources of the notebooks (``md`` or ``code``); see ``_build.py``."""

NB03 = [
    ("md", """
# 03 — Grasp wrench space and the contact-force QP

A grasp holds an object when its contacts can push back any wrench the task throws at it.
This notebook builds a two-pad pinch on a tool handle from `tactile_grasp.grasp`, checks
force closure and the Ferrari–Canny quality ε, and solves the friction-cone QP for the
forces that hold the tool against gravity. Units are SI; contact positions are relative to
the object's centre of gravity (COG) and normals point **into** the object.
"""),
    ("code", """
import numpy as np
from tactile_grasp.contact.hertz import effective_modulus, hertz_sphere
from tactile_grasp.grasp import (Contact, ContactForceQP, ferrari_canny, grasp_matrix,
                                 is_force_closure, solve_contact_forces)
from tactile_grasp.grasp.task_wrench import gravity_task, task_quality
from tactile_grasp.objects import get_object

tool = get_object("screwdriver")
mu, r = tool.material.mu, 0.016          # friction coefficient, handle radius [m]
offset = 0.020                            # grasp point 20 mm from the COG along the axis (x)
print(tool.name, f"mass {tool.mass * 1e3:.0f} g, mu {mu}")
"""),
    ("md", """
## Point contacts cannot hold a pinch; soft fingers can

Two antipodal **point** contacts cannot resist a torque about the line joining them. A soft
fingertip pad adds torsional friction |M| ≤ γ·F_n with γ = (3π/16)·μ·a for a Hertz patch of
radius a.
"""),
    ("code", """
a = 0.003  # contact patch radius [m], as the tactile pad measures it
gamma = 3 * np.pi / 16 * mu * a
pinch = lambda model: [
    Contact([offset, 0, -r], [0, 0, 1], mu, model, gamma if model == "soft" else None),
    Contact([offset, 0, r], [0, 0, -1], mu, model, gamma if model == "soft" else None),
]
for model in ("point", "soft"):
    c = pinch(model)
    print(f"{model:5s}: force closure {is_force_closure(c)}, "
          f"epsilon {ferrari_canny(c, torque_scale=r):.4f}")
print("grasp matrix G:", grasp_matrix(pinch("soft")).shape)
"""),
    ("md", """
## Forces that hold the tool: the QP

Unknowns are the contact forces (and the soft torsions); they must balance gravity's wrench
about the COG and stay inside the linearised friction pyramids. `min_norm` gives the
smallest forces; `max_margin` keeps them deep inside the cones for a given grip budget.
"""),
    ("code", """
g = np.array([0.0, -9.81, 0.0])  # gravity in the object frame
w = np.concatenate([tool.mass * g, np.zeros(3)])  # gravity's wrench about the COG
c = pinch("soft")
for objective in ("min_norm", "max_margin"):
    budget = 30.0 if objective == "max_margin" else None  # [N] total grip for max_margin
    sol = solve_contact_forces(c, w, f_min=0.5, f_max=20.0, objective=objective, grip_budget=budget)
    print(objective, sol.status, "normal forces [N]", np.round(sol.normal_forces, 3),
          "residual", f"{sol.residual:.1e}", "min margin", f"{sol.min_margin:.3f}")
"""),
    ("code", """
qp = ContactForceQP(c, f_min=0.5, f_max=20.0)
for k in range(3):  # the same structure solved again (warm-started OSQP)
    s = qp.solve(w * (1 + 0.1 * k))
    print(k, s.status, f"{s.solve_time_s * 1e6:.0f} us", "warm" if s.warm else "cold")
"""),
    ("md", """
## How much grip does the task need, and why a grasp near the COG is cheaper

The task-oriented measure α is the largest scale such that α × every task wrench lies in the
L1 grasp wrench space; 1/α is the total normal force needed. Gravity's torque about the
pinch axis grows with the COG offset, so the required grip grows too.
"""),
    ("code", """
for d in (0.0, 0.01, 0.02, 0.04):
    cs = [Contact([d, 0, -r], [0, 0, 1], mu, "soft", gamma), Contact([d, 0, r], [0, 0, -1], mu, "soft", gamma)]
    tq = task_quality(cs, gravity_task(tool.mass, gravity=g, force_disturbance=0.2), torque_scale=r)
    print(f"offset {d * 1e3:4.0f} mm: required total normal force {tq.required_normal_force:6.2f} N")
"""),
    ("code", """
from tactile_grasp.viz.figures import plot_wrench_space
fig = plot_wrench_space(c, gravity_task(tool.mass, gravity=g, force_disturbance=0.2), grip=10.0, torque_scale=r)
"""),
]

NOTEBOOKS = {"03_grasp_wrench_space": NB03}
