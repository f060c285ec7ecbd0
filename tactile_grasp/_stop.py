"""Interrupts that a library swallowed (internal).

Within :func:`tactile_grasp.commands._interrupt.stoppable` the SIGINT and SIGTERM
handlers record each signal here before they raise. Where the interrupt is lost on
its way up (raised inside a callback that a compiled library calls, numba's compiler
while it compiles a kernel, and dropped there without reaching
``sys.unraisablehook``), the command would run on to its end as if Ctrl-C had not
been pressed: a loop that calls :func:`raise_pending` between its items (a trial of
``run_trials``) stops at the next one, and ``stoppable`` raises it when its block
returns. Outside ``stoppable`` nothing is recorded and :func:`raise_pending` does
nothing.
"""

from __future__ import annotations

import signal

__all__ = ["raise_pending"]

#: signals received within ``stoppable`` and not yet raised out of it (its own list)
_received: list[int] = []


def _interrupt(signum: int) -> KeyboardInterrupt:
    """The interrupt of ``signum``: a ``KeyboardInterrupt`` for SIGINT, else
    :class:`~tactile_grasp.commands._interrupt.Terminated`."""
    if signum == int(signal.SIGINT):
        return KeyboardInterrupt()
    from .commands._interrupt import Terminated

    return Terminated(signum)


def raise_pending() -> None:
    """Raise the last recorded interrupt again, if one was received and has not yet
    left ``stoppable`` (module docstring)."""
    if _received:
        signum = _received[-1]
        del _received[:]
        raise _interrupt(signum)
