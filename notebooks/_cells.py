"""Cell sources of the notebooks (``md`` or ``code``); see ``_build.py``."""

NB03 = [
    (
        "md",
        """
# 03 — Grasp wrench space and the contact-force QP

A grasp holds an object when its contacts can push back any wrench the task throws at it.
This notebook builds a two-pad pinch on a tool handle from `tactile_grasp.grasp`, checks
force closure and the Ferrari–Canny quality ε, and solves the friction-cone QP for the
forces that hold the tool against gravity. Units are SI; contact positions are relative to
the object's centre of gravity (COG) and normals point **into** the object.
""",
    ),
    (
        "code",
        """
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
""",
    ),
    (
        "md",
        """
## Point contacts cannot hold a pinch; soft fingers can

Two antipodal **point** contacts cannot resist a torque about the line joining them. A soft
fingertip pad adds torsional friction |M| ≤ γ·F_n with γ = (3π/16)·μ·a for a Hertz patch of
radius a.
""",
    ),
    (
        "code",
        """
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
""",
    ),
    (
        "md",
        """
## Forces that hold the tool: the QP

Unknowns are the contact forces (and the soft torsions); they must balance gravity's wrench
about the COG and stay inside the linearised friction pyramids. `min_norm` gives the
smallest forces; `max_margin` keeps them deep inside the cones for a given grip budget.
""",
    ),
    (
        "code",
        """
g = np.array([0.0, -9.80665, 0.0])  # standard gravity in the object frame
w = np.concatenate([tool.mass * g, np.zeros(3)])  # gravity's wrench about the COG
c = pinch("soft")
for objective in ("min_norm", "max_margin"):
    budget = 30.0 if objective == "max_margin" else None  # [N] total grip for max_margin
    sol = solve_contact_forces(c, w, f_min=0.5, f_max=20.0, objective=objective, grip_budget=budget)
    print(objective, sol.status, "normal forces [N]", np.round(sol.normal_forces, 3),
          "residual", f"{sol.residual:.1e}", "min margin", f"{sol.min_margin:.3f}")
""",
    ),
    (
        "code",
        """
qp = ContactForceQP(c, f_min=0.5, f_max=20.0)
for k in range(3):  # the same structure solved again (warm-started OSQP)
    s = qp.solve(w * (1 + 0.1 * k))
    print(k, s.status, f"{s.solve_time_s * 1e6:.0f} us", "warm" if s.warm else "cold")
""",
    ),
    (
        "md",
        """
## How much grip does the task need, and why a grasp near the COG is cheaper

The task-oriented measure α is the largest scale such that α × every task wrench lies in the
L1 grasp wrench space; 1/α is the total normal force needed. Gravity's torque about the
pinch axis grows with the COG offset, so the required grip grows too.
""",
    ),
    (
        "code",
        """
for d in (0.0, 0.01, 0.02, 0.04):
    cs = [Contact([d, 0, -r], [0, 0, 1], mu, "soft", gamma), Contact([d, 0, r], [0, 0, -1], mu, "soft", gamma)]
    tq = task_quality(cs, gravity_task(tool.mass, gravity=g, force_disturbance=0.2), torque_scale=r)
    print(f"offset {d * 1e3:4.0f} mm: required total normal force {tq.required_normal_force:6.2f} N")
""",
    ),
    (
        "code",
        """
from tactile_grasp.viz.figures import plot_wrench_space
fig = plot_wrench_space(c, gravity_task(tool.mass, gravity=g, force_disturbance=0.2), grip=10.0, torque_scale=r)
""",
    ),
]


