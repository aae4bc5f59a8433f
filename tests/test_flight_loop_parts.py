"""The flight loop's parts on their own, without a link: the control step, the event scheduler,
the status reader, the log row and the view's snapshot.

What would go to the vehicle is recorded by small stand-ins for the link's setpoint stream and
command sender (the interfaces the parts take); the controllers are real ones, or a plug-in that
records its calls.
"""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from pymavlink.dialects.v20 import common as mavlink

from annpd_cli.control import Setpoint, make_controller
from annpd_cli.flight.control_step import SPOOL_DOWN_S, ControlStep
from annpd_cli.flight.events import EventScheduler
from annpd_cli.flight.landing import LandingMonitor
from annpd_cli.flight.snapshot import FlightSnapshot
from annpd_cli.flight.status_reader import StatusReader
from annpd_cli.flight.view import LiveView, PlainView
from annpd_cli.flightlog.columns import FLIGHT_CSV_COLUMNS, flight_row, format_row
from annpd_cli.link import VehicleStatus
from annpd_cli.mission import Geofence, MotorEvent
from annpd_cli.state import Estimate, Reference

HERE = Estimate(10.0, (1.0, 2.0, -3.0), (0.1, 0.0, -0.2))


class RecordingSetpoints:
    """Stands where the link's setpoint stream is: keeps what was sent."""

    def __init__(self) -> None:
        self.sent: list[tuple] = []

    def send_attitude(self, time_boot_ms, q_wxyz, thrust) -> None:
        self.sent.append(("attitude", time_boot_ms, q_wxyz, thrust))

    def send_position(self, time_boot_ms, position_ned_m, velocity_ned_mps, yaw_rad) -> None:
        self.sent.append(("position", time_boot_ms, position_ned_m, velocity_ned_mps, yaw_rad))


class RecordingCommands:
    """Stands where the link's command sender is: keeps what was sent."""

    def __init__(self) -> None:
        self.sent: list[tuple] = []

    def send(self, command, *params, before_next_setpoint=False):
        self.sent.append((command, params, before_next_setpoint))


class PlugInController:
    """A controller as a plug-in sees the interface: counts resets, answers a fixed setpoint."""

    def __init__(self, setpoint: Setpoint) -> None:
        self.setpoint = setpoint
        self.resets = 0
        self.calls: list[float] = []

    def reset(self) -> None:
        self.resets += 1

    def update(self, t_s, reference, estimate) -> Setpoint:
        self.calls.append(t_s)
        return self.setpoint


def _landing(ground_contact_t_s: float | None = None, touched_down: bool = False) -> LandingMonitor:
    landing = LandingMonitor(Geofence(), 0.7, 0.02, 20.0, 60.0)
    if ground_contact_t_s is not None:
        landing.ground_contact, landing.ground_contact_t_s = True, ground_contact_t_s
    landing.touched_down = touched_down
    return landing


def test_the_control_step_resets_the_controller_once_and_sends_what_it_gives():
    sent = RecordingSetpoints()
    step = ControlStep(sent, "attitude")
    controller = PlugInController(Setpoint("attitude", attitude_q_wxyz=(1.0, 0.0, 0.0, 0.0), thrust=0.4))
    step.start(controller, 0.4)
    setpoint = step.update(HERE.t_s, Reference((0.0, 0.0, -3.0)), HERE)
    step.stop()
    step.send(10_000, setpoint, HERE)
    assert controller.resets == 1 and controller.calls == [10.0]
    assert sent.sent == [("attitude", 10_000, (1.0, 0.0, 0.0, 0.0), 0.4)]


def test_a_position_setpoint_without_a_position_holds_where_the_vehicle_is():
    sent = RecordingSetpoints()
    step = ControlStep(sent, "position")
    step.send(5, Setpoint("position", velocity_ned_mps=(0.0, 0.0, 0.0), yaw_rad=0.5), HERE)
    assert sent.sent == [("position", 5, HERE.position_ned_m, (0.0, 0.0, 0.0), 0.5)]


