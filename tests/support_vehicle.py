"""Start the built-in vehicle (``python -m sim``) for a test, on free loopback ports.

Usage::

    from support_vehicle import start_vehicle

    with start_vehicle("--seed", "3", speed="max") as v:
        conn = mavutil.mavlink_connection(f"udpin:127.0.0.1:{v.offboard_port}", dialect="common")
        ...
    print(v.returncode, v.stderr_text)   # 0 and the counters line, once the block has exited

The vehicle sends its offboard link to ``offboard_port`` (where the client listens, like 14540)
and binds ``offboard_local_port`` (like 14580); likewise ``gcs_port`` / ``gcs_local_port``.
On exit it gets SIGTERM, then SIGKILL if it has not stopped within 5 s.

Also here: :func:`exit_counters` (the endpoint counters of the vehicle's exit line), a minimal
pymavlink client (:func:`mavlink_client`, :func:`command_long`, :func:`messages_within`, ...),
:class:`LockstepClient` (one setpoint per sample, as contracts §3 asks), :class:`GcsWatcher` (a
passive ground station that records modes and vehicle time)
flight for ``annpd fly``).
"""

from __future__ import annotations

import os
import re
import selectors
import struct
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field

from support_ports import free_udp_ports

from annpd_cli.flight.processes import stop_process

# mavutil picks its dialect module (v1 or v2 framing on send) by this, when it is imported.
os.environ["MAVLINK20"] = "1"
from pymavlink import mavutil
from pymavlink.dialects.v20 import common as mavlink

LISTENING_RE = re.compile(
    r"^sim: listening offboard udp 127\.0\.0\.1:(\d+) -> 127\.0\.0\.1:(\d+), "
    r"gcs udp 127\.0\.0\.1:(\d+) -> 127\.0\.0\.1:(\d+), sysid (\d+), speed (\S+), core (.+)$"
)
START_TIMEOUT_S = 20.0
STOP_TIMEOUT_S = 5.0


@dataclass
class VehicleProcess:
    """A running ``python -m sim`` and its ports (all on 127.0.0.1)."""

    process: subprocess.Popen
    offboard_port: int  #: the offboard link sends here: the client listens on it
    offboard_local_port: int  #: the offboard link's own port: the client may send to it
    gcs_port: int  #: the ground-station link sends here
    gcs_local_port: int  #: the ground-station link's own port
    sysid: int  #: MAV_SYS_ID the vehicle announced
    speed: str  #: the speed it runs at ("1", "max", ...)
    returncode: int | None = None  #: exit status, once stopped
    stderr_text: str = field(default="")  #: its stderr (errors, the counters line), once stopped


def _read_listening_line(process: subprocess.Popen, timeout_s: float) -> str:
    deadline = time.monotonic() + timeout_s
    with selectors.DefaultSelector() as selector:
        selector.register(process.stdout, selectors.EVENT_READ)
        while time.monotonic() < deadline:
            if selector.select(timeout=max(0.0, deadline - time.monotonic())):
                line = process.stdout.readline()
                if not line:
                    break
                return line.rstrip("\n")
    raise RuntimeError("python -m sim did not print its listening line")


@contextmanager
def start_vehicle(*extra_args: str, speed: str = "max") -> Iterator[VehicleProcess]:
    """Run ``python -m sim --speed <speed> <extra_args>`` on four free ports for the block's
    duration; yields a :class:`VehicleProcess` once the vehicle has printed its listening line."""
    offboard_port, offboard_local_port, gcs_port, gcs_local_port = free_udp_ports(4)
    command = [
        sys.executable,
        "-m",
        "sim",
        "--speed",
        speed,
        "--offboard-port",
        str(offboard_port),
        "--offboard-local-port",
        str(offboard_local_port),
        "--gcs-port",
        str(gcs_port),
        "--gcs-local-port",
        str(gcs_local_port),
        *extra_args,
    ]
    with tempfile.TemporaryFile(mode="w+") as stderr_file:
        process = subprocess.Popen(
            command, stdout=subprocess.PIPE, stderr=stderr_file, text=True, env={**os.environ, "PYTHONUNBUFFERED": "1"}
        )
        try:
            line = _read_listening_line(process, START_TIMEOUT_S)
            match = LISTENING_RE.match(line)
            if match is None:
                raise RuntimeError(f"unexpected first line from python -m sim: {line!r}")
            vehicle = VehicleProcess(
                process, int(match[2]), int(match[1]), int(match[4]), int(match[3]), int(match[5]), match[6]
            )
            yield vehicle
        finally:
            stop_process(process, grace_s=STOP_TIMEOUT_S)
            process.stdout.close()
            stderr_file.seek(0)
            stderr_text = stderr_file.read()
        vehicle.returncode = process.returncode
        vehicle.stderr_text = stderr_text


