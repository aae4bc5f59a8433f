"""How one flight is run over the link: plain data that the flight task gives the flight loop."""

from __future__ import annotations

from dataclasses import dataclass, field

from .landing import FALLBACK_AFTER_S


@dataclass(frozen=True)
class FlightSettings:
    """How the flight loop runs one flight.

    Attributes:
        setpoint_kind: "attitude" or "position": what the controller sends, and so what the idle
            setpoints before the mission and after touchdown are.
        autopilot_params: the PX4 parameters the flight needs, {name: value} (the mission's
            ``[autopilot] params`` and any more).
        set_params: set those that differ on the vehicle (after ``go``); else only report them.
        quiet_streams: turn off the streams the loop does not read (the built-in vehicle).
        wait_for_go: hold the checklist after reading the vehicle's parameters until ``go`` (a
            real vehicle: checks and confirmation first).
        builtin: the vehicle is the built-in one (it stops a motor whatever CA_FAILURE_MODE says).
        fallback_after_s: mission seconds after the plan's end without touchdown before AUTO.LAND
            is commanded (``flight/landing.py``).
        overrun_s: abort margin after the fallback, in mission seconds.
        log_columns: the controller's own flight.csv columns, after the fixed ones.
    """

    setpoint_kind: str
    autopilot_params: dict[str, float] = field(default_factory=dict)
    set_params: bool = False
    quiet_streams: bool = False
    wait_for_go: bool = False
    builtin: bool = False
    fallback_after_s: float = FALLBACK_AFTER_S
    overrun_s: float = 60.0
    log_columns: tuple[str, ...] = ()
