"""Keep the tactile frames of closed-loop trials as recordings (``run --record-frames``).

:class:`FrameRecorder` is a trial recorder (``run_trials(..., recorder=)``: the
``start_trial`` / ``record`` / ``end_trial`` / ``close`` calls the viewer's recorder
gets) that keeps every frame the planner was given, one stream per pad, and
writes each trial as a recording (:func:`tactile_grasp.sensor.recording.save_frames`)
``<task>_<object>_<seed>.npz`` in its folder (none for a trial that read no frame). Each frame's ``meta`` gains the hand's
joint positions at that cycle (``"q"`` [rad or m]), so a recorded trial can be read
back with ``load_streams`` and fed to a planner again (with ``--faults default|harsh``
the trial's planner also had the pads' calibrations, ``PinchWorld.calibrate(seed)``,
which are not recorded), or looked at with
``tactile-grasp perceive FILE --stream PAD``. The simulator's noise-free frames that a
viewer shows where a read was dropped are not kept: a recording holds what the planner
read (with ``--faults none`` that is the ideal sensor's frame).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np

from ..exceptions import InputError

__all__ = ["FrameRecorder", "TeeRecorder"]


class FrameRecorder:
    """Writes each trial's measured pad frames to ``directory`` (module docstring).

    Attributes:
        paths: the recordings written so far, in trial order.
    """

    def __init__(self, directory: Any):
        if not isinstance(directory, (str, os.PathLike)) or not str(directory):
            raise InputError("directory", directory, "a folder path")
        if Path(directory).exists() and not Path(directory).is_dir():
            raise InputError("directory", str(directory), "a folder, not a file")
        self.directory = Path(directory)
        self.paths: list[Path] = []
        self._trial: dict | None = None

    def start_trial(self, task: str, object_name: str, hand=None, obj=None) -> None:
        self._trial = {"task": task, "object": object_name, "streams": {}, "last": {}}

    def record(self, t: float, *, q=None, frames=None, readings=None, **_: Any) -> None:
        """Keep the frames the planner was given: ``readings`` where the trial passes
        them (pad -> frame, None for a dropped read), else ``frames``."""
        given = frames if readings is None else readings
        if self._trial is None or not given:
            return
        streams, last = self._trial["streams"], self._trial["last"]
        joints = None if q is None else np.asarray(q, dtype=float).tolist()
        for pad, frame in given.items():
            if frame is None:
                continue
            if last.get(pad) is frame:  # a stale frame handed over again: kept once
                continue
            last[pad] = frame
            meta = dict(frame.meta)
            if joints is not None:
                meta["q"] = joints
            streams.setdefault(str(pad), []).append(
                frame.with_forces(frame.forces, saturated=frame.saturated, meta=meta, truth=None)
            )

    def end_trial(self, result=None) -> None:
        trial, self._trial = self._trial, None
        if trial is None or not trial["streams"]:
            return
        from ..sensor.recording import save_frames

        seed = getattr(result, "seed", len(self.paths))
        name = f"{trial['task']}_{trial['object']}_{seed}.npz"
        self.paths.append(save_frames(self.directory / name, trial["streams"]))

    def discard(self) -> None:
        """Drop the unfinished trial's frames (the run was stopped); the recordings
        of the trials done stay."""
        self._trial = None

    def close(self) -> None:
        self._trial = None


class TeeRecorder:
    """Hands every recorder call to each of ``recorders`` (a viewer and a
    :class:`FrameRecorder` together)."""

    def __init__(self, *recorders: Any):
        self.recorders = [r for r in recorders if r is not None]

    def start_trial(self, *args: Any, **kw: Any) -> None:
        for r in self.recorders:
            r.start_trial(*args, **kw)

    def record(self, *args: Any, **kw: Any) -> None:
        for r in self.recorders:
            r.record(*args, **kw)

    def end_trial(self, *args: Any, **kw: Any) -> None:
        for r in self.recorders:
            r.end_trial(*args, **kw)

    def discard(self) -> None:
        for r in self.recorders:
            if hasattr(r, "discard"):
                r.discard()

    def close(self) -> None:
        errors = []
        for r in self.recorders:
            try:
                r.close()
            except Exception as exc:  # close the others, then raise the first
                errors.append(exc)
        if errors:
            raise errors[0]