# ---- a minimal pymavlink client for tests ---------------------------------------------------------

CLIENT_SYSID = 245  # as MAVSDK: a ground station's ids, never the vehicle's
CLIENT_COMPID = 190


def mavlink_client(port: int) -> mavutil.mavfile:
    """A pymavlink connection listening on 127.0.0.1:``port`` (where a vehicle link sends)."""
    return mavutil.mavlink_connection(
        f"udpin:127.0.0.1:{port}", dialect="common", source_system=CLIENT_SYSID, source_component=CLIENT_COMPID
    )


def wait_message(conn: mavutil.mavfile, msg_type: str | list[str], timeout_s: float = 3.0, condition=None):
    """The next message of ``msg_type`` (for which ``condition(msg)`` holds), or None on timeout."""
    deadline = time.monotonic() + timeout_s
    while (left_s := deadline - time.monotonic()) > 0:
        msg = conn.recv_match(type=msg_type, blocking=True, timeout=left_s)
        if msg is not None and (condition is None or condition(msg)):
            return msg
    return None


def messages_within(conn: mavutil.mavfile, msg_type: str | list[str], vehicle_ms: int, timeout_s: float = 10.0):
    """The messages of ``msg_type`` that arrive while vehicle time (ATTITUDE's, streamed by default)
    moves on by ``vehicle_ms``. The vehicle answers a request within a few physics steps of its
    arrival, so no answer in that much vehicle time means none at all, however loaded the machine."""
    types = [msg_type] if isinstance(msg_type, str) else list(msg_type)
    found: list = []
    first_ms = None
    deadline = time.monotonic() + timeout_s
    while (left_s := deadline - time.monotonic()) > 0:
        msg = conn.recv_match(type=[*types, "ATTITUDE"], blocking=True, timeout=left_s)
        if msg is None:
            continue
        if msg.get_type() != "ATTITUDE":
            found.append(msg)
        elif first_ms is None:
            first_ms = msg.time_boot_ms
        elif msg.time_boot_ms - first_ms >= vehicle_ms:
            return found
    raise AssertionError(f"vehicle time did not move on by {vehicle_ms} ms within {timeout_s} s")


def command_long(
    conn: mavutil.mavfile, sysid: int, command: int, *params: float, compid: int = 1, timeout_s: float = 3.0
):
    """Send COMMAND_LONG ``command`` with up to 7 params (the rest NaN, as MAVSDK sends them) and
    return its COMMAND_ACK, or None if none came within ``timeout_s``."""
    full = list(params) + [float("nan")] * (7 - len(params))
    conn.mav.command_long_send(sysid, compid, command, 0, *full)
    return wait_message(conn, "COMMAND_ACK", timeout_s, lambda m: m.command == command)


def drain(conn: mavutil.mavfile) -> None:
    """Discard everything queued on ``conn`` (a socket left unread overflows and drops datagrams)."""
    while conn.recv_msg() is not None:
        pass


def say_hello(conn: mavutil.mavfile, vehicle_port: int) -> None:
    """Send a GCS HEARTBEAT from ``conn``'s socket to the vehicle's local ``vehicle_port``: the
    vehicle then answers this client at once (a lockstep vehicle sends its t = 0 state) instead
    of at its next once-a-second repeat."""
    heartbeat = conn.mav.heartbeat_encode(mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0)
    conn.port.sendto(heartbeat.pack(conn.mav), ("127.0.0.1", vehicle_port))


def exit_counters(stderr_text: str) -> dict[str, int]:
    """The endpoint counters of the vehicle's exit line (``name=value ...`` after the last ``; ``)."""
    line = next(line for line in reversed(stderr_text.splitlines()) if line.startswith("sim: stopped at"))
    return {name: int(value) for name, value in (kv.split("=") for kv in line.split("; ")[-1].split())}


# ---- a lockstepping pymavlink client (contracts §3) -----------------------------------------------

