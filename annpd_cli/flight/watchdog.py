"""The control step's watchdog: a controller step that does not return is stopped, not waited for.

The flight loop runs on the main thread and calls the controller once per state sample
(``control_step.py``). A controller that never returns stops every setpoint with it, so the
vehicle's own offboard-loss failsafe takes over (PX4: COM_OF_LOSS_T after the last setpoint, 1 s
by default, then COM_OBL_RC_ACT), as it would for any client that stopped. What the watchdog adds
is that annpd does not stop with it: a thread looks at the step in progress every
:data:`POLL_S`, and once one has run :data:`HANG_AFTER_S` it signals the main thread
(:data:`SIGNAL`), whose handler raises :class:`StepHung` inside the step. The control step catches
it, sends nothing more, and the flight task reports the hang once the vehicle has left OFFBOARD.

The signal interrupts Python code and the sleeps and waits of the standard library; code stuck in
a C extension that never returns to the interpreter cannot be interrupted this way (the failsafe
still takes over; Ctrl-C or a kill then ends annpd). A controller that catches BaseException can
swallow it. Off the main thread (a test's worker) there is no handler: the watchdog is off.
"""

from __future__ import annotations

import signal
import threading
import time
from types import FrameType

HANG_AFTER_S = 2.0
"""Wall seconds a step may run before it counts as hung: by then PX4's offboard-loss failsafe
(COM_OF_LOSS_T, 1 s by default; lockstep falls back to real time after 0.5 s) has acted."""
POLL_S = 0.1
"""How often the watchdog looks at the step in progress, wall seconds."""
SIGNAL = signal.SIGUSR1
"""The signal that interrupts a hung step (the main thread's handler raises ``StepHung``)."""


class StepHung(BaseException):
    """Raised inside a controller step that has run ``HANG_AFTER_S``: a BaseException, as
    KeyboardInterrupt, so that a controller's ``except Exception`` does not swallow it."""


class Watchdog:
    """Watches one flight's controller steps (module docstring).

    The control step sets ``started_s`` (``time.perf_counter()``) as a step begins and ``-1.0``
    as it ends; :meth:`start` installs the handler and the thread, :meth:`stop` removes both.
    """

    def __init__(self, hang_after_s: float = HANG_AFTER_S) -> None:
        self.hang_after_s = hang_after_s
        self.started_s = -1.0
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._previous_handler: object = None

    def start(self) -> bool:
        """Watch from now on; False (and no watching) off the main thread."""
        main = threading.main_thread()
        if threading.current_thread() is not main or self._thread is not None:
            return False
        self._previous_handler = signal.signal(SIGNAL, self._on_signal)
        main_id = main.ident
        assert main_id is not None  # the main thread runs
        self._thread = threading.Thread(target=self._watch, args=(main_id,), name="annpd-step-watchdog", daemon=True)
        self._thread.start()
        return True

    def stop(self) -> None:
        """Stop watching: the thread ends, the previous handler is back; idempotent."""
        thread = self._thread
        if thread is None:
            return
        self._stop.set()
        thread.join()
        self._thread = None
        signal.signal(SIGNAL, self._previous_handler)  # type: ignore[arg-type]  # what signal() gave

    def _hung(self) -> bool:
        started = self.started_s
        return started >= 0.0 and time.perf_counter() - started > self.hang_after_s

    def _watch(self, main_id: int) -> None:
        while not self._stop.wait(POLL_S):
            if self._hung():
                signal.pthread_kill(main_id, SIGNAL)

    def _on_signal(self, signum: int, frame: FrameType | None) -> None:
        # On the main thread, between two bytecodes: the step is still the one that hung, or it
        # has just returned (then nothing happens).
        if self._hung():
            self.started_s = -1.0
            raise StepHung
