"""Real-time factor of the built-in vehicle in lockstep with a minimal pymavlink client.

Run by hand: ``.venv/bin/python benchmarks/bench_lockstep.py [--hover-s 30] [--rate-hz 50]``.

It measures four things, in vehicle seconds per wall second (and per CPU second of the vehicle's
process, which is what a busy shared machine does not distort):

1. ``vehicle alone``: ``Vehicle.step()`` in a loop, armed and hovering (no MAVLink at all);
2. ``vehicle + endpoint``: the same with the endpoint publishing every stream to two links
   (nobody listening), as ``python -m sim --speed max`` does when it need not wait;
3. ``lockstep loop``: ``python -m sim --speed max`` in its own process and this client, which
   answers each LOCAL_POSITION_NED sample (``--rate-hz``) with a SET_ATTITUDE_TARGET at hover
   thrust, after streaming 1 s, switching to OFFBOARD and arming; once with PX4's streams, once
   "lean" (the client turns off the streams it does not read);
4. ``annpd fly``: the real loop, ``annpd fly missions/paper.toml --speed max --quiet`` (ANN-PD,
   its controller, estimator and full logs, the vehicle's start-up and exit), from the command to
   its exit, warm (after one unmeasured flight, with Python's bytecode cache written as on any
   user's machine, whatever PYTHONDONTWRITEBYTECODE says here); the median and best of ``--flights``.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))

from support_vehicle import command_long, mavlink, mavlink_client, say_hello, start_vehicle, wait_message

from sim.autopilot.modes import FlightMode
from sim.autopilot.setpoints import AttitudeSetpoint
from sim.clock import Clock, ClockConfig
from sim.mavlink import streams
from sim.mavlink.endpoint import Endpoint
from sim.mavlink.link import LinkConfig
from sim.mavlink.transport import UdpConfig
from sim.vehicle import Vehicle, VehicleConfig

IDENTITY_Q = [1.0, 0.0, 0.0, 0.0]
ATTITUDE_ONLY_MASK = 7  # SET_ATTITUDE_TARGET: body rates ignored


def hovering_vehicle() -> Vehicle:
    """A vehicle armed in OFFBOARD at hover thrust (the setpoint is refreshed by the caller)."""
    vehicle = Vehicle(VehicleConfig(seed=1))
    hover = vehicle.params.get("MPC_THR_HOVER")
    for _ in range(500):  # 1 s of proof of life before OFFBOARD
        vehicle.set_offboard_setpoint(AttitudeSetpoint(tuple(IDENTITY_Q), 0.0, hover))
        vehicle.step()
    vehicle.set_mode(FlightMode.OFFBOARD)
    vehicle.arm()
    return vehicle


def process_cpu_s(pid: int) -> float:
    """User + system CPU seconds of process ``pid`` so far (Linux /proc)."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def bench_in_process(vehicle_s: float, with_endpoint: bool) -> tuple[float, float]:
    """Real-time factors (per wall second, per CPU second) of stepping, and optionally
    publishing, ``vehicle_s`` of hover."""
    vehicle = hovering_vehicle()
    hover = vehicle.params.get("MPC_THR_HOVER")
    endpoint = None
    if with_endpoint:
        # Ports 0: the OS picks free ones; the remotes are unused ports on loopback (nobody listens).
        clock = Clock(ClockConfig(speed=None), time.monotonic())
        endpoint = Endpoint(
            vehicle,
            (
                LinkConfig("offboard", UdpConfig(0, 9), streams.ONBOARD_RATES_HZ),
                LinkConfig("gcs", UdpConfig(0, 9), streams.GCS_RATES_HZ),
            ),
            clock,
            1,
        )
    steps = round(vehicle_s / vehicle.PHYSICS_DT_S)
    start_s, start_cpu_s = time.perf_counter(), time.process_time()
    for k in range(steps):
        if k % 10 == 0:  # a 50 Hz setpoint keeps OFFBOARD alive
            vehicle.set_offboard_setpoint(AttitudeSetpoint(tuple(IDENTITY_Q), 0.0, hover))
        vehicle.step()
        if endpoint is not None:
            endpoint.publish()
    wall_s, cpu_s = time.perf_counter() - start_s, time.process_time() - start_cpu_s
    if endpoint is not None:
        endpoint.close()
    return vehicle_s / wall_s, vehicle_s / cpu_s


#: What a lean lockstep client turns off (SET_MESSAGE_INTERVAL -1): every offboard stream it does
#: not read, so neither side packs or parses them.
LEAN_OFF_IDS = (
    mavlink.MAVLINK_MSG_ID_ATTITUDE,
    mavlink.MAVLINK_MSG_ID_ATTITUDE_QUATERNION,
    mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT,
    mavlink.MAVLINK_MSG_ID_ODOMETRY,
    mavlink.MAVLINK_MSG_ID_SERVO_OUTPUT_RAW,
)


