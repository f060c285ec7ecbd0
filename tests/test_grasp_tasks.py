"""Task wrench sets and the task-oriented measure alpha."""

import math

import numpy as np
import pytest

from tactile_grasp.contact.friction import torsion_coefficient
from tactile_grasp.exceptions import ConfigurationError, InputError, NegativeValueError
from tactile_grasp.grasp import (
    Contact,
    TaskWrenchSet,
    button_push_task,
    gravity_task,
    knob_torque_task,
    minkowski_sum,
    solve_contact_forces,
    task_quality,
)

R, MU, PATCH, G0 = 0.03, 0.5, 4e-3, 9.80665


def soft_pinch(mu=MU, patch=PATCH):
    return [
        Contact.soft_from_patch([R, 0, 0], [-1, 0, 0], mu, patch),
        Contact.soft_from_patch([-R, 0, 0], [1, 0, 0], mu, patch),
    ]


@pytest.mark.parametrize("offset", [0.0, 0.005, 0.01, 0.03])
def test_required_grip_grows_with_cog_offset_as_torsion_predicts(offset):
    # gravity m g along -z; a COG offset c along y gives a torque c m g about the pinch
    # axis, carried by torsion gamma * sum f_n; the shear m g by friction mu * sum f_n
    # (a pyramid edge lies along z). Independent limits: sum f_n = max(mg/mu, c mg/gamma).
    mass = 0.1
    q = task_quality(soft_pinch(), gravity_task(mass, cog_offset=[0, offset, 0]), torque_scale=R)
    gamma = torsion_coefficient(MU, PATCH)
    expected = max(mass * G0 / MU, offset * mass * G0 / gamma)
    assert q.required_normal_force == pytest.approx(expected, rel=1e-9)
    assert q.alpha == pytest.approx(1.0 / expected, rel=1e-9)


def test_alpha_agrees_with_the_force_qp_budget():
    task = minkowski_sum(
        gravity_task(0.15, cog_offset=[0.0, 0.004, 0.002], force_disturbance=0.3),
        button_push_task([0.0, 0.0, 0.06], [0.0, 0.0, 1.0], 1.5, lateral_ratio=0.2),
    )
    cs = soft_pinch() + [Contact([0.0, -R, 0.0], [0.0, 1.0, 0.0], 0.6)]
    q = task_quality(cs, task, torque_scale=R)
    assert q.method == "facets" and 0 < q.alpha < math.inf
    budget = q.required_normal_force
    w = q.limiting_wrench
    ok = solve_contact_forces(cs, w, objective="max_margin", grip_budget=budget * 1.001)
    bad = solve_contact_forces(cs, w, objective="max_margin", grip_budget=budget * 0.999)
    assert ok.status == "optimal" and bad.status == "infeasible"
    assert "grip_budget" in bad.binding or any(b.startswith("friction") for b in bad.binding)
    # every other vertex is held within the same budget
    for v in task.vertices[::7]:
        sol = solve_contact_forces(cs, v, objective="max_margin", grip_budget=budget * 1.001)
        assert sol.ok


def test_lp_path_matches_facet_path_and_handles_non_closure():
    cs = soft_pinch()
    task = gravity_task(0.1, cog_offset=[0, 0.01, 0], torque_disturbance=0.001)
    facets = task_quality(cs, task, torque_scale=R)
    # two point contacts are out of closure, but gravity alone is held: LP path
    points = [Contact([R, 0, 0], [-1, 0, 0], MU), Contact([-R, 0, 0], [1, 0, 0], MU)]
    q = task_quality(points, gravity_task(0.1), torque_scale=R)
    assert q.method == "lp"
    assert q.required_normal_force == pytest.approx(0.1 * G0 / MU, rel=1e-7)
    # a torque about the pinch axis cannot be held by point contacts at all
    assert task_quality(points, task, torque_scale=R).alpha == 0.0
    assert facets.alpha > 0


def test_knob_task_is_torsion_and_friction_limited():
    # knob torque T about the pinch axis plus an axial push F along it: the torque needs
    # sum f_n >= T / gamma; the push F along +x is taken by the finger at -R (normal +x)
    cs = soft_pinch()
    gamma = torsion_coefficient(MU, PATCH)
    torque = 0.01
    q = task_quality(cs, knob_torque_task([1.0, 0.0, 0.0], torque), torque_scale=R)
    assert q.required_normal_force == pytest.approx(torque / gamma, rel=1e-9)
    q2 = task_quality(cs, knob_torque_task([1, 0, 0], torque, axial_force=1.0), torque_scale=R)
    assert q2.required_normal_force >= q.required_normal_force


def test_plain_vertex_arrays_are_accepted():
    task = gravity_task(0.1, cog_offset=[0, 0.01, 0])
    a = task_quality(soft_pinch(), task, torque_scale=R)
    b = task_quality(soft_pinch(), np.asarray(task.vertices), torque_scale=R)
    assert a.alpha == b.alpha