NB01 = [
    (
        "md",
        """
# 01 — Tactile vector arrays: simulate, decompose, segment, find edges

A tactile frame is a `(rows, cols, 3)` array of taxel forces [N] in the pad frame:
`(fx, fy)` the tangential traction the object applies to the pad, `fn >= 0` the
compressive normal part. The simulator solves the pad's elastic contact with the real
object shape, so the force *directions* carry the contact's shape (paper Ch. 2–3).
""",
    ),
    (
        "code",
        """
import numpy as np
from tactile_grasp.sensor import get_pad, simulate
from tactile_grasp.perception import perceive
from tactile_grasp.perception.decompose import cartesian_decomposition, polar_decomposition

pad = get_pad()  # 16 x 16 taxels at 1 mm pitch, silicone E = 0.5 MPa
edge = simulate(pad, "hex_key", normal_force=3.0, roll=np.deg2rad(30), angle=np.deg2rad(15), seed=0)
print(pad.name, edge.forces.shape, "total force [N]", np.round(edge.total_force, 4))
""",
    ),
    (
        "md",
        """
## Decomposition (paper Eqs. 5–6)

The Cartesian decomposition gives each force's magnitude and direction cosines; the polar
decomposition splits it into a radial part along a chosen direction (here the pad normal)
and the perpendicular part. On the two faces of the hex key's edge the forces tilt
symmetrically away from the edge.
""",
    ),
    (
        "code",
        """
cart = cartesian_decomposition(edge.forces)
pol = polar_decomposition(edge.forces, np.array([0.0, 0.0, 1.0]))
on = edge.normal > 0.02
tilt = np.degrees(np.arctan2(np.hypot(*np.moveaxis(edge.shear, -1, 0)), edge.normal))[on]
print("taxels in contact:", on.sum(), " tilt from the pad normal [deg]: min %.1f, max %.1f" % (tilt.min(), tilt.max()))
print("decomposition fields:", [f for f in cart.__dataclass_fields__], [f for f in pol.__dataclass_fields__])
""",
    ),
    (
        "md",
        """
## Force-bearing surfaces, their scalar maps and edges

`perceive` splits the frame into surfaces by force direction, reduces each to a
normal-projected pressure map, fits the edge lines between surfaces with sub-taxel
crossings, and summarises each surface (area, centroid, principal axes, normal, force,
torsion). At a ridge the symmetric-tilt rule gives the angle between the two faces.
""",
    ),
    (
        "code",
        """
per = perceive(edge)
for s in per.surfaces:
    n = s.normal
    print(f"surface {s.label}: {s.n_taxels} taxels, normal ({n[0]:+.3f}, {n[1]:+.3f}, {n[2]:+.3f}), "
          f"force {s.normal_force:.3f} N, orientation {np.degrees(s.orientation):+.2f} deg")
for e in per.edges.lines:
    print(f"edge between {e.surfaces}: angle {np.degrees(e.angle):+.2f} deg, "
          f"ridge angle {np.degrees(e.ridge_angle):.1f} deg (a hexagon's is 120)")
print("true axis angle [deg]:", np.degrees(edge.truth.axis_angle))
""",
    ),
    (
        "code",
        """
from IPython.display import Image
from tactile_grasp.viz.figures import plot_tactile_frame
Image(plot_tactile_frame(edge, "hex_key_edge.png", result=per))
""",
    ),
    (
        "md",
        """
## Two faces or one curved face: the ridge test

At a 1 mm pitch a hex key's edge (two flats, 0.3 mm corner) and a Torx key's lobe (one
curved face) are both a ridge one or two taxels wide, and the force directions alone do
not tell them apart. `perceive` fits such a ridge with both line models (the detector's
line-profile verifier) and splits it along the fitted line, or keeps it as one surface;
`perceive(..., ridge=False)` shows what the direction rules alone give.
""",
    ),
    (
        "code",
        """
from tactile_grasp.perception.evaluate import frame_truth_surfaces
def best_iou(seg, truth):
    return np.mean([max(((m & (seg.labels == j)).sum() / (m | (seg.labels == j)).sum()
                         for j in range(seg.n_surfaces)), default=0.0) for m, _ in truth])
rng = np.random.default_rng(4)
for obj, surf in (("hex_key", "long_arm_edge"), ("star_key", "long_arm_lobe")):
    ious = {True: [], False: []}
    for k in range(10):  # random poses and loads, default sensor faults
        fr = simulate(pad, obj, surface=surf, normal_force=rng.uniform(1.5, 5.0), angle=rng.uniform(0, np.pi),
                      lateral=rng.uniform(-5e-4, 5e-4), sensor="default", seed=k)
        truth = frame_truth_surfaces(fr)
        for ridge in (True, False):
            ious[ridge].append(best_iou(perceive(fr, ridge=ridge).segmentation, truth))
    print(f"{obj} ({len(truth)} truth surface(s)): mean IoU {np.mean(ious[True]):.2f} with the ridge test, "
          f"{np.mean(ious[False]):.2f} with the direction rules alone")
""",
    ),
    (
        "md",
        """
## A button press and an off-centre tool

On a button the pad wraps the cap's rim, so the forces tilt outward all around it; on an
off-centre tool gravity's torsion adds a swirl to the shear field. The summary's torsion
divided by the tangential load is the lever arm to the centre of gravity (notebook 04).
""",
    ),
    (
        "code",
        """
button = simulate(pad, "button_round", normal_force=2.0, offset=0.002, seed=1)
pb = perceive(button)
print("button contact centroid [mm]:", np.round(pb.contact.centroid * 1e3, 2), "(cap centre is 2 mm off)")
w = 0.138 * 9.80665 / 2   # per-pad share of the screwdriver's weight [N]
tool = simulate(pad, "screwdriver", normal_force=8.0, offset=0.025, tangential_force=(0.0, w), torsion=w * 0.025, seed=2)
pt = perceive(tool)
ft = np.hypot(*pt.contact.total_force[:2])
print(f"screwdriver: torsion {pt.contact.torsion * 1e3:.2f} N mm, tangential {ft:.3f} N, "
      f"lever arm {pt.contact.torsion / ft * 1e3:.1f} mm (true 25 mm)")
""",
    ),
]

