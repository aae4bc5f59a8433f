"""The flight's checklist (annpd_cli/flight/checklist.py) step by step, without a link.

The checklist talks to the link's parts (commands, parameters, modes, the vehicle's status); a
small scripted vehicle stands behind stand-ins for them and answers between samples, as a
lockstepping vehicle answers before its next sample. What each sample sends and when the
mission may begin is what a lockstep flight's repeatability rests on.
"""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from pymavlink.dialects.v20 import common as mavlink
from support_files import write_mission

from annpd_cli.control import make_controller
from annpd_cli.flight.checklist import ARM_CONFIRM_S, PREFLIGHT_STREAM_S, UNREAD_STREAMS, Checklist, assess_vehicle
from annpd_cli.flight.errors import FlightAborted, VehicleMismatch
from annpd_cli.flight.settings import FlightSettings
from annpd_cli.link import PendingCommand, VehicleStatus
from annpd_cli.mission import VEHICLE_PARAMS, load_mission
from sim.autopilot.params import Parameters

RATE_HZ = 50
MISSION = f"""\
name = "short"

[settings]
rate_hz = {RATE_HZ}

[autopilot]
params = {{ MPC_XY_VEL_MAX = 10.0 }}

[[phase]]
type = "takeoff"
altitude_m = 2.0

[[phase]]
type = "land"
"""


class Commands:
    def __init__(self) -> None:
        self.sent: list[tuple[int, tuple[float, ...], bool]] = []
        self.pending: list[PendingCommand] = []

    def send(self, command, *params, before_next_setpoint=False) -> PendingCommand:
        self.sent.append((command, params, before_next_setpoint))
        pending = PendingCommand(command, tuple(float(p) for p in params))
        self.pending.append(pending)
        return pending


class Params:
    def __init__(self) -> None:
        self.values: dict[str, float | int] = {}
        self.types: dict[str, int] = {}
        self.errors: dict[str, int] = {}
        self.requested: list[str] = []
        self.set_sent: list[tuple[str, float, bool]] = []

    def request(self, name: str) -> None:
        self.requested.append(name)

    def send_set(self, name, value, before_next_setpoint=False) -> None:
        self.values.pop(name, None)
        self.set_sent.append((name, value, before_next_setpoint))


class Modes:
    def __init__(self, commands: Commands) -> None:
        self.commands = commands

    def send(self, name, before_next_setpoint=False) -> PendingCommand:
        return self.commands.send(mavlink.MAV_CMD_DO_SET_MODE, hash(name), before_next_setpoint=before_next_setpoint)


class Link:
    """What the checklist reads and sends through: the link's parts, with a vehicle's status."""

    def __init__(self) -> None:
        self.status = VehicleStatus(autopilot=mavlink.MAV_AUTOPILOT_PX4, mode="POSCTL")
        self.messages: dict[str, object] = {}
        self.commands = Commands()
        self.params = Params()
        self.modes = Modes(self.commands)


class ScriptedVehicle:
    """Answers between samples like the built-in vehicle: every command ACCEPTED (or as told),
    parameters from PX4's defaults, the mode and armed state shown by the next heartbeat."""

    def __init__(self, link: Link) -> None:
        self.link = link
        self.px4 = Parameters({"CA_ROTOR_COUNT": 6})
        self.refuse: dict[int, tuple[int, str]] = {}  # command -> (result, the text said)
        self.answered = 0

    def answer(self) -> None:
        link = self.link
        for pending in link.commands.pending[self.answered :]:
            result, text = self.refuse.get(pending.command, (mavlink.MAV_RESULT_ACCEPTED, ""))
            pending.result = result
            if text:
                link.status.status_texts.append((mavlink.MAV_SEVERITY_CRITICAL, text))
            if result == mavlink.MAV_RESULT_ACCEPTED and pending.command == mavlink.MAV_CMD_DO_SET_MODE:
                link.status.mode = "OFFBOARD"
            if result == mavlink.MAV_RESULT_ACCEPTED and pending.command == mavlink.MAV_CMD_COMPONENT_ARM_DISARM:
                link.status.armed = pending.params[0] == 1.0
        self.answered = len(link.commands.pending)
        params = link.params
        for name in params.requested + [name for name, _, _ in params.set_sent]:
            if name in self.px4.names():
                params.values[name] = self.px4.get(name)
                params.types[name] = mavlink.MAV_PARAM_TYPE_INT32 if self.px4.is_int(name) else 9
            else:
                params.errors[name] = 1
        for name, value, _ in params.set_sent:
            self.px4.set(name, value)
            params.values[name] = self.px4.get(name)
        params.requested.clear()
        params.set_sent.clear()


@pytest.fixture
def mission(tmp_path: Path):
    return load_mission(write_mission(tmp_path, MISSION, "short.toml"))


def _checklist(mission, **settings) -> tuple[Checklist, Link, ScriptedVehicle]:
    link = Link()
    defaults = {"setpoint_kind": "attitude", "autopilot_params": dict(mission.autopilot_params), "set_params": True}
    checklist = Checklist(
        link,  # the parts it uses, without a connection
        mission,
        FlightSettings(**{**defaults, **settings}),
        lambda vehicle: make_controller("annpd", hover_thrust=vehicle.hover_thrust, seed=1),
    )
    return checklist, link, ScriptedVehicle(link)


def _fly_checklist(checklist: Checklist, vehicle: ScriptedVehicle, limit: int = 1000) -> int:
    """Samples until the mission may begin; returns how many it took."""
    for sample in range(limit):
        if checklist.before_mission(sample / RATE_HZ):
            return sample
        vehicle.answer()
    raise AssertionError(f"not armed in OFFBOARD after {limit} samples")


