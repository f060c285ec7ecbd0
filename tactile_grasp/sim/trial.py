"""Closed-loop trials: the result record and the seeded multi-trial runner.

A trial module (``tactile_grasp.sim.<task>_trial``) provides
``run_trial(object_name, seed, faults="none", recorder=None) -> TrialResult``. The
runner calls it for ``trials`` consecutive seeds derived from one base seed, shows
progress on stderr, and aggregates a :class:`RunSummary`. Trials are independent and
deterministic: the same (task, object, seed, faults) always gives the same result.
"""

from __future__ import annotations

import importlib
import sys
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from .._checks import check_name, check_seed
from .._stop import raise_pending
from ..exceptions import InputError
from ..tasks.button import BUTTON_OBJECTS
from ..tasks.knob import KNOB_OBJECTS
from ..tasks.tool import TOOL_OBJECTS

__all__ = [
    "TrialResult",
    "RunSummary",
    "TASKS",
    "FAULT_PRESETS",
    "run_trials",
    "trial_seed",
]

#: Task families and the catalogue objects each one accepts.
TASKS: dict[str, tuple[str, ...]] = {
    "button": BUTTON_OBJECTS,
    "tool": TOOL_OBJECTS,
    "knob": KNOB_OBJECTS,
}
FAULT_PRESETS = ("none", "default", "harsh")


@dataclass(frozen=True)
class TrialResult:
    """One closed-loop trial.

    Attributes:
        task, object_name, seed, faults: what was run.
        success: the task's success criterion held.
        failure_reason: empty on success; otherwise what failed (e.g. ``"drop"``,
            ``"offset 3.1 mm > 2 mm after 3 re-grasps"``, ``"neighbour button_rect triggered"``).
        final_cog_offset: |grasp point − COG| along the principal axis at the end [m]
            (tool task; NaN elsewhere).
        regrasps: number of re-grasps (placement re-plans executed).
        peak_force: largest total normal force of any pad during the trial [N].
        slips: slip events the planner detected; drops: objects lost.
        steps: loop cycles run; sim_time: simulated time [s].
        metrics: task-specific numbers (final angle error [rad], triggered buttons, ...).
        history: per-step records for plots (offset, forces, time), optional.
    """

    task: str
    object_name: str
    seed: int
    faults: str
    success: bool
    failure_reason: str = ""
    final_cog_offset: float = float("nan")
    regrasps: int = 0
    peak_force: float = 0.0
    slips: int = 0
    drops: int = 0
    steps: int = 0
    sim_time: float = 0.0
    metrics: dict[str, Any] = field(default_factory=dict)
    history: dict[str, list] = field(default_factory=dict)

    def as_dict(self, with_history: bool = False) -> dict[str, Any]:
        d = asdict(self)
        if not with_history:
            d.pop("history")
        d["final_cog_offset_mm"] = d.pop("final_cog_offset") * 1e3
        d["peak_force_N"] = d.pop("peak_force")
        return d


