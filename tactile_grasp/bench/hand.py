"""Benchmarks of the hand: FK + Jacobians [µs], IK [ms], placement re-plans [ms].

Cases:

- ``hand.fk_jac_allegro``: poses and 6×16 Jacobians of the 4 Allegro pads
  (:meth:`Hand.pad_kinematics`), baseline the bare Pinocchio calls it wraps.
- ``hand.fk_jac_gripper``: the same for the 2 pads of the pinch gripper.
- ``hand.fk_casadi_allegro``: the casadi pad-pose function (no Jacobian).
- ``hand.ik_allegro`` / ``hand.ik_gripper``: IK from the home configuration to the poses
  (position + normal) of seeded random reachable configurations, cycling over 16 sets.
- ``hand.placement_replan``: warm-started re-plan of a pinch on a 32 mm bar whose COG
  estimate alternates between 4 positions; baseline ``hand.placement_cold`` (no warm
  start, from the home configuration).
"""

from __future__ import annotations

import itertools

import numpy as np

from . import BenchCase

__all__ = ["cases"]


def _hand(name: str):
    from tactile_grasp.hand import Hand

    return Hand.load(name)


def _fk_jac(name: str):
    def setup():
        hand = _hand(name)
        qs = itertools.cycle([hand.random_configuration(s) for s in range(16)])
        return lambda: hand.pad_kinematics(next(qs))

    return setup


def _fk_jac_raw():
    import pinocchio as pin

    hand = _hand("allegro_right")
    model, data = hand.model, hand.data
    fids = [hand.pad_frame_id(n) for n in hand.pad_names]
    lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    qs = itertools.cycle([hand.random_configuration(s) for s in range(16)])

    def call():
        pin.computeJointJacobians(model, data, next(qs))
        pin.updateFramePlacements(model, data)
        return [(data.oMf[f], pin.getFrameJacobian(model, data, f, lwa)) for f in fids]

    return call


def _fk_casadi():
    hand = _hand("allegro_right")
    fun = hand.symbolic().pad_poses_function
    qs = itertools.cycle([hand.random_configuration(s) for s in range(16)])
    return lambda: fun(next(qs))


def _ik(name: str):
    def setup():
        from tactile_grasp.hand import IKTarget

        hand = _hand(name)
        sets = []
        for s in range(16):
            poses = hand.pad_poses(hand.random_configuration(1000 + s, margin=0.02))
            sets.append([IKTarget(n, p.position, p.normal) for n, p in poses.items()])
        it = itertools.cycle(sets)
        return lambda: hand.solve_ik(next(it))

    return setup


def _placement(warm: bool):
    def setup():
        from tactile_grasp.planning import CylinderSurface, PlacementOptimizer, PlacementProblem

        hand = _hand("pinch_gripper")
        opt = PlacementOptimizer(hand)
        t = np.eye(4)
        t[:3, :3] = [[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]
        t[:3, 3] = [0.0, 0.0, 0.12]
        surf = CylinderSurface.centred(0.016, 0.12)
        problems = itertools.cycle(
            [PlacementProblem(surf, t, [0.0, 0.0, s]) for s in (0.0, 0.012, 0.03, 0.02)]
        )
        q_home = hand.home()
        q_home[6:] = 0.02
        state = {"q": q_home}

        def call():
            if warm:
                res = opt.solve(next(problems), state["q"])
                state["q"] = res.q
            else:
                opt.reset_warm_start()
                res = opt.solve(next(problems), q_home, warm_start=False)
            return res

        return call

    return setup


def cases() -> list[BenchCase]:
    return [
        BenchCase(
            "hand.fk_jac_allegro",
            _fk_jac("allegro_right"),
            unit="us",
            baseline="hand.fk_jac_allegro_raw",
            note="4 pad poses + 6x16 LWA Jacobians (Hand.pad_kinematics)",
        ),
        BenchCase(
            "hand.fk_jac_allegro_raw",
            _fk_jac_raw,
            unit="us",
            note="bare Pinocchio computeJointJacobians + frames, 4 pads",
        ),
        BenchCase(
            "hand.fk_jac_gripper",
            _fk_jac("pinch_gripper"),
            unit="us",
            note="2 pad poses + 6x8 Jacobians",
        ),
        BenchCase(
            "hand.fk_casadi_allegro",
            _fk_casadi,
            unit="us",
            note="casadi pad-pose function, 4 pads",
        ),
        BenchCase(
            "hand.ik_allegro",
            _ik("allegro_right"),
            unit="ms",
            warmup=3,
            repeats=32,
            note="4 pads, position + normal, from home (DLS QP, daqp)",
        ),
        BenchCase(
            "hand.ik_gripper",
            _ik("pinch_gripper"),
            unit="ms",
            warmup=3,
            repeats=32,
            note="2 pads, position + normal, from home",
        ),
        BenchCase(
            "hand.placement_replan",
            _placement(True),
            unit="ms",
            baseline="hand.placement_cold",
            warmup=4,
            repeats=40,
            note="pinch on a 32 mm bar, COG moves, warm-started IPOPT",
        ),
        BenchCase(
            "hand.placement_cold",
            _placement(False),
            unit="ms",
            warmup=2,
            repeats=20,
            note="same, cold start from home",
        ),
    ]
