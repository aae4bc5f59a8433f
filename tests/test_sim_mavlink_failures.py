"""Motor failures as a MAVLink client sees them on the built-in vehicle, in lockstep: ESC telemetry
(ESC_STATUS, ESC_INFO) at PX4's rates, each failure kind in it, PX4's verdict on a failure it was
not told of (STATUSTEXT, EVENT, SYS_STATUS, HEARTBEAT, the failsafe), the events protocol, the
vehicle without ESC telemetry. ESC telemetry and events are not in pymavlink's dialect: the client
gets them as unknown messages and unpacks them with sim.mavlink.extra_messages. ~25 s.
"""

from __future__ import annotations

import itertools
import re

import pytest
from pymavlink.dialects.v20 import common as mavlink
from support_vehicle import LockstepClient, mavlink_client, say_hello, start_vehicle

from sim.autopilot import events
from sim.autopilot.modes import FlightMode
from sim.mavlink import extra_messages
from sim.mavlink.extra_messages import decode_frame, pack_frame

MOTOR_OUTPUTS = mavlink.MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS
HOVER_M = 3.0
FAILURE_LINE = re.compile(
    r"^sim: motor (\d) (.+) \(kind (\w+)\) at t=(\d+\.\d{3}) s, (\d+\.\d{3}) s after arming$", re.M
)


class Client(LockstepClient):
    """A lockstep client that also keeps, with the vehicle time of the latest sample, every
    STATUSTEXT, HEARTBEAT and SYS_STATUS and every message of sim.mavlink.extra_messages."""

    def __init__(self, conn, sysid: int) -> None:
        super().__init__(conn, sysid)
        self.log: list[tuple[int, str, object]] = []  # (sample time ms, kind, message or field values)

    def now_ms(self) -> int:
        return self.samples[-1][0] if self.samples else 0

    def _track(self, msg) -> None:
        super()._track(msg)
        kind = msg.get_type()
        if kind.startswith("UNKNOWN_"):
            received = decode_frame(self.conn.mav, bytes(msg.data))
            if received is not None:
                self.log.append((self.now_ms(), received.spec.name, received.values))
        elif kind in ("STATUSTEXT", "SYS_STATUS") or (kind == "HEARTBEAT" and msg.get_srcComponent() == 1):
            self.log.append((self.now_ms(), kind, msg))

    def of(self, kind: str, after_ms: int = -1) -> list:
        return [item for t, k, item in self.log if k == kind and t >= after_ms]

    def hover_until(self, time_ms: int) -> None:
        """Answer samples with the hover position setpoint up to vehicle time ``time_ms``."""
        while self.now_ms() < time_ms:
            self.position_setpoint(self.now_ms(), (0.0, 0.0, -HOVER_M))
            self.next_sample()


def flight(*vehicle_args: str, hover_until_ms: int, speed: str = "max") -> tuple[Client, str]:
    """A flight (lockstep unless ``speed`` says otherwise): take off in OFFBOARD to 3 m, hover
    until vehicle time ``hover_until_ms``; returns the client (with all it saw) and the vehicle's stderr."""
    with start_vehicle("--no-noise", *vehicle_args, speed=speed) as vehicle:
        conn = mavlink_client(vehicle.offboard_port)
        say_hello(conn, vehicle.offboard_local_port)
        client = Client(conn, vehicle.sysid)
        client.next_sample()  # the t = 0 sample: from now on the client's socket answers the vehicle
        client.take_off_in_offboard(HOVER_M)
        client.hover_until(hover_until_ms)
        conn.close()
    return client, vehicle.stderr_text


def test_esc_telemetry_streams_at_px4s_rates_in_motor_order():
    with start_vehicle("--no-noise") as vehicle:
        gcs = mavlink_client(vehicle.gcs_port)
        conn = mavlink_client(vehicle.offboard_port)
        say_hello(conn, vehicle.offboard_local_port)
        client = Client(conn, vehicle.sysid)
        client.next_sample()  # the t = 0 sample: from now on the client's socket answers the vehicle
        client.take_off_in_offboard(HOVER_M)
        start_ms = client.now_ms()
        client.hover_until(start_ms + 3000)
        gcs_esc = []
        while (msg := gcs.recv_msg()) is not None:
            if msg.get_type().startswith("UNKNOWN_") and (received := decode_frame(gcs.mav, bytes(msg.data))):
                gcs_esc.append(received.values | {"name": received.spec.name})
        conn.close()
        gcs.close()
    status = list(client.of("ESC_STATUS", start_ms))
    # 10 Hz on the offboard link, as PX4's onboard mode, one message per four ESCs: 1-4 and 5-6.
    first = [v for v in status if v["index"] == 0]
    assert [b["time_usec"] - a["time_usec"] for a, b in itertools.pairwise(first)] == [100_000] * (len(first) - 1)
    assert len(first) in (29, 30, 31) and len([v for v in status if v["index"] == 4]) == len(first)
    second = status[-1] if status[-1]["index"] == 4 else status[-2]
    assert second["rpm"][2:] == [0, 0] and second["current"][2:] == [0.0, 0.0]  # no motors 7-8
    hover = status[-1] if status[-1]["index"] == 0 else status[-2]
    assert all(6000 < rpm < 7200 for rpm in hover["rpm"]) and all(2.5 < a < 4.5 for a in hover["current"])
    assert all(15.5 < v < 16.9 for v in hover["voltage"])
    info = list(client.of("ESC_INFO", start_ms))
    assert len(info) == len(status)
    batch1, batch2 = info[-2:] if info[-2]["index"] == 0 else info[-3:-1]
    assert (batch1["count"], batch1["connection_type"], batch1["info"], batch2["info"]) == (6, 5, 0b1111, 0b11)
    assert batch1["failure_flags"] == [0] * 4 and batch1["error_count"] == [0] * 4
    assert all(2500 <= c < 4000 for c in batch1["temperature"]) and batch2["temperature"][2:] == [0, 0]
    # 1 Hz on the ground-station link (PX4's normal mode).
    gcs_first = [v for v in gcs_esc if v["name"] == "ESC_STATUS" and v["index"] == 0]
    assert [b["time_usec"] - a["time_usec"] for a, b in itertools.pairwise(gcs_first)] == [1_000_000] * (
        len(gcs_first) - 1
    )
    assert len(gcs_first) >= 3


