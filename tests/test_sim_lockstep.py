"""The lockstep contract (docs/contracts.md §3): the pure clock rule by rule on made-up wall times,
then a whole pymavlink flight at ``--speed max``, twice, for speed and bit-identical samples."""

from __future__ import annotations

import itertools
import time

import pytest
from support_vehicle import LockstepClient, drain, mavlink, mavlink_client, say_hello, start_vehicle, wait_message

from sim.clock import Clock, ClockConfig, Pacing
from sim.vehicle import PHYSICS_DT_S

STEP_S = 0.002


def lockstep_clock(wall_s: float = 100.0) -> Clock:
    clock = Clock(ClockConfig(speed=None, step_s=STEP_S), wall_s)
    clock.on_sample(0, wall_s)  # the endpoint publishes the t = 0 state at boot
    return clock


def run_free(clock: Clock, wall_s: float, sample_every_steps: int) -> int:
    """Step while allowed, sending a sample every ``sample_every_steps``; returns the steps taken."""
    taken = 0
    while clock.may_step(wall_s) and taken < 10_000:
        clock.on_step()
        taken += 1
        if clock.steps % sample_every_steps == 0:
            clock.on_sample(clock.steps * 2, wall_s)
    return taken


def test_boot_holds_time_at_zero_and_repeats_once_per_second():
    clock = lockstep_clock(100.0)
    assert clock.pacing is Pacing.BOOT
    assert not clock.may_step(100.0) and not clock.may_step(1000.0)
    assert not clock.take_repeat(100.5)
    assert clock.take_repeat(101.0)
    assert not clock.take_repeat(101.5)
    assert clock.take_repeat(102.0)
    assert clock.seconds_until_due(102.25) == pytest.approx(0.75)


def test_first_packet_starts_the_wait_on_the_t0_sample():
    clock = lockstep_clock(100.0)
    clock.on_client_packet(100.2)
    assert clock.pacing is Pacing.LOCKSTEP and clock.pending_sample_ms == 0
    assert not clock.may_step(100.3)
    clock.on_setpoint(0, 100.3)
    assert clock.may_step(100.3)


def test_lockstep_holds_at_each_sample_until_its_setpoint():
    clock = lockstep_clock(0.0)
    clock.on_client_packet(0.0)
    clock.on_setpoint(0, 0.0)
    assert run_free(clock, 0.0, sample_every_steps=10) == 10  # runs to the next sample, holds
    assert clock.pending_sample_ms == 20
    clock.on_setpoint(18, 0.01)  # a stale stamp does not release it
    clock.update(0.01)
    assert not clock.may_step(0.01)
    clock.on_setpoint(20, 0.01)
    assert run_free(clock, 0.01, sample_every_steps=10) == 10
    assert clock.pending_sample_ms == 40


def test_pending_sample_repeats_every_100_ms():
    clock = lockstep_clock(0.0)
    clock.on_client_packet(0.0)
    assert not clock.take_repeat(0.05)
    assert clock.take_repeat(0.1)
    assert not clock.take_repeat(0.15)
    assert clock.take_repeat(0.2)


def test_fallback_to_real_time_after_half_a_second_and_reengage():
    clock = lockstep_clock(0.0)
    clock.on_client_packet(0.0)
    clock.update(0.49)
    assert clock.pacing is Pacing.LOCKSTEP
    clock.update(0.5)
    assert clock.pacing is Pacing.REALTIME and clock.pending_sample_ms is None
    assert clock.fallbacks == 1
    # real time: 0.1 s of wall time allows 50 steps of 2 ms
    taken = 0
    while clock.may_step(0.6):
        clock.on_step()
        taken += 1
    assert taken == 50
    clock.on_sample(100, 0.6)
    clock.on_setpoint(98, 0.6)  # not the latest sample: stays real time
    assert clock.pacing is Pacing.REALTIME
    clock.on_setpoint(100, 0.6)  # one match may be chance: still real time
    assert clock.pacing is Pacing.REALTIME
    clock.on_sample(102, 0.6)
    clock.on_setpoint(102, 0.6)  # the next sample matches too: engaged, holds at the next one
    assert clock.pacing is Pacing.LOCKSTEP and clock.may_step(0.6)
    assert clock.reengagements == 1
    clock.on_step()
    clock.on_sample(104, 0.6)
    assert not clock.may_step(0.6)