def test_idle_setpoints_before_the_mission_and_the_spool_down_after_ground_contact():
    sent = RecordingSetpoints()
    step = ControlStep(sent, "attitude")
    yaw = math.pi / 2
    step.send_idle(1, -math.inf, HERE, Reference(HERE.position_ned_m, yaw_rad=yaw), _landing())
    _, _, q, thrust = sent.sent[-1]
    assert thrust == 0.0 and q == pytest.approx((math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)))
    step.send(2, Setpoint("attitude", attitude_q_wxyz=(1.0, 0.0, 0.0, 0.0), thrust=0.6), HERE)
    contact_s = 30.0
    for t_s, expected in ((contact_s, 0.6), (contact_s + SPOOL_DOWN_S / 2, 0.3), (contact_s + 2 * SPOOL_DOWN_S, 0.0)):
        step.send_idle(3, t_s, HERE, Reference((0.0, 0.0, 0.0)), _landing(contact_s))
        assert sent.sent[-1][3] == pytest.approx(expected)
    step.send_idle(4, contact_s + 0.1, HERE, Reference((0.0, 0.0, 0.0)), _landing(contact_s, touched_down=True))
    assert sent.sent[-1][3] == 0.0


def test_pid_fcu_idles_on_the_reference_and_holds_where_it_is_after_touchdown():
    sent = RecordingSetpoints()
    step = ControlStep(sent, "position")
    reference = Reference((0.0, 0.0, 0.5), yaw_rad=0.2)
    step.send_idle(1, 40.0, HERE, reference, _landing())  # handed over to AUTO.LAND
    step.send_idle(2, 41.0, HERE, reference, _landing(touched_down=True))
    assert sent.sent == [
        ("position", 1, reference.position_ned_m, None, 0.2),
        ("position", 2, HERE.position_ned_m, None, 0.2),
    ]


def test_a_real_controller_behind_the_control_step():
    sent = RecordingSetpoints()
    step = ControlStep(sent, "attitude")
    step.start(make_controller("annpd", hover_thrust=0.3, seed=1), 0.3)
    setpoint = step.update(0.0, Reference((0.0, 0.0, -1.0)), Estimate(0.0, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)))
    step.stop()
    step.send(0, setpoint, HERE)
    assert setpoint.kind == "attitude" and setpoint.fault is None and len(sent.sent) == 1


def test_motor_events_go_out_before_the_setpoint_of_the_first_sample_due():
    commands = RecordingCommands()
    failed: set[int] = set()
    events = EventScheduler(commands, failed)
    events.schedule([MotorEvent(2, False, 1.0), MotorEvent(2, True, 3.0), MotorEvent(5, False, 3.0)])
    tokens: list[str] = []
    events.fire_due(0.98, tokens)
    assert commands.sent == [] and tokens == []
    events.fire_due(1.0, tokens)
    off = (mavlink.FAILURE_UNIT_SYSTEM_MOTOR, mavlink.FAILURE_TYPE_OFF, 2)
    assert commands.sent == [(mavlink.MAV_CMD_INJECT_FAILURE, off, True)]
    assert tokens == ["motor_failure:2"] and failed == {2}
    events.fire_due(3.5, tokens)  # both at 3.0, in order
    assert [params for _, params, _ in commands.sent[1:]] == [
        (mavlink.FAILURE_UNIT_SYSTEM_MOTOR, mavlink.FAILURE_TYPE_OK, 2),
        (mavlink.FAILURE_UNIT_SYSTEM_MOTOR, mavlink.FAILURE_TYPE_OFF, 5),
    ]
    assert tokens == ["motor_failure:2", "motor_restore:2", "motor_failure:5"] and failed == {5}
    events.fire_due(100.0, tokens)
    assert len(commands.sent) == 3


def test_the_status_reader_says_what_the_land_detector_says():
    status = VehicleStatus()
    reader = StatusReader(status)
    assert not reader.on_ground and reader.landed_state_name == "UNDEFINED"
    status.landed_state = mavlink.MAV_LANDED_STATE_ON_GROUND
    assert reader.on_ground and reader.landed_state_name == "ON_GROUND"


def _columns(row: list[object]) -> dict[str, object]:
    assert len(row) == len(FLIGHT_CSV_COLUMNS)
    return dict(zip(FLIGHT_CSV_COLUMNS, row, strict=True))