@dataclass(frozen=True)
class RunSummary:
    task: str
    object_name: str
    faults: str
    trials: tuple[TrialResult, ...]
    loop_hz: float
    wall_time: float
    #: the base seed of :func:`run_trials` (trial i ran ``trial_seed(seed, i)``)
    seed: int | None = None

    @property
    def success_rate(self) -> float:
        return float(np.mean([t.success for t in self.trials])) if self.trials else 0.0

    @property
    def named_rate(self) -> float | None:
        """Share of the trials whose planner named the object right (its detector's
        ``metrics["named_object"]``), over the trials whose planner had a detector
        (``metrics["detector"]``; one that never named the object counts as wrong);
        None when none had (a task that names nothing, or no detector)."""
        named = [
            t.metrics.get("named_object")
            for t in self.trials
            if "named_object" in t.metrics and t.metrics.get("detector", True)
        ]
        if not named:
            return None
        return float(np.mean([n == self.object_name for n in named]))

    @property
    def named_text(self) -> str:
        """``", named right 96 %"`` for a summary line, ``""`` when no name is reported."""
        rate = self.named_rate
        return "" if rate is None else f", named right {rate:.0%}"

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready summary; ``seed`` and ``n_trials`` (with the package ``version``)
        rerun it: ``run_trials(task, object, trials=n_trials, seed=seed, faults=...)``."""
        from .. import __version__

        return {
            "task": self.task,
            "object": self.object_name,
            "faults": self.faults,
            "seed": self.seed,
            "n_trials": len(self.trials),
            "version": __version__,
            "success_rate": self.success_rate,
            "named_rate": self.named_rate,
            "loop_hz": self.loop_hz,
            "wall_time_s": self.wall_time,
            "trials": [t.as_dict() for t in self.trials],
        }


def check_options(
    name: str, options: dict, target: Callable, *, also: tuple = (), supplied: int = 0
) -> None:
    """Every key of ``options`` must be a keyword of ``target`` (or in ``also``), other
    than its first ``supplied`` parameters after ``self`` (the caller passes those): an
    :class:`InputError` naming ``name``, the key and the keywords taken, not the bare
    ``TypeError`` of the call."""
    import inspect

    params = [p for k, p in inspect.signature(target).parameters.items() if k != "self"]
    keyword = (inspect.Parameter.KEYWORD_ONLY, inspect.Parameter.POSITIONAL_OR_KEYWORD)
    taken = {p.name for p in params[supplied:] if p.kind in keyword} | set(also)
    for key in options:
        if key not in taken:
            raise InputError(
                f"{name}[{key!r}]", options[key], f"a keyword of {', '.join(sorted(taken))}"
            )


def trial_seed(base_seed: int, index: int) -> int:
    """Seed of trial ``index`` of a run started from ``base_seed`` (independent streams).

    A base seed of 2**32 or more is the entropy of a ``SeedSequence`` with the index as
    its spawn key: as one list ``[base_seed, index]`` its 32-bit words ran together
    with the index's, so that ``trial_seed(2**32, 0)`` was ``trial_seed(0, 1)`` (and
    ``trial_seed(b + k * 2**32, 0)`` was ``trial_seed(b, k)``). Smaller base seeds keep
    the list, and with it the trials of every run reported so far.
    """
    base_seed = check_seed("base_seed", base_seed)
    index = check_seed("index", index)
    if base_seed < 2**32:
        seq = np.random.SeedSequence([base_seed, index])
    else:
        seq = np.random.SeedSequence(base_seed, spawn_key=(index,))
    return int(seq.generate_state(1)[0])


def run_trials(
    task: str,
    object_name: str | None = None,
    *,
    trials: int = 10,
    seed: int = 0,
    faults: str = "none",
    recorder: Any = None,
    progress: bool = True,
    trial_fn: Callable[..., TrialResult] | None = None,
    options: dict | None = None,
) -> RunSummary:
    """Run ``trials`` seeded closed-loop trials of ``task`` on ``object_name``.

    Args:
        task: ``"button"``, ``"tool"`` or ``"knob"``.
        object_name: a catalogue object accepted by the task (default: its first).
        trials: number of trials (> 0).
        seed: base seed; trial i uses ``trial_seed(seed, i)``.
        faults: sensor fault preset, ``"none"``, ``"default"`` or ``"harsh"``.
        recorder: optional viewer/recorder passed to every trial (meshcat scenes).
        options: keywords of the task's ``run_trial`` for every trial (e.g. the knob's
            ``target`` [rad], the tool's ``mass_scale``); an unknown one is an
            :class:`InputError` naming it, before any trial.
    """
    check_name("task", task, TASKS)
    if object_name is None:
        object_name = TASKS[task][0]
    check_name("object", object_name, TASKS[task])
    check_name("faults", faults, FAULT_PRESETS)
    seed = check_seed("seed", seed)
    if isinstance(trials, bool) or int(trials) != trials or trials <= 0:
        raise InputError("trials", trials, "a positive integer")
    if trial_fn is None:
        trial_fn = importlib.import_module(f"tactile_grasp.sim.{task}_trial").run_trial
    options = {} if options is None else dict(options)
    reserved = {"object_name", "seed", "faults", "recorder"} & set(options)
    if reserved:
        key = sorted(reserved)[0]
        raise InputError(f"options[{key!r}]", options[key], "no argument run_trials sets itself")
    import inspect

    if not any(  # a run_trial(**options) passes them on and checks them itself
        p.kind is inspect.Parameter.VAR_KEYWORD
        for p in inspect.signature(trial_fn).parameters.values()
    ):
        check_options("options", options, trial_fn, supplied=4)
    results = []
    t0 = time.perf_counter()
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=trials, desc=f"{task}/{object_name}", file=sys.stderr, leave=False)
    loop_times: list[float] = []
    try:
        for i in range(int(trials)):
            s_i = trial_seed(seed, i)
            try:
                r = trial_fn(object_name, s_i, faults=faults, recorder=recorder, **options)
            except Exception as exc:  # say which trial, to rerun it alone (Python >= 3.11)
                if hasattr(exc, "add_note"):
                    exc.add_note(
                        f"in trial {i} of run_trials({task!r}, {object_name!r}, seed={seed}, "
                        f"faults={faults!r}): run_trial({object_name!r}, {s_i}, faults={faults!r}"
                        + "".join(f", {k}={v!r}" for k, v in options.items())
                        + ")"
                    )
                raise
            results.append(r)
            raise_pending()  # a Ctrl-C a library swallowed in that trial stops here
            lt = r.metrics.get("loop_cycle_s")
            if lt:
                loop_times.extend(np.atleast_1d(lt).tolist())
            if bar is not None:
                bar.update(1)
                bar.set_postfix(success=f"{np.mean([x.success for x in results]):.0%}")
    finally:  # cleared on an error too: the error's line is not appended to the bar
        if bar is not None:
            bar.close()
    wall = time.perf_counter() - t0
    loop_hz = 1.0 / float(np.median(loop_times)) if loop_times else float("nan")
    return RunSummary(task, object_name, faults, tuple(results), loop_hz, wall, seed)