def bench_lockstep(hover_s: float, rate_hz: float, lean: bool) -> tuple[float, float, int]:
    """Real-time factors (per wall second, per CPU second of the vehicle process) of ``hover_s``
    of lockstep hover, and the number of samples answered; ``lean``: the client first turns off
    the streams of LEAN_OFF_IDS."""
    with start_vehicle("--seed", "1", speed="max") as vehicle:
        conn = mavlink_client(vehicle.offboard_port)
        sysid = vehicle.sysid
        try:
            say_hello(conn, vehicle.offboard_local_port)
            first = wait_message(conn, "LOCAL_POSITION_NED", 5.0)
            assert first is not None and first.time_boot_ms == 0
            ack = command_long(
                conn,
                sysid,
                mavlink.MAV_CMD_SET_MESSAGE_INTERVAL,
                mavlink.MAVLINK_MSG_ID_LOCAL_POSITION_NED,
                1e6 / rate_hz,
            )
            assert ack is not None and ack.result == 0
            for msg_id in LEAN_OFF_IDS if lean else ():
                assert command_long(conn, sysid, mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, msg_id, -1).result == 0
            conn.mav.param_request_read_send(sysid, 1, b"MPC_THR_HOVER", -1)
            hover = wait_message(conn, "PARAM_VALUE", 2.0).param_value
            last_ms, answered, start_s, start_ms = 0, 0, None, None
            conn.mav.set_attitude_target_send(0, sysid, 1, ATTITUDE_ONLY_MASK, IDENTITY_Q, 0, 0, 0, hover)
            while True:
                msg = conn.recv_match(type="LOCAL_POSITION_NED", blocking=True, timeout=2.0)
                if msg is None:
                    raise RuntimeError("the vehicle stopped sending samples")
                if msg.time_boot_ms <= last_ms:
                    continue  # a repeat of a sample already answered
                last_ms = msg.time_boot_ms
                if start_ms is None and last_ms >= 1000:
                    assert command_long(conn, sysid, mavlink.MAV_CMD_DO_SET_MODE, 1, 6, 0).result == 0
                    assert command_long(conn, sysid, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1).result == 0
                    start_s, start_ms = time.perf_counter(), last_ms
                    start_cpu_s = process_cpu_s(vehicle.process.pid)
                if start_ms is not None and last_ms - start_ms >= hover_s * 1000:
                    wall_s = time.perf_counter() - start_s
                    cpu_s = process_cpu_s(vehicle.process.pid) - start_cpu_s
                    flown_s = (last_ms - start_ms) / 1000
                    return flown_s / wall_s, flown_s / cpu_s, answered
                conn.mav.set_attitude_target_send(last_ms, sysid, 1, ATTITUDE_ONLY_MASK, IDENTITY_Q, 0, 0, 0, hover)
                answered += 1
        finally:
            conn.close()


REPO = Path(__file__).resolve().parent.parent
PAPER_MISSION = REPO / "missions" / "paper.toml"


def bench_fly(flights: int) -> tuple[float, float, float]:
    """Wall seconds (median, best) from the command to the exit of ``annpd fly`` on the paper
    mission in lockstep, over ``flights`` warm flights, and the mission's vehicle seconds."""
    annpd = Path(sys.executable).parent / "annpd"
    walls_s: list[float] = []
    environment = {name: value for name, value in os.environ.items() if name != "PYTHONDONTWRITEBYTECODE"}
    with tempfile.TemporaryDirectory() as log_dir:
        for flight in range(flights + 1):  # the first warms the file cache and the bytecode
            command = [str(annpd), "fly", str(PAPER_MISSION), "--speed", "max", "--quiet", "--log-dir", log_dir]
            start_s = time.perf_counter()
            subprocess.run(command, check=True, stdout=subprocess.DEVNULL, env=environment)
            if flight:
                walls_s.append(time.perf_counter() - start_s)
        last_log = max(Path(log_dir).iterdir(), key=lambda folder: folder.stat().st_mtime)
        with open(last_log / "flight.csv") as rows:
            header = rows.readline().rstrip("\n").split(",")
            time_column = header.index("t_s")
            *_, last_row = rows
        flown_s = float(last_row.split(",")[time_column])
    return statistics.median(walls_s), min(walls_s), flown_s


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--hover-s", type=float, default=30.0, help="vehicle seconds of hover measured")
    parser.add_argument("--rate-hz", type=float, default=50.0, help="lockstep sample rate, Hz")
    parser.add_argument("--flights", type=int, default=5, help="annpd fly flights measured")
    args = parser.parse_args()
    alone, alone_cpu = bench_in_process(args.hover_s, with_endpoint=False)
    print(f"vehicle alone:        {alone:6.1f}x real time, {alone_cpu:6.1f}x per CPU second")
    published, published_cpu = bench_in_process(args.hover_s, with_endpoint=True)
    print(
        f"vehicle + endpoint:   {published:6.1f}x real time, {published_cpu:6.1f}x per CPU second "
        f"(endpoint {1e3 / published_cpu - 1e3 / alone_cpu:.1f} CPU ms per vehicle second)"
    )
    for lean in (False, True):
        factor, factor_cpu, answered = bench_lockstep(args.hover_s, args.rate_hz, lean)
        print(
            f"lockstep loop{' (lean)' if lean else '       '}: {factor:6.1f}x real time, {factor_cpu:6.1f}x "
            f"per CPU second of the vehicle ({answered} samples answered at {args.rate_hz:g} Hz)"
        )
    median_s, best_s, flown_s = bench_fly(args.flights)
    print(
        f"annpd fly paper.toml: {median_s:6.2f} s median, {best_s:.2f} s best from command to exit "
        f"({flown_s:.1f} s flown: {flown_s / median_s:.1f}x real time; {args.flights} warm flights)"
    )


if __name__ == "__main__":
    main()
