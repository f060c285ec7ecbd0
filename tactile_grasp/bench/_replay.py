"""Replay of a recorded loop stream for the closed-loop benches (internal)."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any


def replayer(stream: Sequence[tuple[dict, Any, float]]) -> Callable[[], tuple[dict, Any, float]]:
    """``next_step() -> (frames, q, t)``: the recorded ``stream`` played again and again,
    each lap one stream period later, its step times and its frames' timestamps alike
    (a planner refuses a reading that goes back in time). A lap's frames are built once,
    on the lap's first step."""
    period = stream[-1][2] - stream[0][2] + (stream[-1][2] - stream[0][2]) / max(len(stream) - 1, 1)
    state = {"i": 0, "lap": 0, "frames": [fr for fr, _, _ in stream]}

    def next_step():
        lap, k = divmod(state["i"], len(stream))
        state["i"] += 1
        if lap != state["lap"]:
            dt = lap * period
            state["lap"], state["frames"] = (
                lap,
                [
                    {
                        p: f
                        if f is None
                        else f.with_forces(
                            f.forces, timestamp=f.timestamp + dt, saturated=f.saturated
                        )
                        for p, f in fr.items()
                    }
                    for fr, _, _ in stream
                ],
            )
        _, q, t = stream[k]
        return state["frames"][k], q, t + lap * period

    return next_step