def test_builders_and_minkowski_sum():
    g = gravity_task(0.2, force_disturbance=0.1, torque_disturbance=0.01)
    assert g.vertices.shape == (64, 6)
    np.testing.assert_allclose(g.vertices.mean(axis=0), [0, 0, -0.2 * G0, 0, 0, 0], atol=1e-12)
    b = button_push_task([0, 0, 0.05], [0, 0, 1], 2.0)
    np.testing.assert_allclose(b.vertices, [[0] * 6, [0, 0, -2.0, 0, 0, 0]], atol=1e-15)
    b2 = button_push_task([0.01, 0, 0.05], [0, 0, 1], 2.0)
    # -2 N along z at x = 0.01 m: torque p x f = (0, 0.02, 0)
    np.testing.assert_allclose(b2.vertices[1], [0, 0, -2.0, 0, 0.02, 0], atol=1e-15)
    s = minkowski_sum(g, b)
    assert s.vertices.shape == (128, 6)
    planar = gravity_task(0.1, gravity=[0, -G0], cog_offset=[0.01, 0])
    np.testing.assert_allclose(planar.vertices, [[0, -0.1 * G0, -0.01 * 0.1 * G0]])


@pytest.mark.parametrize(
    "make, error",
    [
        (lambda: gravity_task(0.0), NegativeValueError),
        (lambda: gravity_task(0.1, gravity=[0, 0, 0, 1]), InputError),
        (lambda: gravity_task(0.1, force_disturbance=-1), NegativeValueError),
        (lambda: button_push_task([0, 0, 0], [0, 0, 0], 1.0), InputError),
        (lambda: button_push_task([0, 0], [0, 0, 1], 1.0), InputError),
        (lambda: knob_torque_task([0, 0, 1], 0.0), NegativeValueError),
        (lambda: TaskWrenchSet(np.zeros((2, 5))), InputError),
        (lambda: task_quality(soft_pinch(), "gravity"), InputError),
        (
            lambda: task_quality(soft_pinch(), gravity_task(0.1, gravity=[0, -9.81])),
            ConfigurationError,
        ),
    ],
)
def test_bad_input(make, error):
    with pytest.raises(error):
        make()


@pytest.mark.parametrize("n_lateral", [3, 4, 8])
def test_button_push_reactions_circumscribe_the_tip_friction_cone(n_lateral):
    # the tip's friction cone |f_t| <= mu F must lie inside the task set (a task set
    # inside it would ask the grasp for less than the button can push back with): the
    # lateral vertices sit at mu F / cos(pi/n), so the polygon's inradius is mu F
    f, mu = 2.0, 0.3
    tws = button_push_task([0.0, 0.0, 0.05], [0.0, 0.0, 1.0], f, mu, n_lateral)
    forces = tws.vertices[1:, :3]
    np.testing.assert_allclose(forces[:, 2], -f, atol=1e-12)
    lateral = forces[:, :2]
    np.testing.assert_allclose(np.hypot(*lateral.T), mu * f / math.cos(math.pi / n_lateral))
    # every tangential direction reaches mu F inside the polygon of the lateral vertices
    edges = np.roll(lateral, -1, axis=0) - lateral
    normals = np.stack([edges[:, 1], -edges[:, 0]], axis=1)
    normals /= np.linalg.norm(normals, axis=1)[:, None]
    support = np.abs(np.sum(normals * lateral, axis=1))
    np.testing.assert_allclose(support, mu * f, rtol=1e-12)
    # torque of each reaction about the COG: tip x force
    np.testing.assert_allclose(tws.vertices[1:, 3:], np.cross([0.0, 0.0, 0.05], forces))


def test_facet_alpha_matches_the_lp_on_an_asymmetric_grasp():
    from tactile_grasp.grasp.quality import wrench_hull
    from tactile_grasp.grasp.task_wrench import _alpha_lp

    # three contacts, no central symmetry: the facet formula min_f b_f / (a_f . t) over
    # facets with a_f . t > 0 must give the LP's largest scale for every vertex
    cs = soft_pinch() + [Contact([0.0, -R, 0.0], [0.0, 1.0, 0.0], 0.6)]
    task = gravity_task(0.15, cog_offset=[0.0, 0.004, 0.002], force_disturbance=0.3)
    q = task_quality(cs, task, torque_scale=R)
    assert q.method == "facets"
    hull = wrench_hull(cs, 8, R, "normal_bound")
    t = -task.vertices.copy()
    t[:, 3:] /= R
    lp = min(_alpha_lp(hull.primitives, ti) for ti in t)
    assert q.alpha == pytest.approx(lp, rel=1e-7)
    # one-sided: a load along -y is taken by the third finger's push (+y), the opposite
    # load by the pinch's friction alone, so alpha(t) != alpha(-t)
    for sign in (1.0, -1.0):
        w = np.array([[0.0, -sign, 0.0, 0.0, 0.0, 0.0]])
        ref = _alpha_lp(hull.primitives, -w[0])
        assert task_quality(cs, w, torque_scale=R).alpha == pytest.approx(ref, rel=1e-7)