IDENTITY_Q = [1.0, 0.0, 0.0, 0.0]
ATTITUDE_ONLY_MASK = 7  # ignore body rates: attitude + thrust, as MAVSDK's set_attitude
POSITION_ONLY_MASK = 0b110111111000  # SET_POSITION_TARGET_LOCAL_NED: position, yaw ignored


class LockstepClient:
    """One control step per new LOCAL_POSITION_NED sample, each setpoint stamped with the sample's
    ``time_boot_ms``; commands sent between steps, each waiting for its ACK."""

    def __init__(self, conn, sysid: int) -> None:
        self.conn = conn
        self.sysid = sysid
        self.samples: list[tuple] = []
        self.armed = False
        self.landed_state = None
        self.servo1_us = None
        self.custom_mode = None
        self.status_texts: list[str] = []

    def _track(self, msg) -> None:
        kind = msg.get_type()
        if kind == "HEARTBEAT" and msg.get_srcComponent() == 1:
            self.armed = bool(msg.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED)
            self.custom_mode = msg.custom_mode
        elif kind == "EXTENDED_SYS_STATE":
            self.landed_state = msg.landed_state
        elif kind == "SERVO_OUTPUT_RAW":
            self.servo1_us = msg.servo1_raw
        elif kind == "STATUSTEXT":
            self.status_texts.append(msg.text)

    def next_sample(self, timeout_s: float = 5.0):
        """Wait for a LOCAL_POSITION_NED with a new time_boot_ms, tracking state on the way;
        returns ``(time_boot_ms, x, y, z, vx, vy, vz)``."""
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            msg = self.conn.recv_match(blocking=True, timeout=0.5)
            if msg is None:
                continue
            self._track(msg)
            if msg.get_type() == "LOCAL_POSITION_NED" and (not self.samples or msg.time_boot_ms > self.samples[-1][0]):
                sample = (msg.time_boot_ms, msg.x, msg.y, msg.z, msg.vx, msg.vy, msg.vz)
                self.samples.append(sample)
                return sample
        raise AssertionError("no new LOCAL_POSITION_NED sample")

    def command(self, command: int, *params: float) -> int:
        """Send COMMAND_LONG (missing params NaN) and return its ACK's result."""
        full = list(params) + [float("nan")] * (7 - len(params))
        self.conn.mav.command_long_send(self.sysid, 1, command, 0, *full)
        deadline = time.monotonic() + 3.0
        while time.monotonic() < deadline:
            msg = self.conn.recv_match(blocking=True, timeout=0.5)
            if msg is None:
                continue
            self._track(msg)
            if msg.get_type() == "COMMAND_ACK" and msg.command == command:
                return msg.result
        raise AssertionError(f"no COMMAND_ACK for {command}")

    def set_param(self, name: str, value: int) -> None:
        """PARAM_SET of an INT32 parameter (PX4's bytewise encoding), waiting for its PARAM_VALUE."""
        wire = struct.unpack("<f", struct.pack("<i", value))[0]
        self.conn.mav.param_set_send(self.sysid, 1, name.encode(), wire, mavlink.MAV_PARAM_TYPE_INT32)
        reply = wait_message(self.conn, "PARAM_VALUE", 3.0, lambda m: m.param_id == name)
        assert reply is not None and struct.unpack("<i", struct.pack("<f", reply.param_value))[0] == value

    def setpoint(self, time_boot_ms: int, thrust: float) -> None:
        """Level attitude at ``thrust`` (0..1), stamped ``time_boot_ms``."""
        self.conn.mav.set_attitude_target_send(
            time_boot_ms, self.sysid, 1, ATTITUDE_ONLY_MASK, IDENTITY_Q, 0.0, 0.0, 0.0, thrust
        )

    def position_setpoint(self, time_boot_ms: int, position_ned_m: tuple[float, float, float]) -> None:
        """A local NED position setpoint (m), stamped ``time_boot_ms``."""
        self.conn.mav.set_position_target_local_ned_send(
            time_boot_ms,
            self.sysid,
            1,
            mavlink.MAV_FRAME_LOCAL_NED,
            POSITION_ONLY_MASK,
            *position_ned_m,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
        )

    def take_off_in_offboard(self, altitude_m: float, rate_hz: float = 50.0) -> int:
        """From the t = 0 sample: samples at ``rate_hz``, 1 s of position setpoints, OFFBOARD,
        arm, climb to ``altitude_m`` above home; returns the time_boot_ms of the last sample."""
        assert (
            self.command(mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, mavlink.MAVLINK_MSG_ID_LOCAL_POSITION_NED, 1e6 / rate_hz)
            == 0
        )
        target = (0.0, 0.0, -altitude_m)
        time_ms = self.next_sample()[0] if not self.samples else self.samples[-1][0]
        while time_ms < 1000:
            self.position_setpoint(time_ms, target)
            time_ms = self.next_sample()[0]
        assert self.command(mavlink.MAV_CMD_DO_SET_MODE, 1, 6, 0) == 0
        assert self.command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1) == 0
        while self.samples[-1][3] > -0.9 * altitude_m:
            self.position_setpoint(time_ms, target)
            time_ms = self.next_sample()[0]
            assert time_ms < 30_000, "no climb within 30 s of vehicle time"
        return time_ms


