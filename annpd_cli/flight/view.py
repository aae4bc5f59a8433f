"""The live view of a flight: a rich panel on a terminal, plain lines otherwise.

Both are called once per control step with a :class:`~annpd_cli.flight.snapshot.FlightSnapshot`
and redraw at most a few times per wall second, so they cost nothing measurable at lockstep speed.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from types import TracebackType

from rich.console import Console
from rich.live import Live
from rich.progress_bar import ProgressBar
from rich.table import Table

from ..state import Vector3
from .snapshot import FlightSnapshot

FlightView = Callable[[FlightSnapshot], None]
"""What the flight loop calls once per control step: ``view(snapshot)``."""

REDRAW_PERIOD_S = 0.2
PLAIN_PERIOD_MISSION_S = 5.0


def _fmt3(values: Vector3 | None, fmt: str = "{:+7.2f}") -> str:
    return " ".join(fmt.format(v) for v in values) if values is not None else "-"


class LiveView:
    """A rich panel: phase, a progress bar over mission time, error, u_ANN and α per axis, the
    motors annpd stopped, the latest failure detected and the response to it."""

    def __init__(self, console: Console, title: str) -> None:
        self.console = console
        self.title = title
        self.live = Live(console=console, refresh_per_second=8, transient=False)
        self._next_draw_s = 0.0

    def __enter__(self) -> LiveView:
        self.live.__enter__()
        return self

    def __exit__(
        self, exc_type: type[BaseException] | None, exc: BaseException | None, traceback: TracebackType | None
    ) -> None:
        self.live.__exit__(exc_type, exc, traceback)

    def __call__(self, snapshot: FlightSnapshot) -> None:
        now = time.monotonic()
        if now < self._next_draw_s:
            return
        self._next_draw_s = now + REDRAW_PERIOD_S
        s = snapshot
        table = Table.grid(padding=(0, 2))
        table.add_column(style="bold")
        table.add_column()
        if s.started:
            table.add_row("phase", f"{s.phase}/{s.phase_count} {s.phase_type}")
            bar = ProgressBar(total=max(s.duration_s, 1e-3), completed=min(max(s.t_s, 0.0), s.duration_s), width=40)
            table.add_row("mission", bar)
            table.add_row("t", f"{s.t_s:6.1f} s of {s.duration_s:.1f} s")
        else:
            table.add_row("phase", "preflight")
        table.add_row("error", f"{s.error_m:6.2f} m")
        if s.u_ann is not None:
            table.add_row("u_ANN x y z", _fmt3(s.u_ann))
            table.add_row("alpha x y z", _fmt3(s.alpha, "{:7.3f}"))
        table.add_row("mode", f"{s.mode} {'armed' if s.armed else 'disarmed'}")
        table.add_row("failed motors", ", ".join(str(m) for m in s.failed_motors) or "none")
        if s.failure is not None:
            table.add_row("failure", s.failure)
        self.live.update(table, refresh=False)


class PlainView:
    """One line per phase change or event, and one every 5 s of mission time."""

    def __init__(self, say: Callable[[str], None]) -> None:
        self.say = say
        self._phase: int | None = None
        self._next_t_s = 0.0

    def __call__(self, snapshot: FlightSnapshot) -> None:
        s = snapshot
        if not s.started:
            return
        line = None
        if s.phase != self._phase:
            self._phase = s.phase
            line = f"phase {s.phase}/{s.phase_count} {s.phase_type}"
        for token in s.events:
            line = f"{token} at t = {s.t_s:.2f} s" if line is None else f"{line}; {token}"
        if line is None and s.t_s >= self._next_t_s:
            line = f"error {s.error_m:.2f} m"
        if line is not None:
            self._next_t_s = s.t_s + PLAIN_PERIOD_MISSION_S
            self.say(f"t = {s.t_s:6.2f} s  {line}")
