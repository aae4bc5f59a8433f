"""The flight's checklist before and after the mission, one step per state sample.

Before: LOCAL_POSITION_NED at the mission's rate (and, on the built-in vehicle, the streams the
loop never reads turned off), the vehicle's parameters read and what it allows found
(:func:`assess_vehicle`), then, once the flight may go, the mission's ``[autopilot] params`` set,
the controller built within the vehicle's limits, setpoints streamed for
:data:`PREFLIGHT_STREAM_S` of vehicle time, OFFBOARD, arm, and a heartbeat showing it armed in
OFFBOARD. After touchdown: disarm, and one more row once the heartbeat shows it disarmed.

Each stage is a generator that the flight loop advances once per state sample; each step waits
for the previous one's answer, which a lockstepping vehicle always sends before its next sample.
Everything the checklist sends goes out right before the setpoint of the sample that advanced it
(the link's outbox), so a lockstep flight is repeatable to the bit. Mode changes count once the
heartbeat shows them (:class:`~annpd_cli.link.ModeChange`, on vehicle time); arming likewise.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Generator
from dataclasses import dataclass

from pymavlink.dialects.v20 import common as mavlink

from ..control import PositionController
from ..link import Link, ModeChange, result_name
from ..mission import VEHICLE_PARAMS, Mission
from .errors import FlightAborted, VehicleMismatch
from .limits import VehicleLimits, mission_errors, mission_warnings, same_value
from .settings import FlightSettings

PREFLIGHT_STREAM_S = 1.0  # vehicle seconds of setpoints before asking for OFFBOARD (PX4 wants a stream)
PARAM_RETRY_SAMPLES = 25  # ask again for a parameter after this many samples without an answer
PARAM_TRIES = 4  # then give up: the vehicle does not have it (an older PX4 without PARAM_ERROR)
ARM_CONFIRM_S = 3.0  # vehicle seconds from the arming ACK to a heartbeat showing it (PX4: 1 Hz)
# Streams the loop never reads: turned off on the built-in vehicle, where they cost lockstep time on
# both ends (the ground-station link keeps them all).
UNREAD_STREAMS = (
    mavlink.MAVLINK_MSG_ID_ATTITUDE,
    mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT,
    mavlink.MAVLINK_MSG_ID_ODOMETRY,
)

Steps = Generator[None, None, None]
"""A checklist stage: one step per ``next()``, each state sample."""


@dataclass(frozen=True)
class VehicleAssessment:
    """What :func:`assess_vehicle` found: ``vehicle`` (the limits the flight flies with, the
    parameters it sets included), ``differences`` ((name, the flight's value, the vehicle's value)
    of each autopilot parameter that differs) and ``warnings`` (where the mission asks more)."""

    vehicle: VehicleLimits
    differences: list[tuple[str, float, float]]
    warnings: list[str]


def assess_vehicle(
    mission: Mission,
    settings: FlightSettings,
    values: dict[str, float],
    param_types: dict[str, int],
    heartbeat_type: int | None,
) -> VehicleAssessment:
    """The vehicle's parameters ``values`` (as read: PX4 types ``param_types``, MAV_TYPE
    ``heartbeat_type``) against ``mission`` flown with ``settings``.

    Raises:
        VehicleMismatch: the mission cannot fly on this vehicle (``limits.mission_errors``, or a
            parameter of ``settings.autopilot_params`` that it does not have).
    """
    wanted = settings.autopilot_params
    absent = {name for name in wanted if name not in values}
    read = VehicleLimits.from_params(values, heartbeat_type)
    errors = mission_errors(mission, read, values, param_types, absent)
    errors += [
        f"the vehicle has no parameter {name}"
        for name in sorted(absent - {name for name, _ in mission.autopilot_params})
    ]
    if errors:
        more = f" (and {len(errors) - 1} more)" if len(errors) > 1 else ""
        raise VehicleMismatch(errors[0] + more)
    differences = [(name, value, values[name]) for name, value in wanted.items() if not same_value(value, values[name])]
    flown = dict(values)
    if settings.set_params:
        flown.update((name, value) for name, value, _ in differences)
    vehicle = VehicleLimits.from_params(flown, heartbeat_type)
    warnings = mission_warnings(mission, vehicle, settings.setpoint_kind, settings.builtin)
    return VehicleAssessment(vehicle, differences, warnings)


class _Stage:
    """A checklist stage, advanced once per sample; it ends for good when it returns or raises."""

    def __init__(self, steps: Steps) -> None:
        self._steps: Steps | None = steps

    def advance(self) -> bool:
        """One step; True at the step where the stage returns (once), False before and after."""
        if self._steps is None:
            return False
        try:
            next(self._steps)
        except StopIteration:
            self._steps = None
            return True
        except BaseException:
            self._steps = None
            raise
        return False


class Checklist:
    """Before and after the mission over ``link``: :meth:`before_mission` and :meth:`after_mission`,
    one step per sample (module docstring).

    Args:
        link: the link; the checklist sends commands, parameters and mode changes on it.
        mission: the validated mission.
        settings: how the flight is run (which parameters, whether to set them, wait for ``go``).
        controller_factory: ``controller_factory(vehicle) -> controller``, called with the
            vehicle's :class:`~annpd_cli.flight.limits.VehicleLimits` once its parameters are read
            (and set): its result is ``controller``.

    What it found, once ``params_read``: ``vehicle``, ``vehicle_params`` (as read at connect, before
    anything was set), ``differences`` and ``warnings`` (:class:`VehicleAssessment`); and as it
    goes, ``changed_params`` ((name, the value before) of each parameter set, in order: what to
    restore).
    """

    def __init__(
        self,
        link: Link,
        mission: Mission,
        settings: FlightSettings,
        controller_factory: Callable[[VehicleLimits], PositionController],
    ) -> None:
        self.link = link
        self.mission = mission
        self.settings = settings
        self.controller_factory = controller_factory
        self.params_read = False
        self.vehicle: VehicleLimits | None = None
        self.vehicle_params: dict[str, float] = {}
        self.differences: list[tuple[str, float, float]] = []
        self.warnings: list[str] = []
        self.changed_params: list[tuple[str, float]] = []
        self.controller: PositionController | None = None
        self._go = not settings.wait_for_go
        self._now_s = -math.inf
        self._before = _Stage(self._before_mission())
        self._after: _Stage | None = None

    def go(self) -> None:
        """Let the checklist go on past the vehicle's parameters (at once unless ``wait_for_go``)."""
        self._go = True

    def before_mission(self, now_s: float) -> bool:
        """One step before the mission at vehicle time ``now_s`` (s); True at the sample where the
        vehicle is armed in OFFBOARD: the mission begins there.

        Raises:
            VehicleMismatch, FlightAborted: the flight cannot go on (nothing more is sent after).
        """
        self._now_s = now_s
        return self._before.advance()

    def after_mission(self, now_s: float) -> bool:
        """One step after touchdown at vehicle time ``now_s`` (s); True at the first sample after
        the heartbeat showed the vehicle disarmed (so that the log itself shows it): the last row.

        Raises:
            FlightAborted: the vehicle refused to disarm.
        """
        self._now_s = now_s
        if self._after is None:
            self._after = _Stage(self._after_mission())
        return self._after.advance()

    # ---------------------------------------------------------------- the stages
    def _before_mission(self) -> Steps:
        yield from self._command(
            mavlink.MAV_CMD_SET_MESSAGE_INTERVAL,
            mavlink.MAVLINK_MSG_ID_LOCAL_POSITION_NED,
            1e6 / self.mission.rate_hz,
            what="set the LOCAL_POSITION_NED rate",
        )
        if self.settings.quiet_streams:
            for message_id in UNREAD_STREAMS:
                yield from self._command(
                    mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, message_id, -1.0, what=f"turn off stream {message_id}"
                )
        yield from self._read_vehicle_params()
        while not self._go:
            yield
        if self.settings.set_params:
            for name, wanted, before in self.differences:
                yield from self._set_param(name, wanted, before)
        assert self.vehicle is not None  # read above
        self.controller = self.controller_factory(self.vehicle)
        for _ in range(math.ceil(PREFLIGHT_STREAM_S * self.mission.rate_hz)):
            yield
        yield from self._change_mode("OFFBOARD", "nothing was armed")
        yield from self._command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1, what="arm")
        yield from self._confirm_armed_in_offboard()

    def _after_mission(self) -> Steps:
        yield from self._command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0, what="disarm")
        while self.link.status.armed:
            yield
        yield  # one more row, so that the log itself shows the vehicle disarmed on the ground

    # ---------------------------------------------------------------- the steps
    def _command(self, command: int, *params: float, what: str) -> Steps:
        """A command, before the next setpoint; its refusal aborts the flight."""
        status = self.link.status
        texts_seen = len(status.status_texts)
        pending = self.link.commands.send(command, *params, before_next_setpoint=True)
        while not pending.done:
            yield
        assert pending.result is not None  # done
        if not pending.accepted:
            raise FlightAborted(
                f"the vehicle refused to {what}: {result_name(pending.result)}{status.said_since(texts_seen)}"
            )

    def _change_mode(self, mode: str, then: str) -> Steps:
        """Switch to ``mode``, confirmed by the heartbeat (``ModeChange``) on vehicle time; a
        refusal aborts the flight, its message ending in ``then`` (the state left behind)."""
        change = ModeChange(self.link, mode, self._now_s, before_next_setpoint=True)
        while not change.poll(self._now_s):
            yield
        if change.refusal is not None:
            raise FlightAborted(f"{change.refusal}: {then}")

    def _confirm_armed_in_offboard(self) -> Steps:
        """After the arming ACK: a heartbeat must show the vehicle armed, still in OFFBOARD."""
        link, since_s = self.link, self._now_s
        while not (link.status.armed and link.status.mode == "OFFBOARD"):
            if self._now_s - since_s > ARM_CONFIRM_S:
                state = "armed" if link.status.armed else "disarmed"
                link.commands.send(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0)  # on the ground: disarm, to be sure
                raise FlightAborted(
                    f"the vehicle accepted arming, but {ARM_CONFIRM_S:g} s later its heartbeat shows it {state} in "
                    f"{link.status.mode}, not armed in OFFBOARD"
                )
            yield

    def _read_vehicle_params(self) -> Steps:
        """Read ``VEHICLE_PARAMS`` and the flight's autopilot parameters (all requested at once,
        the missing ones again every ``PARAM_RETRY_SAMPLES`` samples, ``PARAM_TRIES`` times), then
        assess the vehicle (:func:`assess_vehicle`, which may raise :class:`VehicleMismatch`)."""
        params = self.link.params
        names = list(dict.fromkeys([*VEHICLE_PARAMS, *self.settings.autopilot_params]))
        missing = names
        for _ in range(PARAM_TRIES):
            for name in missing:
                params.request(name)
            for _ in range(PARAM_RETRY_SAMPLES):
                yield
                missing = [n for n in names if n not in params.values and n not in params.errors]
                if not missing:
                    break
            if not missing:
                break
        values = {name: float(params.values[name]) for name in names if name in params.values}
        self.vehicle_params = values
        heartbeat = self.link.messages.get("HEARTBEAT")
        found = assess_vehicle(
            self.mission, self.settings, values, params.types, heartbeat.type if heartbeat is not None else None
        )
        self.vehicle, self.differences, self.warnings = found.vehicle, found.differences, found.warnings
        self.params_read = True

    def _set_param(self, name: str, wanted: float, before: float) -> Steps:
        """PARAM_SET ``name`` = ``wanted`` and wait for the vehicle's PARAM_VALUE saying so."""
        params = self.link.params
        self.changed_params.append((name, before))  # restored even if the answer is lost
        for _ in range(PARAM_TRIES):
            params.send_set(name, wanted, before_next_setpoint=True)
            for _ in range(PARAM_RETRY_SAMPLES):
                yield
                if name in params.values:
                    break
            if name in params.values:
                break
        if name not in params.values:
            raise FlightAborted(f"the vehicle did not answer setting {name} to {wanted:g}: nothing was armed")
        if not same_value(float(params.values[name]), wanted):
            raise FlightAborted(
                f"the vehicle kept {name} at {params.values[name]:g}, not the flight's {wanted:g}: nothing was armed"
            )