def test_the_checklist_reads_sets_streams_switches_and_arms_in_order(mission):
    checklist, link, vehicle = _checklist(mission, quiet_streams=True)
    sample = _fly_checklist(checklist, vehicle)
    commands = [(command, params[:2]) for command, params, _ in link.commands.sent]
    interval = mavlink.MAV_CMD_SET_MESSAGE_INTERVAL
    assert commands[: 1 + len(UNREAD_STREAMS)] == [
        (interval, (mavlink.MAVLINK_MSG_ID_LOCAL_POSITION_NED, 1e6 / RATE_HZ)),
        *((interval, (stream, -1.0)) for stream in UNREAD_STREAMS),
    ]
    assert [command for command, _ in commands[1 + len(UNREAD_STREAMS) :]] == [
        mavlink.MAV_CMD_DO_SET_MODE,
        mavlink.MAV_CMD_COMPONENT_ARM_DISARM,
    ]
    assert all(before for _, _, before in link.commands.sent), "everything goes out before a setpoint"
    assert checklist.params_read and checklist.vehicle is not None and checklist.vehicle.motors == 6
    assert set(VEHICLE_PARAMS) <= set(checklist.vehicle_params)
    assert checklist.differences == [("MPC_XY_VEL_MAX", 10.0, 12.0)]
    assert checklist.changed_params == [("MPC_XY_VEL_MAX", 12.0)]
    assert checklist.controller is not None
    # One step per command, the parameters, their write, 1 s of setpoints, the mode, arming.
    assert sample >= math.ceil(PREFLIGHT_STREAM_S * RATE_HZ)
    assert not checklist.before_mission(sample / RATE_HZ)  # done once


def test_the_checklist_waits_for_go_after_reading_the_vehicle(mission):
    checklist, link, vehicle = _checklist(mission, wait_for_go=True)
    for sample in range(200):
        assert not checklist.before_mission(sample / RATE_HZ)
        vehicle.answer()
    assert checklist.params_read and checklist.controller is None and checklist.changed_params == []
    checklist.go()
    _fly_checklist(checklist, vehicle)
    assert link.status.armed and link.status.mode == "OFFBOARD"


def test_a_refusal_aborts_with_the_vehicles_words_and_ends_the_checklist(mission):
    checklist, link, vehicle = _checklist(mission)
    vehicle.refuse[mavlink.MAV_CMD_COMPONENT_ARM_DISARM] = (mavlink.MAV_RESULT_DENIED, "Arming denied: no GPS")
    with pytest.raises(FlightAborted, match=r"refused to arm: DENIED \(it said: 'Arming denied: no GPS'\)"):
        _fly_checklist(checklist, vehicle)
    sent = len(link.commands.sent)
    assert not any(checklist.before_mission(10.0 + k) for k in range(5)) and len(link.commands.sent) == sent


def test_arming_that_the_heartbeat_never_shows_aborts_and_disarms(mission):
    checklist, link, vehicle = _checklist(mission)
    vehicle.refuse[mavlink.MAV_CMD_COMPONENT_ARM_DISARM] = (mavlink.MAV_RESULT_ACCEPTED, "")
    original = vehicle.answer

    def accept_but_stay_disarmed() -> None:
        original()
        link.status.armed = False

    vehicle.answer = accept_but_stay_disarmed
    with pytest.raises(FlightAborted, match=f"{ARM_CONFIRM_S:g} s later its heartbeat shows it disarmed"):
        _fly_checklist(checklist, vehicle)
    command, params, before = link.commands.sent[-1]
    assert (command, params, before) == (mavlink.MAV_CMD_COMPONENT_ARM_DISARM, (0,), False)  # at once


def test_after_the_mission_it_disarms_and_ends_one_row_after_the_heartbeat_shows_it(mission):
    checklist, link, vehicle = _checklist(mission)
    _fly_checklist(checklist, vehicle)
    assert not checklist.after_mission(100.0)  # disarm sent, before the next setpoint
    assert link.commands.sent[-1] == (mavlink.MAV_CMD_COMPONENT_ARM_DISARM, (0,), True)
    vehicle.answer()
    assert not link.status.armed
    assert not checklist.after_mission(100.02)  # the row that shows it disarmed
    assert checklist.after_mission(100.04)  # then the last one
    assert not checklist.after_mission(100.06)


def test_the_vehicle_assessment_refuses_what_it_cannot_fly(mission):
    values = {name: float(Parameters().get(name)) for name in VEHICLE_PARAMS}
    settings = FlightSettings("attitude", autopilot_params={"MPC_XY_VEL_MAX": 10.0, "NOT_A_PARAM": 1.0})
    with pytest.raises(VehicleMismatch, match="the vehicle has no parameter NOT_A_PARAM"):
        assess_vehicle(mission, settings, values, {}, mavlink.MAV_TYPE_HEXAROTOR)
    found = assess_vehicle(mission, FlightSettings("attitude", {"MPC_XY_VEL_MAX": 10.0}), values, {}, None)
    assert found.differences == [("MPC_XY_VEL_MAX", 10.0, values["MPC_XY_VEL_MAX"])]
    assert found.vehicle.horizontal_speed_mps == values["MPC_XY_VEL_MAX"]  # not set: flown as the vehicle has it
    flown = assess_vehicle(
        mission, FlightSettings("attitude", {"MPC_XY_VEL_MAX": 10.0}, set_params=True), values, {}, None
    )
    assert flown.vehicle.horizontal_speed_mps == 10.0
