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
"""

from __future__ import annotations

import os
import re
import selectors
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field

from conftest import free_udp_ports

os.environ["MAVLINK20"] = "1"   # before pymavlink is imported: MAVLink 2 framing on send
from pymavlink import mavutil  # noqa: E402
from pymavlink.dialects.v20 import common as mavlink  # noqa: E402,F401 - the dialect for tests

LISTENING_RE = re.compile(
    r"^sim: listening offboard udp 127\.0\.0\.1:(\d+) -> 127\.0\.0\.1:(\d+), "
    r"gcs udp 127\.0\.0\.1:(\d+) -> 127\.0\.0\.1:(\d+), sysid (\d+), speed (\S+)$")
START_TIMEOUT_S = 20.0
STOP_TIMEOUT_S = 5.0


@dataclass
class VehicleProcess:
    """A running ``python -m sim`` and its ports (all on 127.0.0.1)."""

    process: subprocess.Popen
    offboard_port: int        #: the offboard link sends here: the client listens on it
    offboard_local_port: int  #: the offboard link's own port: the client may send to it
    gcs_port: int             #: the ground-station link sends here
    gcs_local_port: int       #: the ground-station link's own port
    sysid: int                #: MAV_SYS_ID the vehicle announced
    speed: str                #: the speed it runs at ("1", "max", ...)
    returncode: int | None = None   #: exit status, once stopped
    stderr_text: str = field(default="")   #: its stderr (errors, the counters line), once stopped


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
    command = [sys.executable, "-m", "sim", "--speed", speed,
               "--offboard-port", str(offboard_port), "--offboard-local-port", str(offboard_local_port),
               "--gcs-port", str(gcs_port), "--gcs-local-port", str(gcs_local_port), *extra_args]
    with tempfile.TemporaryFile(mode="w+") as stderr_file:
        process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=stderr_file, text=True,
                                   env={**os.environ, "PYTHONUNBUFFERED": "1"})
        try:
            line = _read_listening_line(process, START_TIMEOUT_S)
            match = LISTENING_RE.match(line)
            if match is None:
                raise RuntimeError(f"unexpected first line from python -m sim: {line!r}")
            vehicle = VehicleProcess(process, int(match[2]), int(match[1]), int(match[4]), int(match[3]),
                                     int(match[5]), match[6])
            yield vehicle
        finally:
            if process.poll() is None:
                process.send_signal(signal.SIGTERM)
                try:
                    process.wait(STOP_TIMEOUT_S)
                except subprocess.TimeoutExpired:
                    process.kill()
                    process.wait()
            process.stdout.close()
            stderr_file.seek(0)
            stderr_text = stderr_file.read()
        vehicle.returncode = process.returncode
        vehicle.stderr_text = stderr_text


# ---- a minimal pymavlink client for tests ---------------------------------------------------------

CLIENT_SYSID = 245      # as MAVSDK: a ground station's ids, never the vehicle's
CLIENT_COMPID = 190


def mavlink_client(port: int) -> mavutil.mavfile:
    """A pymavlink connection listening on 127.0.0.1:``port`` (where a vehicle link sends)."""
    return mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}", dialect="common",
                                      source_system=CLIENT_SYSID, source_component=CLIENT_COMPID)


def wait_message(conn: mavutil.mavfile, msg_type: str | list[str], timeout_s: float = 3.0, condition=None):
    """The next message of ``msg_type`` (for which ``condition(msg)`` holds), or None on timeout."""
    deadline = time.monotonic() + timeout_s
    while (left_s := deadline - time.monotonic()) > 0:
        msg = conn.recv_match(type=msg_type, blocking=True, timeout=left_s)
        if msg is not None and (condition is None or condition(msg)):
            return msg
    return None


def command_long(conn: mavutil.mavfile, sysid: int, command: int, *params: float,
                 compid: int = 1, timeout_s: float = 3.0):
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