NB02 = [
    (
        "md",
        """
# 02 — The tactile contact detector

A compact YOLO-style CNN reads the `(16, 16, 3)` force array (plus derived channels) and
predicts, on an 8×8 grid, boxes (centre, √w, √h), objectness and class probabilities
(paper Eqs. 7–10); soft-NMS (paper Eq. 11) keeps overlapping contacts such as a star key's
lobes. Here we train a tiny model for a few epochs on a small simulated sweep, then
evaluate the shipped weights on fresh held-out frames (positions off the 2 mm training
grid, unseen noise seeds) with COCO-style metrics.
""",
    ),
    (
        "code",
        """
import numpy as np, torch
from tactile_grasp.perception.detector.data import simulate_frames
from tactile_grasp.perception.detector.train import TrainConfig, train_detector
from tactile_grasp.perception.detector.detector import Detector, pad_record

torch.manual_seed(0)
train = simulate_frames("train", seed=0, n_frames=240, objects=["button_round", "screwdriver", "knob_eccentric"])
print(len(train), "training frames; classes:", train.class_names)
res = train_detector(train.forces, train.boxes, train.labels, train.class_names, pad_record("fingertip_16x16"),
                     TrainConfig(epochs=6, batch_size=32, threads=1, seed=0),
                     normal_range=train.pad.get("normal_range_N", 0.5))
print("loss per epoch:", [round(h["loss"], 3) for h in res.history], f"({res.seconds:.1f} s)")
""",
    ),
    (
        "md",
        """
## The shipped weights on fresh held-out frames

`Detector.pretrained()` loads the weights shipped in the package (how they were trained is
recorded next to them, `tactile_grasp/data/detector_default.md`).
""",
    ),
    (
        "code",
        """
from tactile_grasp.perception.detector.evaluate import evaluate_detector
from tactile_grasp.perception.metrics import pr_curves
det = Detector.pretrained()
test = simulate_frames("test", seed=4242, n_frames=140)
report, truths, dets = evaluate_detector(det, test, fps_frames=100, study_nms=False)
print({k: round(report[k], 3) for k in ("map50", "map50_95", "precision", "recall", "f1")})
print("AP50 per class:", {k: round(v["ap50"], 3) for k, v in report["per_class"].items()})
""",
    ),
    (
        "code",
        """
from IPython.display import Image
from tactile_grasp.perception.detector.evaluate import plot_pr_curves
plot_pr_curves(truths, dets, test.class_names, "pr.png", title="held-out PR curves (IoU 0.5)")
Image("pr.png")
""",
    ),
    (
        "md",
        """
## The hex key's edge and the Torx key's lobe: a physics second stage

Both keys pressed on a ridge give a straight line of contact one or two taxels wide; what
tells them apart (the hex flats tilt the force by 30 deg, the lobe's curvature less) shows
only at the line's own pose on the taxel grid, which the network does not find. The
detector's second stage fits the frame's line with both keys' ideal line profiles (a table
built from the simulator's noise-free frames, `detector.verify`) and adds the
log-likelihood ratio to the network's hex-vs-Torx logit. Below: the same frames with the
network alone and with the verifier.
""",
    ),
    (
        "code",
        """
from tactile_grasp.perception.detector.verify import LineVerifier
from tactile_grasp.sensor import get_pad, simulate
pad = get_pad()
plain = det.with_nms(det.nms_method, verify=False)
rep0, _, _ = evaluate_detector(plain, test, fps_frames=0, study_nms=False)
for name, r in (("network alone", rep0), ("with the verifier", report)):
    print(f"{name:18s} mAP@0.5 {r['map50']:.3f}  hex/Torx confusion {r['hex_star_confusion']:.3f}")
v = LineVerifier()
hex_frame = simulate(pad, "hex_key", surface="long_arm_edge", normal_force=3.0, angle=0.3, lateral=2e-4)
lobe_frame = simulate(pad, "star_key", surface="long_arm_lobe", normal_force=3.0, angle=0.3, lateral=2e-4)
for name, fr in (("hex edge", hex_frame), ("Torx lobe", lobe_frame)):
    call = v.hex_torx(fr)
    print(f"{name}: log-likelihood ratio hex/Torx {call.log_ratio:+.1f}")
""",
    ),
    (
        "md",
        """
## Hard NMS against soft-NMS on a multi-contact frame

A star key pressed in a valley gives two lobes whose boxes overlap (IoU 1/3 here); hard
NMS at an IoU threshold of 0.3 deletes one of them, the linear soft-NMS of paper Eq. 11
with N_t = 0.3 only lowers its score.
""",
    ),
    (
        "code",
        """
from tactile_grasp.perception.nms import hard_nms, soft_nms
boxes = np.array([[2.0, 6.0, 14.0, 8.0], [2.0, 7.0, 14.0, 9.0], [2.0, 12.0, 6.0, 14.0]])
scores = np.array([0.95, 0.9, 0.6])
h = hard_nms(boxes, scores, 0.3)
print("hard NMS keeps", h.indices)
s = soft_nms(boxes, scores, method="linear", nt=0.3)
print("soft-NMS keeps", s.indices, "with scores", np.round(s.scores, 3))
""",
    ),
]

