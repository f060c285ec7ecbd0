"""Recorders that the closed loop calls to show or export a run.

``make_recorder(meshcat=True)`` opens a live meshcat viewer (a ``meshcat-server``
subprocess, stopped again by :meth:`Recorder.close`); ``make_recorder(export_html=F)``
records the run into a meshcat animation in-process (no server, no display) and writes
one self-contained HTML page on close. Both can be combined.

The loop calls, for each trial: ``start_trial(task, object_name, hand, obj)``, then
``record(t, q=..., transform_object_to_hand=..., frames=..., contact_forces=...,
cog_true_in_hand=..., cog_est_in_hand=...)`` every step, then ``end_trial(result)``.
The export holds the first trial (one object per scene); at most ``max_frames``
evenly spaced steps are kept so that pages stay small.
"""

from __future__ import annotations

import contextlib
import os
import sys

import numpy as np

from .scene import GraspScene

__all__ = ["Recorder", "make_recorder"]


class Recorder:
    """Live viewer and/or static-HTML export of closed-loop trials.

    Args:
        meshcat: open a live meshcat viewer.
        export_html: path of the HTML animation to write on :meth:`close`.
        max_frames: most animation frames kept in the export.
        fps: animation frame rate [1/s].
    """

    def __init__(
        self,
        meshcat: bool = False,
        export_html: str | None = None,
        max_frames: int = 80,
        fps: int = 20,
    ):
        from .._checks import check_int
        from ..exceptions import InputError

        check_int("max_frames", max_frames, 1)
        check_int("fps", fps, 1, "frames per second")
        if export_html is not None:
            if not isinstance(export_html, (str, os.PathLike)) or not str(export_html):
                raise InputError("export_html", export_html, "a file path")
            if os.path.isdir(export_html):
                raise InputError("export_html", str(export_html), "a file path, not a directory")
        self.export_html = export_html
        self.max_frames = int(max_frames)
        self.fps = int(fps)
        self._live = None
        self._live_scene = None
        self._offline = None
        self._scene = None
        self._records: list[dict] = []
        self._trials = 0
        self._nq: int | None = None  # the hand's, from start_trial
        self._exported = False
        if meshcat:
            try:
                import meshcat as mc
            except ImportError as exc:  # pragma: no cover
                from ..exceptions import OptionalDependencyError

                raise OptionalDependencyError("the live viewer", "meshcat") from exc
            # meshcat prints its URL on stdout; keep stdout for the --json object
            with contextlib.redirect_stdout(sys.stderr):
                self._live = mc.Visualizer()
            print(f"meshcat viewer: {self._live.url()}", file=sys.stderr)

    # -------------------------------------------------------------- loop interface
    def start_trial(self, task: str, object_name: str, hand, obj) -> None:
        self._trials += 1
        self._nq = int(hand.nq)
        if self._live is not None:
            self._live["tactile_grasp"].delete()
            self._live_scene = GraspScene(self._live, hand, obj)
        if self.export_html and self._trials == 1:
            from .offline import offline_visualizer

            self._offline = offline_visualizer()
            self._scene = GraspScene(self._offline, hand, obj)
            self._title = f"tactile_grasp {task} / {object_name}"

    def record(
        self,
        t: float,
        q,
        transform_object_to_hand=None,
        frames=None,
        contact_forces=None,
        cog_true_in_hand=None,
        cog_est_in_hand=None,
        readings=None,
    ) -> None:
        """Record one step (module docstring), checked here, not when the page is
        written at the end of the run.

        Args:
            t: time [s].
            q: (nq,) hand configuration [rad or m].
            transform_object_to_hand: (4, 4) homogeneous object pose in the hand frame.
            frames: pad name -> ``TactileFrame`` shown on the pads.
            contact_forces: pad name -> (3,) force on the object [N], hand frame.
            cog_true_in_hand, cog_est_in_hand: (3,) COG positions [m], hand frame (an
                estimate with NaN, none made yet, shows no marker).
            readings: pad name -> the frame the planner was given (None: dropped),
                where ``frames`` shows another (the noise-free one of a dropped read);
                not drawn (:class:`tactile_grasp.sim.frame_recorder.FrameRecorder`
                keeps it).

        Raises:
            InputError: before :meth:`start_trial`, or an argument of the wrong shape
                or not finite.
        """
        from .._checks import as_array, as_finite_float
        from ..exceptions import InputError

        if not self._trials:
            raise InputError("record", "<before start_trial>", "start_trial(...) first")
        as_finite_float("t", t)

        def vec(name, v, shape):
            return None if v is None else as_array(name, v, shape)

        # an estimate not made yet (NaN) shows no marker
        est = None
        if cog_est_in_hand is not None:
            est = as_array("cog_est_in_hand", cog_est_in_hand, (3,), allow_nan=True)
        cf = None
        if contact_forces:
            cf = {k: as_array(f"contact_forces[{k!r}]", v, (3,)) for k, v in contact_forces.items()}
        state = dict(
            q=as_array("q", q, (self._nq,)),
            transform_object_to_hand=vec(
                "transform_object_to_hand", transform_object_to_hand, (4, 4)
            ),
            frames=dict(frames) if frames else None,
            contact_forces=cf,
            cog_true_in_hand=vec("cog_true_in_hand", cog_true_in_hand, (3,)),
            cog_est_in_hand=est if est is None or np.isfinite(est).all() else None,
        )
        if self._live_scene is not None:
            self._live_scene.update(**state)
        if self._scene is not None and self._trials == 1:
            self._records.append(state)

    def end_trial(self, result=None) -> None:
        if self._scene is not None and self._trials == 1 and not self._exported:
            self._write()

    @property
    def exported(self) -> bool:
        """Whether the page has been written (at the end of the first trial)."""
        return self._exported

    def discard(self) -> None:
        """Drop the export not written yet (the first trial unfinished: the run was
        stopped), so that :meth:`close` writes no page of part of a trial under the
        ``export_html`` name; a page written already stays. The viewer stays open
        until :meth:`close`."""
        if not self._exported:
            self._scene = None
            self._records = []

    def close(self) -> None:
        if self._scene is not None and not self._exported:
            self._write()
        if self._live is not None:
            proc = getattr(self._live.window, "server_proc", None)
            if proc is not None:
                proc.terminate()
                try:
                    proc.wait(timeout=5)
                except Exception:  # pragma: no cover
                    proc.kill()
            self._live = None

    # ------------------------------------------------------------------ export
    def _write(self) -> None:
        from meshcat.animation import Animation

        recs = self._records
        if recs:
            idx = np.unique(
                np.linspace(0, len(recs) - 1, min(self.max_frames, len(recs))).astype(int)
            )
            self._scene.update(**recs[0])  # the still scene (first state)
            anim = Animation(default_framerate=self.fps)
            for i, k in enumerate(idx):
                with anim.at_frame(self._offline, i) as frame:
                    self._scene.update(**recs[k], target=frame)
            self._offline.set_animation(anim, play=True, repetitions=0)
        html = self._offline.window.static_html(title=self._title)
        d = os.path.dirname(os.path.abspath(self.export_html))
        os.makedirs(d, exist_ok=True)
        from .._io import write_atomically  # the whole page or none (Ctrl-C, full disk)

        write_atomically(self.export_html, lambda tmp: tmp.write_text(html, encoding="utf-8"))
        self._exported = True
        self._records = []


def make_recorder(meshcat: bool = False, export_html: str | None = None, **kw) -> Recorder:
    """A :class:`Recorder` (live viewer with ``meshcat``, HTML export with ``export_html``)."""
    return Recorder(meshcat=meshcat, export_html=export_html, **kw)