def test_a_row_holds_each_value_in_its_column():
    reference = Reference((1.5, 2.0, -3.0), (1.0, 0.0, 0.0))
    setpoint = Setpoint(
        "attitude",
        attitude_q_wxyz=(1.0, 0.0, 0.0, 0.0),
        thrust=0.45,
        u_pd=(0.1, 0.2, 0.3),
        hover_thrust=0.3,
        hover_thrust_var=1e-4,
        fault="estimate.position_ned_m",
    )
    row = _columns(
        flight_row(10_000, 2.5, 2, "hover", "OFFBOARD", True, "IN_AIR", reference, HERE, setpoint, {3, 1}, ["a", "b"])
    )
    assert (row["time_boot_ms"], row["t_s"], row["phase"], row["phase_type"]) == (10_000, 2.5, 2, "hover")
    assert (row["mode"], row["armed"], row["landed_state"]) == ("OFFBOARD", 1, "IN_AIR")
    assert (row["ref_x_m"], row["ref_vx_mps"], row["est_z_m"], row["est_vz_mps"]) == (1.5, 1.0, -3.0, -0.2)
    assert (row["err_x_m"], row["err_y_m"], row["err_z_m"]) == (0.5, 0.0, 0.0)
    assert (row["u_pd_z"], row["u_ann_x"], row["sp_qw"], row["sp_thrust"]) == (0.3, None, 1.0, 0.45)
    assert (row["sp_x_m"], row["hover_thrust_est"], row["hover_thrust_var"]) == (None, 0.3, 1e-4)
    assert (row["failed_motors"], row["event"], row["fault"]) == ("1;3", "a;b", "estimate.position_ned_m")
    format_row(list(row.values()))  # the writer takes it


def test_a_row_without_a_setpoint_leaves_the_controller_columns_empty():
    row = _columns(
        flight_row(0, None, 0, "preflight", "POSCTL", False, "ON_GROUND", Reference((0, 0, 0)), HERE, None, set(), [])
    )
    first, last = FLIGHT_CSV_COLUMNS.index("u_pd_x"), FLIGHT_CSV_COLUMNS.index("hover_thrust_var")
    assert all(row[name] is None for name in FLIGHT_CSV_COLUMNS[first : last + 1])
    assert (row["t_s"], row["armed"], row["failed_motors"], row["event"], row["fault"]) == (None, 0, "", "", "")


def _snapshot(**changes) -> FlightSnapshot:
    values = {
        "started": True,
        "t_s": 1.0,
        "phase": 1,
        "phase_count": 3,
        "phase_type": "takeoff",
        "duration_s": 20.0,
        "error_m": 0.25,
        "mode": "OFFBOARD",
        "armed": True,
        "failed_motors": (),
        "events": (),
    }
    return FlightSnapshot(**{**values, **changes})


def test_the_plain_view_says_phases_and_events_from_snapshots_alone():
    lines: list[str] = []
    view = PlainView(lines.append)
    view(_snapshot(started=False, t_s=-math.inf, phase=0, phase_type="preflight"))
    view(_snapshot(t_s=0.0))
    view(_snapshot(t_s=0.02))
    view(_snapshot(t_s=3.0, phase=2, phase_type="hover", events=("motor_failure:2",)))
    view(_snapshot(t_s=3.02, phase=2, phase_type="hover", events=("ground_contact", "touchdown")))
    view(_snapshot(t_s=8.1, phase=2, phase_type="hover", error_m=1.5))
    assert lines == [
        "t =   0.00 s  phase 1/3 takeoff",
        "t =   3.00 s  phase 2/3 hover; motor_failure:2",
        "t =   3.02 s  ground_contact at t = 3.02 s; touchdown",
        "t =   8.10 s  error 1.50 m",
    ]


def test_the_live_view_draws_a_snapshot(tmp_path: Path):
    from rich.console import Console

    out = (tmp_path / "panel.txt").open("w")
    console = Console(file=out, force_terminal=True, width=100)
    with LiveView(console, "short") as view:
        view(_snapshot(failed_motors=(2,), u_ann=(0.1, 0.2, 0.3), alpha=(1.0, 1.0, 1.0)))
    out.close()
    drawn = (tmp_path / "panel.txt").read_text()
    for text in ("1/3 takeoff", "0.25 m", "OFFBOARD armed", "failed motors", "+0.20"):
        assert text in drawn, drawn