NB04 = [
    (
        "md",
        """
# 04 — Closed-loop re-planning toward the centre of gravity

The pinch gripper grasps a hex key 25 mm away from its centre of gravity (COG), on the
long arm's side (on the other side, at +25 mm, the pads would reach its bend). Gravity's
torque about the pinch axis must then be carried by torsional friction in the pads, which
shows up in the tactile shear field as a swirl. The `GraspPlanner` reads the lever arm
(torsion / tangential load) from the two pads, solves the friction-cone QP for the grip,
and, once the estimate has converged, re-plans the fingertip placement toward the
estimated COG. The `PinchWorld` owns the truth (the planner never sees it).

The estimate's `cog_offset` is signed along its own `axis_in_hand`, the contact's
principal axis, whose sign the frames do not fix; the truth's `world.cog_offset()` is
along the tool's +x. To compare the two, the cells below turn the estimate onto the
tool's +x (the sign of `axis_in_hand @ world.axis_in_hand()`).
""",
    ),
    (
        "code",
        """
import numpy as np
from tactile_grasp.hand import Hand
from tactile_grasp.planning import GraspPlanner
from tactile_grasp.sim.world import PinchWorld
from tactile_grasp.tasks.tool import ToolTask

hand = Hand.load("pinch_gripper")
world = PinchWorld(hand, "hex_key", seed=0)
world.place(-0.025, np.deg2rad(10.0))      # grasp 25 mm off the COG, tool tilted 10 deg
task = ToolTask("hex_key")
planner = GraspPlanner(hand, task, perceive_edges=False)
print(f"true offset {world.cog_offset() * 1e3:.1f} mm, mass {world.mass * 1e3:.1f} g")
""",
    ),
    (
        "md",
        """
## Lift, estimate, re-grasp

Each `planner.step` is one perceive → estimate → QP → check → decide cycle and returns a
frozen `PlanStep`. We lift by lowering the support under the tool, then let the planner
estimate until it asks for a re-grasp, and execute its new joint targets.
""",
    ),
    (
        "code",
        """
grip = task.grip_min
def cycle(support=None):
    global grip
    ws = world.step(grip, support=support)
    st = planner.step(ws.frames, world.q, ws.t)
    grip = st.grip_force
    return ws, st

for support in (1.0, 1.0, 0.75, 0.5, 0.25, 0.0):
    ws, st = cycle(support)
planner.begin_estimate()
for k in range(80):
    ws, st = cycle()
    if st.action == "regrasp":
        break
e = st.estimate
along_x = lambda est: est.cog_offset * np.sign(est.axis_in_hand @ world.axis_in_hand())  # onto the tool's +x
print(f"after {k + 1} cycles: action {st.action!r} ({st.reason})")
print(f"estimated offset {along_x(e) * 1e3:+.2f} ± {e.cog_offset_std * 1e3:.2f} mm, true {world.cog_offset() * 1e3:+.2f} mm")
print("grip per pad [N]:", round(st.grip_force, 2), " joint torques [N or N m]:", np.round(st.torques, 3))
print("force closure:", st.quality.force_closure, " epsilon:", round(st.quality.epsilon, 4), " torque ratio:", round(st.quality.torque_ratio, 3))
print({k: f"{v * 1e6:.0f} us" for k, v in st.timings.items()})
""",
    ),
    (
        "code",
        """
for n in range(3):                  # at most 3 re-grasps
    if st.action != "regrasp":
        break
    world.regrasp(st.targets.q)     # the hand moves to the planned placement
    planner.regrasp_done()
    grip = task.grip_min
    for support in (1.0, 1.0, 0.75, 0.5, 0.25, 0.0):
        ws, st = cycle(support)
    planner.begin_estimate()
    for k in range(80):
        ws, st = cycle()
        if st.action == "regrasp" or (st.estimate.converged and st.action == "hold"):
            break
    print(f"re-grasp {n + 1}: true offset {world.cog_offset() * 1e3:+.2f} mm, "
          f"estimated {along_x(st.estimate) * 1e3:+.2f} mm, next action {st.action!r}, grip {st.grip_force:.2f} N")
""",
    ),
    (
        "md",
        """
## Many seeded trials, and the convergence plot

`run_trials` runs whole seeded trials (random 10–40 mm initial offsets, ±20° tilt, a push
at the end); the tool task succeeds when the final true offset is ≤ 2 mm, nothing dropped,
the grip stayed within its limit, with ≤ 3 re-grasps.
""",
    ),
    (
        "code",
        """
from IPython.display import Image
from tactile_grasp.sim import run_trials
from tactile_grasp.viz.figures import plot_convergence
summary = run_trials("tool", "screwdriver", trials=4, seed=7, progress=False)
for t in summary.trials:
    print(f"seed {t.seed}: success {t.success}, final offset {t.final_cog_offset * 1e3:.2f} mm, re-grasps {t.regrasps}")
Image(plot_convergence(summary.trials, "convergence.png"))
""",
    ),
]

NOTEBOOKS = {
    "01_tactile_vector_arrays": NB01,
    "02_detector": NB02,
    "03_grasp_wrench_space": NB03,
    "04_closed_loop": NB04,
}
