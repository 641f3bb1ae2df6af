"""Termination requests during a sol: SIGTERM or SIGINT end it in a safe stop, not a crash.

A flight executive asked to stop (an operator's Ctrl-C, a supervisor's SIGTERM) must not
leave the robot wherever the request caught it. While a sol runs, the first such signal
only records the request on the :class:`~rstar_exec.executive.runner.Executive`; the
primitive under way completes (at most one primitive's wall time), no further primitive
starts, and the executive answers a ``terminated`` fault like any other: FAULT and
CMD_FAILED events, the safe stop, the checkpoint, exit 3. A second signal ends the
process at once with the signal's default action; the crash-safe state then resumes the
sol as after a power loss.

Handlers can only be installed from the main thread; elsewhere (a worker thread) this is
a no-op and the signals keep their previous meaning.
"""

from __future__ import annotations

import os
import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from types import FrameType
from typing import Any

SIGNALS = (signal.SIGTERM, signal.SIGINT)


@contextmanager
def termination_requests(executive: Any) -> Iterator[None]:
    """Route SIGTERM and SIGINT to ``executive.termination`` for the duration of the block."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {s: signal.getsignal(s) for s in SIGNALS}

    def request(signum: int, _frame: FrameType | None) -> None:
        name = signal.Signals(signum).name
        if executive.termination is None:
            executive.termination = name  # no I/O here: the executive reports it
            return
        for s in SIGNALS:  # the second request: the default action, at once
            signal.signal(s, signal.SIG_DFL)
        os.kill(os.getpid(), signum)

    for s in SIGNALS:
        signal.signal(s, request)
    try:
        yield
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
