"""Ctrl-C and SIGTERM at the command line (internal).

Python's own Ctrl-C ends a command with a ``KeyboardInterrupt`` traceback and the
status of a process killed by SIGINT; its SIGTERM ends it at once, no ``finally``
run (temporary files, worker pools and the meshcat-server left behind). Within
:func:`stoppable` a SIGTERM raises :class:`Terminated`, a ``KeyboardInterrupt``, so
both unwind the command the same way (its ``finally`` blocks and ``with`` exits
clean up), and :func:`report` ends it with one line on stderr (and the JSON error
object with ``--json``) and the shell's status, 128 + the signal: 130, 143.

A ``KeyboardInterrupt`` raised where Python cannot pass it on (in a ctypes
callback: numba's compiler calls back into Python while it compiles; a
``__del__``) is printed as "Exception ignored" and dropped, and the command ran on
as if Ctrl-C had not been pressed; within :func:`stoppable` such an interrupt is
raised again in the main thread.

A command that leaves complete output behind when it is stopped (the shards of a
data set, the recordings of the trials done) says so with :func:`keep`: the line
names what stayed.
"""

from __future__ import annotations

import _thread
import contextlib
import signal
import sys
import threading

__all__ = ["Terminated", "keep", "stoppable", "report"]


class Terminated(KeyboardInterrupt):
    """A SIGTERM, raised as an interrupt so that the command cleans up on its way out."""

    def __init__(self, signum: int = signal.SIGTERM):
        super().__init__(signum)
        self.signum = int(signum)


def keep(exc: BaseException, note: str) -> None:
    """Add ``note`` (what of the command's output stays, complete) to the interrupt
    ``exc``; :func:`report` prints it."""
    notes = getattr(exc, "_tactile_grasp_kept", None)
    if notes is None:
        notes = []
        exc._tactile_grasp_kept = notes
    notes.append(note)


def _signum(exc: BaseException) -> int:
    return exc.signum if isinstance(exc, Terminated) else int(signal.SIGINT)


def _signal_main(signum: int) -> None:
    """Send ``signum`` to the main thread (a wait there is woken, as by the first)."""
    if hasattr(signal, "pthread_kill"):
        signal.pthread_kill(threading.main_thread().ident, signum)
    else:  # pragma: no cover - Windows
        _thread.interrupt_main(signum)


@contextlib.contextmanager
def stoppable():
    """A context in which SIGTERM raises :class:`Terminated` (where it has Python's
    default, in the main thread) and a dropped interrupt is raised again (module
    docstring); both are put back afterwards. Each SIGINT and SIGTERM is recorded
    (:mod:`tactile_grasp._stop`): one that a library swallowed without a trace is
    raised between two trials of ``run_trials`` or, at the latest, when the block
    returns (a Ctrl-C while numba compiled the first trial's kernels let a clean
    clone's ``run tool --trials 50`` run to its end and exit 0)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous_hook = sys.unraisablehook
    timers: list[threading.Timer] = []

    def hook(unraisable) -> None:
        exc = unraisable.exc_value
        if isinstance(exc, KeyboardInterrupt):  # raised again, where it can be
            # from another thread, a moment later: the handler of a signal raised here
            # would run in this hook (Python code), and be dropped again; one dropped
            # again (the main thread in the next callback) comes back here
            timer = threading.Timer(0.05, _signal_main, (_signum(exc),))
            timer.daemon = True
            timers.append(timer)
            timer.start()
            return
        previous_hook(unraisable)

    from .. import _stop

    def stop(signum, frame):
        _stop._received.append(int(signum))
        raise Terminated(signum)

    def interrupt(signum, frame):
        _stop._received.append(int(signum))
        raise KeyboardInterrupt

    term = signal.getsignal(signal.SIGTERM) is signal.SIG_DFL
    intr = signal.getsignal(signal.SIGINT) is signal.default_int_handler
    # the stoppable that installs a handler keeps the record (tactile_grasp._stop),
    # empty on the way in and out: a signal recorded here is never raised later, by a
    # run_trials called outside any stoppable
    owner = term or intr
    if owner:
        del _stop._received[:]
    if term:
        signal.signal(signal.SIGTERM, stop)
    if intr:
        signal.signal(signal.SIGINT, interrupt)
    sys.unraisablehook = hook
    try:
        yield
        if owner:  # an interrupt a library swallowed: the command ends as stopped
            _stop.raise_pending()
    finally:
        sys.unraisablehook = previous_hook
        for timer in timers:  # none is to come after the command
            timer.cancel()
        if term:
            signal.signal(signal.SIGTERM, signal.SIG_DFL)
        if intr:
            signal.signal(signal.SIGINT, signal.default_int_handler)
        if owner:
            del _stop._received[:]


def _forget_unhandled_interrupt() -> None:
    """Clear CPython's record of an interrupt that left a string ``exec``.

    An interrupt raised in code run by ``exec(text, ...)`` (``dataclasses`` build their
    methods so; ``import torch`` runs hundreds) is recorded by CPython as unhandled even
    when it is caught later, and under ``python -m`` the interpreter then kills itself
    with SIGINT once the command has returned: its 130 or 143 lost (a caller's
    ``subprocess`` reads -2). Every string ``exec`` clears the record first.
    """
    exec("pass", {})


def report(prog: str, exc: BaseException, as_json: bool) -> int:
    """Print that the command was stopped (and what it kept) and return its exit
    status, 128 + the signal."""
    import json

    _forget_unhandled_interrupt()
    what = "terminated (SIGTERM)" if isinstance(exc, Terminated) else "interrupted"
    message = "; ".join([what, *getattr(exc, "_tactile_grasp_kept", [])])
    if as_json:
        with contextlib.suppress(OSError):
            print(json.dumps({"error": type(exc).__name__, "message": message}), flush=True)
    with contextlib.suppress(OSError):
        print(f"{prog}: {message}", file=sys.stderr, flush=True)
    return 128 + _signum(exc)