def test_a_vehicle_with_pwm_escs_streams_no_esc_telemetry():
    client, _ = flight("--no-esc-telemetry", hover_until_ms=5000)
    assert client.of("ESC_STATUS") == [] and client.of("ESC_INFO") == []
    sys_status = client.of("SYS_STATUS")[-1]
    # PX4 without esc_status: the motors/ESCs component is not present, and nothing is wrong with it.
    assert not sys_status.onboard_control_sensors_present & MOTOR_OUTPUTS
    assert not sys_status.onboard_control_sensors_enabled & MOTOR_OUTPUTS
    assert sys_status.onboard_control_sensors_health & MOTOR_OUTPUTS


def failure_time_ms(stderr: str) -> int:
    (match,) = FAILURE_LINE.finditer(stderr)
    return round(float(match[4]) * 1000)


def test_an_unannounced_stop_is_detected_reported_and_the_failsafe_holds():
    client, stderr = flight(
        "--param", "FD_ACT_EN=1", "--param", "COM_ACT_FAIL_ACT=1",
        "--failure", "motor=1,kind=stop,after_arm_s=4",
        hover_until_ms=9000,
    )  # fmt: skip
    failed_ms = failure_time_ms(stderr)
    # Before the detector's verdict the vehicle says nothing; the ESC shows it at once.
    texts = [(m.severity, m.text) for m in client.of("STATUSTEXT", failed_ms)]
    assert texts[:2] == [
        (mavlink.MAV_SEVERITY_CRITICAL, "Preflight Fail: Motor failure detected"),
        (mavlink.MAV_SEVERITY_CRITICAL, "Failsafe activated\t"),
    ]
    esc = [v for v in client.of("ESC_STATUS", failed_ms + 20) if v["index"] == 0]
    assert esc and all(v["rpm"][0] == 0 and v["current"][0] == 0.0 for v in esc)
    assert all(v["rpm"][1] > 7000 for v in esc[5:])  # its coaxial partner carries the load
    emitted = client.of("EVENT", failed_ms)
    motor = next(v for v in emitted if v["id"] == events.MOTOR_FAILURE)
    assert motor["log_levels"] == 0x22 and bytes(motor["arguments"][:5]) == bytes.fromhex("ffffffff08")
    # FD_ACT_MOT_TOUT = 1000 ms of undercurrent on 50 Hz ESC samples.
    assert failed_ms + 1000 <= motor["event_time_boot_ms"] <= failed_ms + 1040
    ids = [v["id"] for v in emitted]
    assert ids[:4] == [events.ARMING_CHECK_SUMMARY, events.MOTOR_FAILURE, events.HEALTH_SUMMARY, events.FAILSAFE]
    assert [v["sequence"] for v in emitted] == sorted(v["sequence"] for v in emitted)
    hold = client.of("HEARTBEAT", motor["event_time_boot_ms"] + 100)[-1]
    assert hold.custom_mode == FlightMode.AUTO_LOITER.custom_mode and hold.system_status == mavlink.MAV_STATE_CRITICAL
    sys_status = client.of("SYS_STATUS", motor["event_time_boot_ms"] + 300)[-1]
    assert sys_status.onboard_control_sensors_present & MOTOR_OUTPUTS
    assert sys_status.onboard_control_sensors_enabled & MOTOR_OUTPUTS
    assert not sys_status.onboard_control_sensors_health & MOTOR_OUTPUTS
    assert not sys_status.onboard_control_sensors_health & mavlink.MAV_SYS_STATUS_PREARM_CHECK
    before = client.of("SYS_STATUS", failed_ms - 500)[0]
    assert before.onboard_control_sensors_health & MOTOR_OUTPUTS


