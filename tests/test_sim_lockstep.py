"""The lockstep contract (docs/contracts.md §3): the pure clock, rule by rule, on made-up wall times."""

from __future__ import annotations

import pytest

from sim.clock import Clock, ClockConfig, Pacing

STEP_S = 0.002


def lockstep_clock(wall_s: float = 100.0) -> Clock:
    clock = Clock(ClockConfig(speed=None, step_s=STEP_S), wall_s)
    clock.on_sample(0, wall_s)   # the endpoint publishes the t = 0 state at boot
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
    assert run_free(clock, 0.0, sample_every_steps=10) == 10   # runs to the next sample, holds
    assert clock.pending_sample_ms == 20
    clock.on_setpoint(18, 0.01)   # a stale stamp does not release it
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
    # real time: 0.1 s of wall time allows 50 steps of 2 ms
    taken = 0
    while clock.may_step(0.6):
        clock.on_step()
        taken += 1
    assert taken == 50
    clock.on_sample(100, 0.6)
    clock.on_setpoint(98, 0.6)          # not the latest sample: stays real time
    assert clock.pacing is Pacing.REALTIME
    clock.on_setpoint(100, 0.6)         # matches: engaged again, holds at the next sample
    assert clock.pacing is Pacing.LOCKSTEP and clock.may_step(0.6)
    clock.on_step()
    clock.on_sample(102, 0.6)
    assert not clock.may_step(0.6)


def test_real_time_and_speed_factor_pacing():
    clock = Clock(ClockConfig(speed=4.0, step_s=STEP_S), 10.0)
    assert clock.pacing is Pacing.REALTIME          # no boot hold without lockstep
    clock.on_sample(0, 10.0)
    clock.on_setpoint(0, 10.0)                      # setpoints never change the pacing
    assert clock.pacing is Pacing.REALTIME
    taken = 0
    for i in range(1, 11):                          # 10 ms of wall time in 1 ms slices
        wall_s = 10.0 + i * 0.001
        clock.update(wall_s)
        while clock.may_step(wall_s):
            clock.on_step()
            taken += 1
    assert taken == 20                              # 4 × 10 ms = 40 ms = 20 steps
    assert clock.seconds_until_due(10.01) == pytest.approx(0.0005)


def test_real_time_drops_lag_beyond_the_limit():
    clock = Clock(ClockConfig(speed=1.0, step_s=STEP_S), 0.0)
    clock.update(5.0)                               # stalled for 5 s: do not replay it all
    taken = 0
    while clock.may_step(5.0):
        clock.on_step()
        taken += 1
    assert taken == 0
