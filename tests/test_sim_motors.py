"""The motors' electrical model and their ESCs' telemetry (sim/physics/motors.py), and each failure kind."""

from __future__ import annotations

import math

import pytest

from sim.physics.airframe import ROTOR_COUNT, AirframeParams
from sim.physics.motors import RPM_PER_RADPS, FailureKind, MotorParams, Motors

AIRFRAME = AirframeParams()
BUS_V = 16.0
DT_S = 0.02


def speed_radps(command: float) -> float:
    """The physics' steady rotor speed at ``command``."""
    return AIRFRAME.omega_max_radps * math.sqrt(command)


def current_a(motors: Motors, command: float, bus_v: float = BUS_V) -> float:
    omega = speed_radps(command)
    return motors.bus_current_a(omega, AIRFRAME.k_tau_nm_per_radps2 * omega * omega, bus_v)


def sampled(motors: Motors, commands: list[float], samples: int = 1, start_us: int = 20_000):
    """``samples`` telemetry samples 20 ms apart with the rotors at their commanded speed."""
    for n in range(samples):
        speeds = [speed_radps(c) for c in commands]
        motors.sample(start_us + n * 20_000, DT_S, speeds, commands, BUS_V)
    return motors.reports


def test_the_torque_constant_is_the_kv_in_si_units():
    assert MotorParams(kv_rpm_per_v=1000.0).torque_constant_nm_per_a == pytest.approx(0.0095493, rel=1e-4)


def test_hover_and_full_command_currents_are_those_of_a_2_kg_hexacopter():
    motors = Motors(AIRFRAME, MotorParams())
    hover = AIRFRAME.hover_thrust()
    per_esc_a = current_a(motors, hover)
    # Six motors at hover: about 20 A from a 4S pack, 330 W for 2.2 kg (6.6 g/W with the
    # coaxial loss); the electrical power covers the propellers' shaft power at 70-85 %.
    assert 18.0 < ROTOR_COUNT * per_esc_a < 24.0
    omega = speed_radps(hover)
    shaft_w = AIRFRAME.k_tau_nm_per_radps2 * omega**3
    assert 0.70 < shaft_w / (per_esc_a * BUS_V) < 0.85
    full_a = current_a(motors, 1.0)
    assert 25.0 < full_a < 32.0  # a 22xx-class motor's limit
    # Healthy motors stay inside PX4's default failure-detector band (C2T 35 A, offsets 10 A).
    for command in (0.25, 0.5, 0.75, 0.9, 1.0):
        assert 35.0 * command - 10.0 < current_a(motors, command) < 35.0 * command + 10.0, command


def test_current_rises_with_command_and_falls_with_bus_voltage():
    motors = Motors(AIRFRAME, MotorParams())
    currents = [current_a(motors, c) for c in (0.1, 0.3, 0.5, 0.7, 0.9)]
    assert currents == sorted(currents)
    assert current_a(motors, 0.5, 14.0) > current_a(motors, 0.5, 16.8)  # the same power from a lower voltage
    assert motors.bus_current_a(0.0, 0.0, BUS_V) == 0.0  # a motor at rest draws nothing


def test_healthy_escs_report_speed_voltage_current_and_warm_up():
    motors = Motors(AIRFRAME, MotorParams())
    assert all(r.online and r.timestamp_us == 0 and r.rpm == 0 for r in motors.reports)
    reports = sampled(motors, [0.25] * ROTOR_COUNT, samples=3)
    r = reports[0]
    assert r.timestamp_us == 60_000 and r.online and r.voltage_v == BUS_V
    assert r.rpm == round(speed_radps(0.25) * RPM_PER_RADPS)
    assert r.current_a == pytest.approx(current_a(motors, 0.25))
    assert motors.counter == 3
    hot = sampled(motors, [1.0] * ROTOR_COUNT, samples=3000)[0]  # a minute at full command
    # Steady state: ambient + R_th · (1 - η) · P_in; a minute is two time constants.
    steady_c = 25.0 + 3.0 * 0.05 * current_a(motors, 1.0) * BUS_V
    assert 25.0 + 0.8 * (steady_c - 25.0) < hot.temperature_c < steady_c


def test_a_stopped_motor_reports_no_speed_and_no_current_though_commanded():
    motors = Motors(AIRFRAME, MotorParams())
    sampled(motors, [0.5] * ROTOR_COUNT)
    motors.fail(2, FailureKind.STOP)
    speeds = [speed_radps(0.5)] * ROTOR_COUNT
    speeds[2] = 0.0  # the physics: no thrust, no rotation
    motors.sample(40_000, DT_S, speeds, [0.5] * ROTOR_COUNT, BUS_V)
    r = motors.reports[2]
    assert (r.rpm, r.current_a, r.online, r.timestamp_us) == (0, 0.0, True, 40_000)
    assert motors.reports[1].current_a > 5.0


def test_a_lost_propeller_spins_up_towards_no_load_speed_on_no_load_current():
    motors = Motors(AIRFRAME, MotorParams())
    loaded = sampled(motors, [0.5] * ROTOR_COUNT)[0]
    motors.fail(0, FailureKind.PROP)
    speeds = [speed_radps(0.5)] * ROTOR_COUNT
    speeds[0] = 0.0  # the physics: the propeller, and its thrust, are gone
    rpms = []
    for n in range(10):
        motors.sample(40_000 + n * 20_000, DT_S, speeds, [0.5] * ROTOR_COUNT, BUS_V)
        rpms.append(motors.reports[0].rpm)
    free_rpm = motors.unloaded_speed_radps(0.5) * RPM_PER_RADPS
    assert loaded.rpm < rpms[0] < rpms[-1] <= round(free_rpm)
    assert rpms[-1] > 0.99 * free_rpm and free_rpm > 1.1 * loaded.rpm
    lost = motors.reports[0]
    assert lost.current_a < 0.1 * loaded.current_a and lost.current_a < MotorParams().no_load_current_a
    # Commanded up (the allocator asks the dead rotor for more), it spins faster still.
    motors.sample(300_000, 1.0, speeds, [0.9] + [0.5] * 5, BUS_V)
    assert motors.reports[0].rpm == round(motors.unloaded_speed_radps(0.9) * RPM_PER_RADPS)


def test_a_dead_esc_stops_reporting_and_is_offline():
    motors = Motors(AIRFRAME, MotorParams())
    before = sampled(motors, [0.5] * ROTOR_COUNT)[5]
    motors.fail(5, FailureKind.ESC)
    motors.fail(5, FailureKind.STOP)  # a motor fails once: the first kind stays
    assert motors.kinds[5] is FailureKind.ESC
    after = sampled(motors, [0.5] * ROTOR_COUNT, samples=5, start_us=40_000)
    assert after[5] == before._replace(online=False)  # its last report, frozen
    assert after[4].timestamp_us == 120_000 and after[4].online
