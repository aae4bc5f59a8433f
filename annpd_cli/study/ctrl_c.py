"""Ctrl-C in a study's loop: a flag the loop reads between flights, not a KeyboardInterrupt.

A KeyboardInterrupt is raised wherever the main thread happens to be. In a study's loop that can
be just after a flight ended and before its result is kept: the flight's result taken from the
engine but not yet in the table, or its row in the table's memory but not yet in results.csv (the
interruption's message then counts a flight the file does not have). And it can come late: the
kernel may hand a process's SIGINT to any of its threads, and when that is a flight's waiting
thread, Python's handler runs only once the main thread wakes, which a wait without a time-out
does when a flight ends (so Ctrl-C went unheeded for the rest of the flight).

While :class:`CtrlC` is entered, SIGINT only sets :attr:`CtrlC.pressed`; the loop waits for
flights at most ``POLL_S`` at a time (the main thread then runs the handler, whichever thread took
the signal), keeps what came back, and stops at the next check. A SIGINT that was ignored when
annpd started (a background job of a shell without job control) stays ignored.
"""

from __future__ import annotations

import signal
import threading
from types import FrameType, TracebackType

POLL_S = 0.1
"""How long a study's loop waits for flights before it looks at the flag again (s)."""


class CtrlC:
    """Within ``with CtrlC() as ctrl_c:``, SIGINT sets ``ctrl_c.pressed`` instead of raising.

    Read ``pressed`` once more after the block: a SIGINT that came during the block's last check
    is then not lost. Outside the main thread, or when SIGINT has another handler than Python's
    default (ignored, say), nothing changes.
    """

    def __init__(self) -> None:
        self.pressed = False
        self._installed = False

    def __enter__(self) -> CtrlC:
        if threading.current_thread() is threading.main_thread() and (
            signal.getsignal(signal.SIGINT) is signal.default_int_handler
        ):
            signal.signal(signal.SIGINT, self._press)
            self._installed = True
        return self

    def __exit__(
        self, kind: type[BaseException] | None, value: BaseException | None, traceback: TracebackType | None
    ) -> None:
        if self._installed:
            signal.signal(signal.SIGINT, signal.default_int_handler)
            self._installed = False

    def _press(self, signum: int, frame: FrameType | None) -> None:
        self.pressed = True