def test_with_the_default_warn_action_the_vehicle_stays_in_offboard():
    client, stderr = flight(
        "--param", "FD_ACT_EN=1", "--failure", "motor=4,kind=prop,after_arm_s=3", hover_until_ms=7000
    )  # fmt: skip
    failed_ms = failure_time_ms(stderr)
    emitted = client.of("EVENT", failed_ms)
    warn = next(v for v in emitted if v["id"] == events.FAILSAFE_WARN)
    assert warn["log_levels"] == 0x44
    assert not any(m.text.startswith("Failsafe") for m in client.of("STATUSTEXT", failed_ms))
    last = client.of("HEARTBEAT")[-1]
    assert last.custom_mode == FlightMode.OFFBOARD.custom_mode and last.system_status == mavlink.MAV_STATE_ACTIVE


@pytest.mark.parametrize("kind", ["stop", "prop", "esc"])
def test_each_failure_kind_in_the_esc_telemetry(kind):
    client, stderr = flight("--failure", f"motor=1,kind={kind},after_arm_s=3", hover_until_ms=6000)
    (match,) = FAILURE_LINE.finditer(stderr)
    assert (match[1], match[3], match[5]) == ("1", kind, "3.000")
    failed_ms = failure_time_ms(stderr)
    before = [v for v in client.of("ESC_STATUS") if v["index"] == 0 and v["time_usec"] < failed_ms * 1000][-1]
    after = [v for v in client.of("ESC_STATUS", failed_ms + 1000) if v["index"] == 0]
    info = [v for v in client.of("ESC_INFO", failed_ms + 1000) if v["index"] == 0]
    rpm, current = after[-1]["rpm"][0], after[-1]["current"][0]
    if kind == "stop":
        assert (rpm, current) == (0, 0.0) and info[-1]["info"] == 0b1111
    elif kind == "prop":
        # No load: faster than with the propeller at the same command, on the no-load current.
        assert rpm > 1.05 * before["rpm"][0] and 0.0 < current < 0.7 and info[-1]["info"] == 0b1111
    else:
        # The ESC is gone: its slot is zero (PX4 zeroes a report older than 100 ms), it is offline.
        assert (rpm, current, after[-1]["voltage"][0]) == (0, 0.0, 0.0) and info[-1]["info"] == 0b1110
        assert "ESC1 offline. Land now!\t" in [m.text for m in client.of("STATUSTEXT", failed_ms)]
    assert after[-1]["rpm"][1] > before["rpm"][1]  # the partner works harder in every case


def test_the_events_protocol_answers_requests_and_announces_its_sequence():
    with start_vehicle("--no-noise") as vehicle:
        conn = mavlink_client(vehicle.offboard_port)
        say_hello(conn, vehicle.offboard_local_port)
        client = Client(conn, vehicle.sysid)
        client.next_sample()  # the t = 0 sample: from now on the client's socket answers the vehicle
        client.take_off_in_offboard(HOVER_M)  # the health reports at 2 s and at arming
        client.hover_until(client.now_ms() + 3100)
        emitted = client.of("EVENT")
        first, last = emitted[0]["sequence"], emitted[-1]["sequence"]
        assert first == 65526
        request = {
            "target_system": vehicle.sysid,
            "target_component": 1,
            "first_sequence": first,
            "last_sequence": (last + 1) & 0xFFFF,
        }
        conn.write(pack_frame(conn.mav, extra_messages.REQUEST_EVENT, request))
        conn.mav.seq = (conn.mav.seq + 1) & 0xFF
        client.hover_until(client.now_ms() + 200)
        conn.close()
    again = client.of("EVENT")[len(emitted) :]
    assert again == emitted  # every event still held, sent again as it was
    (error,) = client.of("RESPONSE_EVENT_ERROR")
    assert (error["sequence"], error["sequence_oldest_available"], error["reason"]) == ((last + 1) & 0xFFFF, first, 0)
    assert (error["target_system"], error["target_component"]) == (245, 190)
    current = client.of("CURRENT_EVENT_SEQUENCE")
    times = [t for t, k, _ in client.log if k == "CURRENT_EVENT_SEQUENCE"]
    # Every 3 s of vehicle time (each stamped here with the latest 50 Hz sample before it).
    assert all(abs(b - a - 3000) <= 20 for a, b in itertools.pairwise(times))
    assert len(times) >= 2 and current[-1] == {"sequence": last, "flags": 0}


def test_the_unannounced_failure_happens_on_the_vehicles_clock_at_real_time_too():
    client, stderr = flight("--failure", "motor=2,kind=stop,after_arm_s=1.5", hover_until_ms=4500, speed="1")
    (match,) = FAILURE_LINE.finditer(stderr)
    assert (match[1], match[2], match[5]) == ("2", "stopped", "1.500")
    failed_ms = failure_time_ms(stderr)
    esc = [v for v in client.of("ESC_STATUS", failed_ms + 100) if v["index"] == 0]
    assert esc and all(v["rpm"][1] == 0 and v["current"][1] == 0.0 for v in esc)
    before = [v for v in client.of("ESC_STATUS") if v["index"] == 0 and v["time_usec"] < failed_ms * 1000]
    assert before and before[-1]["rpm"][1] > 5000