def test_a_single_chance_match_does_not_reengage():
    """A client stamping setpoints with its own clock matches a sample now and then, never two
    consecutive ones: the vehicle stays at real time instead of stalling 0.5 s at each match."""
    clock = lockstep_clock(0.0)
    clock.on_client_packet(0.0)
    clock.update(0.5)
    assert clock.pacing is Pacing.REALTIME
    for sample_ms in range(20, 400, 20):
        clock.on_sample(sample_ms, 0.6)
        if sample_ms % 60 == 0:  # every third sample matches by chance
            clock.on_setpoint(sample_ms, 0.6)
        else:
            clock.on_setpoint(sample_ms + 7, 0.6)
        assert clock.pacing is Pacing.REALTIME
    assert clock.fallbacks == 1 and clock.reengagements == 0


def test_real_time_and_speed_factor_pacing():
    clock = Clock(ClockConfig(speed=4.0, step_s=STEP_S), 10.0)
    assert clock.pacing is Pacing.REALTIME  # no boot hold without lockstep
    clock.on_sample(0, 10.0)
    clock.on_setpoint(0, 10.0)  # setpoints never change the pacing
    assert clock.pacing is Pacing.REALTIME
    taken = 0
    for i in range(1, 11):  # 10 ms of wall time in 1 ms slices
        wall_s = 10.0 + i * 0.001
        clock.update(wall_s)
        while clock.may_step(wall_s):
            clock.on_step()
            taken += 1
    assert taken == 20  # 4 × 10 ms = 40 ms = 20 steps
    assert clock.seconds_until_due(10.01) == pytest.approx(0.0005)


def test_real_time_drops_lag_beyond_the_limit():
    clock = Clock(ClockConfig(speed=1.0, step_s=STEP_S), 0.0)
    clock.update(5.0)  # stalled for 5 s: do not replay it all
    taken = 0
    while clock.may_step(5.0):
        clock.on_step()
        taken += 1
    assert taken == 0


# ---- the same flow as the MAVSDK test, with plain pymavlink following the lockstep contract --------

SAMPLE_RATE_HZ = 50.0
PRE_STREAM_S = 1.0  # setpoints before OFFBOARD (contracts §4)
CLIMB_MARGIN = 0.1  # thrust above hover while climbing
UNREAD_STREAMS = (
    mavlink.MAVLINK_MSG_ID_ATTITUDE,
    mavlink.MAVLINK_MSG_ID_ATTITUDE_QUATERNION,
    mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT,
    mavlink.MAVLINK_MSG_ID_ODOMETRY,
)


def fly_lockstep(seed: int) -> tuple[list[tuple], dict]:
    """Fly the MAVSDK test's flow at --speed max; returns the samples and a report."""
    report: dict = {}
    with start_vehicle("--seed", str(seed), speed="max") as vehicle:
        conn = mavlink_client(vehicle.offboard_port)
        client = LockstepClient(conn, vehicle.sysid)
        try:
            say_hello(conn, vehicle.offboard_local_port)
            first = client.next_sample(5.0)  # the t = 0 state, sent back at once
            assert first[0] == 0
            wall_start_s = time.monotonic()
            assert (
                client.command(
                    mavlink.MAV_CMD_SET_MESSAGE_INTERVAL,
                    mavlink.MAVLINK_MSG_ID_LOCAL_POSITION_NED,
                    1e6 / SAMPLE_RATE_HZ,
                )
                == 0
            )
            for msg_id in UNREAD_STREAMS:  # neither side packs or parses what nobody reads
                assert client.command(mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, msg_id, -1) == 0
            conn.mav.param_request_read_send(vehicle.sysid, 1, b"MPC_THR_HOVER", -1)
            hover = wait_message(conn, "PARAM_VALUE", 2.0, lambda m: m.param_id == "MPC_THR_HOVER").param_value
            time_ms = first[0]
            phase, phase_start_ms = "stream", 0
            while phase != "done":
                thrust = 0.0
                if phase == "stream" and time_ms >= PRE_STREAM_S * 1000:
                    report["offboard"] = client.command(mavlink.MAV_CMD_DO_SET_MODE, 1, 6, 0)
                    report["arm"] = client.command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1)
                    phase, phase_start_ms = "climb", time_ms
                if phase == "climb":
                    thrust = hover + CLIMB_MARGIN
                    if client.samples[-1][3] < -2.0:
                        phase, phase_start_ms = "hold", time_ms
                elif phase == "hold":
                    thrust = hover
                    if time_ms - phase_start_ms >= 1000:
                        report["hold_z_m"] = client.samples[-1][3]
                        report["inject"] = client.command(mavlink.MAV_CMD_INJECT_FAILURE, 101, 1, 1)
                        phase, phase_start_ms = "failed", time_ms
                elif phase == "failed":
                    thrust = hover
                    if time_ms - phase_start_ms >= 200:  # two SERVO_OUTPUT_RAW periods
                        report["servo1_us"] = client.servo1_us
                        report["land"] = client.command(mavlink.MAV_CMD_NAV_LAND)
                        phase = "land"
                elif phase == "land":
                    if client.landed_state == mavlink.MAV_LANDED_STATE_ON_GROUND and not client.armed:
                        phase = "done"
                    elif time_ms > 60_000:
                        raise AssertionError("no landing within 60 s of vehicle time")
                if phase != "done":
                    client.setpoint(time_ms, thrust)
                    time_ms = client.next_sample()[0]
            wall_s = time.monotonic() - wall_start_s
            report["realtime_factor"] = (time_ms / 1000.0) / wall_s
            report["vehicle_s"] = time_ms / 1000.0
        finally:
            conn.close()
    report["returncode"] = vehicle.returncode
    report["exit_line"] = vehicle.stderr_text.strip().splitlines()[-1]
    return client.samples, report


