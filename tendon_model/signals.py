"""SIGTERM and SIGHUP unwind like Ctrl-C, and an interruption a library swallowed is raised again.

A batch scheduler cancels a job with SIGTERM (a closed terminal sends SIGHUP): inside
:func:`stop_on_signals` either raises :class:`Terminated`, a KeyboardInterrupt, so it takes
Ctrl-C's path through every ``finally`` (workers killed, lock released, temporaries removed)
and no ``except Exception`` stores it as a task's failure. Some optimisers catch everything,
KeyboardInterrupt included (pymoo's CMA-ES wraps its generator in a bare ``except``) and end
early as if converged: every signal of the block is recorded, and :func:`raise_if_signalled`
raises it again where a caller is about to keep a result that may have been cut short.
"""

from __future__ import annotations

import signal
import threading
from contextlib import contextmanager

__all__ = ["Terminated", "stop_on_signals", "raise_if_signalled", "STOP_SIGNALS"]

STOP_SIGNALS = ("SIGINT", "SIGTERM", "SIGHUP")
"""The signals :func:`stop_on_signals` turns into an interruption (those the platform has)."""


class Terminated(KeyboardInterrupt):
    """A termination signal (SIGTERM, SIGHUP) arrived: unwinds like Ctrl-C.

    ``exit_status`` is the shell's for a process the signal killed: 128 + its number (143 for
    SIGTERM, 129 for SIGHUP).
    """

    def __init__(self, signum: int):
        super().__init__(signal.Signals(signum).name)
        self.signum = int(signum)

    @property
    def exit_status(self) -> int:
        return 128 + self.signum

    def __reduce__(self):
        return type(self), (self.signum,)


_STATE = {"depth": 0, "received": []}


def _interruption(signum: int) -> KeyboardInterrupt:
    return KeyboardInterrupt() if signum == signal.SIGINT else Terminated(signum)


def _handler(signum, frame):
    _STATE["received"].append(signum)
    raise _interruption(signum)


@contextmanager
def stop_on_signals(names=("SIGTERM", "SIGHUP")):
    """Within the block the signals ``names`` (of :data:`STOP_SIGNALS`) raise: SIGINT
    KeyboardInterrupt, SIGTERM and SIGHUP :class:`Terminated`, each recorded for
    :func:`raise_if_signalled`; the previous handlers are put back afterwards.

    A signal whose handler is not the default (SIG_IGN under ``nohup``, or a handler of the
    caller's own) is left alone. Only the main thread can set handlers: elsewhere the block
    changes nothing. Blocks nest (an inner one adds its signals; the record is the outermost's).
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {}
    for name in names:
        signum = getattr(signal, name, None)
        if name not in STOP_SIGNALS or signum is None:
            continue
        current = signal.getsignal(signum)
        if current is signal.SIG_DFL or (signum == signal.SIGINT and current is signal.default_int_handler):
            previous[signum] = signal.signal(signum, _handler)
    outermost = _STATE["depth"] == 0
    if outermost:
        _STATE["received"] = []
    _STATE["depth"] += 1
    try:
        yield
    finally:
        _STATE["depth"] -= 1
        for signum, handler in previous.items():
            signal.signal(signum, handler)
        if outermost:
            _STATE["received"] = []


def raise_if_signalled() -> None:
    """Raise the interruption of the first signal received in the :func:`stop_on_signals` block
    (code that caught it has gone on: its result may be cut short); nothing if none arrived."""
    if _STATE["received"]:
        raise _interruption(_STATE["received"][0])