class GcsWatcher:
    """A passive ground station on the vehicle's GCS link: it only listens (so it never wakes a
    lockstep vehicle from BOOT) and tracks vehicle time, altitude, mode and status texts."""

    def __init__(self, port: int) -> None:
        self.conn = mavlink_client(port)
        self.time_ms = -1  #: the latest vehicle time seen (ATTITUDE, ...)
        self.alt_m: float | None = None  #: relative altitude (GLOBAL_POSITION_INT)
        self.custom_mode: int | None = None
        self.armed = False
        self.landed_state: int | None = None
        self.gps_healthy = False  #: SYS_STATUS's GPS health bit
        #: (latest vehicle time ms before it, custom_mode, armed) of every HEARTBEAT that changed
        #: the mode or arming
        self.mode_changes: list[tuple[int, int, bool]] = []
        self.status_texts: list[str] = []

    def pump(self, timeout_s: float) -> None:
        """Read for ``timeout_s`` wall seconds."""
        deadline = time.monotonic() + timeout_s
        while (left_s := deadline - time.monotonic()) > 0:
            msg = self.conn.recv_match(blocking=True, timeout=left_s)
            if msg is not None:
                self._track(msg)

    def pump_queued(self) -> None:
        """Read what has arrived, without waiting (all a stopped vehicle sent, say)."""
        while (msg := self.conn.recv_match(blocking=False)) is not None:
            self._track(msg)

    def _track(self, msg) -> None:
        kind = msg.get_type()
        if hasattr(msg, "time_boot_ms"):
            self.time_ms = max(self.time_ms, msg.time_boot_ms)
        if kind == "GLOBAL_POSITION_INT":
            self.alt_m = msg.relative_alt / 1000.0
        elif kind == "HEARTBEAT" and msg.get_srcComponent() == 1:
            armed = bool(msg.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED)
            if msg.custom_mode != self.custom_mode or armed != self.armed:
                self.mode_changes.append((self.time_ms, msg.custom_mode, armed))
            self.custom_mode, self.armed = msg.custom_mode, armed
        elif kind == "EXTENDED_SYS_STATE":
            self.landed_state = msg.landed_state
        elif kind == "SYS_STATUS":
            self.gps_healthy = bool(msg.onboard_control_sensors_health & mavlink.MAV_SYS_STATUS_SENSOR_GPS)
        elif kind == "STATUSTEXT":
            self.status_texts.append(msg.text)

    def warm_up(self, vehicle_gcs_port: int) -> None:
        """Wake a lockstep vehicle from BOOT (it then runs at real time) and wait until it reports
        its GPS healthy: ``annpd fly --connect`` refuses a vehicle that does not, as a freshly
        booted PX4 does not."""
        say_hello(self.conn, vehicle_gcs_port)
        self.wait(lambda: self.gps_healthy, 20.0, "SYS_STATUS to report the GPS healthy")

    def set_rate(self, sysid: int, msg_id: int, rate_hz: float) -> None:
        """SET_MESSAGE_INTERVAL on the GCS link (after :meth:`warm_up`: the vehicle answers us)."""
        self.conn.mav.command_long_send(
            sysid, 1, mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, 0, msg_id, 1e6 / rate_hz, 0, 0, 0, 0, 0
        )

    def wait(self, condition, timeout_s: float, what: str) -> None:
        """Pump until ``condition()``; AssertionError naming ``what`` after ``timeout_s``."""
        deadline = time.monotonic() + timeout_s
        while not condition():
            assert time.monotonic() < deadline, f"timed out waiting for {what}"
            self.pump(0.02)

    def close(self) -> None:
        """Close the socket."""
        self.conn.close()