def test_pymavlink_lockstep_flight_is_deterministic():
    """Two lockstep flights of the same seed give the same samples. How fast they run is
    benchmarks/bench_lockstep.py's to measure (printed here, not asserted)."""
    samples_a, report_a = fly_lockstep(seed=5)
    samples_b, report_b = fly_lockstep(seed=5)
    print(
        f"lockstep flight: {report_a['vehicle_s']:.1f} s of vehicle time at "
        f"{report_a['realtime_factor']:.1f}x / {report_b['realtime_factor']:.1f}x real time; {report_a}"
    )
    for report in (report_a, report_b):
        assert (report["offboard"], report["arm"], report["inject"], report["land"]) == (0, 0, 0, 0), report
        assert report["hold_z_m"] < -2.0, report
        assert report["servo1_us"] == 0, report
        assert report["returncode"] == 0, report
        assert "lockstep fallbacks 0," in report["exit_line"], report  # the client never made it wait 0.5 s
    intervals = {b[0] - a[0] for a, b in itertools.pairwise(samples_a[1:])}
    assert intervals == {20}  # 50 Hz samples after SET_MESSAGE_INTERVAL, none lost
    assert samples_a == samples_b  # bit-identical LOCAL_POSITION_NED sequences


MOVED_MS = 500  # vehicle time the test waits for once the vehicle runs at real time


def test_a_client_that_does_not_lockstep_flies_at_real_time():
    with start_vehicle("--seed", "1", speed="max") as vehicle:
        conn = mavlink_client(vehicle.offboard_port)
        try:
            drain(conn)  # a t = 0 state repeated while booting, before the hello, is not a held sample
            hello_s = time.monotonic()  # before the hello: the vehicle's 0.5 s wait starts after it
            say_hello(conn, vehicle.offboard_local_port)  # speaks, but never answers a sample
            samples = []  # the t = 0 sample, at once and repeated while held, up to the first that moved
            while not samples or samples[-1] == 0:
                msg = wait_message(conn, "LOCAL_POSITION_NED", 5.0)
                assert msg is not None, f"no LOCAL_POSITION_NED after {samples}"
                samples.append(msg.time_boot_ms)
            attitude = wait_message(conn, "ATTITUDE", 10.0, lambda m: m.time_boot_ms >= MOVED_MS)
            elapsed_s = time.monotonic() - hello_s
        finally:
            conn.close()
    assert attitude is not None
    held_samples = samples[:-1]
    assert len(held_samples) >= 2 and set(held_samples) == {0}  # at once, then repeated (every 0.1 s)
    # Held at t = 0 for 0.5 s of wall time from the hello, then real time: never ahead of the wall
    # clock (load can only slow it down) by more than the one physics step it may take early. At
    # --speed max without the fallback, this much vehicle time takes a fraction of it.
    vehicle_s = attitude.time_boot_ms / 1000.0
    assert vehicle_s <= elapsed_s - 0.5 + PHYSICS_DT_S, (vehicle_s, elapsed_s)
    assert "lockstep fallbacks 1, re-engagements 0;" in vehicle.stderr_text
