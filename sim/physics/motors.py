"""The six motors' electrics and what their ESCs report: a first-order DC-motor model and its failures.

Each motor is a brushless outrunner on a DShot ESC with telemetry (BLHeli_32/AM32: rpm, supply
voltage, supply current and temperature). The model is the steady-state DC motor (Drela, "First
Order DC Electric Motor Model", MIT 2007): torque constant K_t = 60/(2π·KV) N·m/A, which is also
the back-EMF constant in V·s/rad; for a shaft speed Ω and a load torque Q the motor draws
I_m = Q/K_t + I_0 at V_m = K_t·Ω + R·I_m, and the ESC draws P = V_m·I_m / η from the battery,
I = P/V_bus, which is what it reports. The load is the propeller's drag torque K_τ·Ω², the same
that turns the airframe in yaw. Electrical and thermal constants are parameters with units
(docs/vehicle.md, "Motors and ESCs"); the electrical transients (milliseconds) are left out.

A motor can fail in three ways (:class:`FailureKind`), each with its telemetry: it stops though
commanded (rpm and current 0), it loses its propeller (no load: at the same duty it spins up
towards its no-load speed and draws its no-load current), or its ESC dies (the motor is no longer
driven and the ESC's telemetry stops: its last report stays, marked offline). The thrust side of
a failure is the physics' (:meth:`sim.physics.multirotor.Multirotor.set_rotor_failed`).

Pure and deterministic; :meth:`Motors.sample` runs at the ESC telemetry rate.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass
from typing import NamedTuple

from sim.physics.airframe import ROTOR_COUNT, AirframeParams

RPM_PER_RADPS = 60.0 / (2.0 * math.pi)


class FailureKind(enum.Enum):
    """How a motor fails; the value is its name on the command line (``--failure ...,kind=stop``)."""

    STOP = "stop"  #: the motor stops though commanded (seized bearing, burnt winding): no thrust, rpm 0, current 0
    PROP = "prop"  #: the propeller is lost: no thrust; rpm rises towards no-load speed, current drops to I_0
    ESC = "esc"  #: the ESC dies: no thrust, and its telemetry stops (offline)


@dataclass(frozen=True)
class MotorParams:
    """One motor and its ESC (values and their reasoning: docs/vehicle.md, "Motors and ESCs")."""

    kv_rpm_per_v: float = 1100.0  # speed constant (no-load rpm per volt)
    winding_resistance_ohm: float = 0.08  # phase-to-phase, with the ESC's switches and wires
    no_load_current_a: float = 0.7  # I_0: iron and friction losses as a current
    esc_efficiency: float = 0.95  # battery power in per motor power out
    unloaded_time_constant_s: float = 0.02  # speed lag of a motor without its propeller (rotor inertia only)
    ambient_temperature_c: float = 25.0
    esc_thermal_resistance_k_per_w: float = 3.0  # ESC temperature rise per watt it dissipates, in the downwash
    esc_thermal_time_constant_s: float = 30.0

    @property
    def torque_constant_nm_per_a(self) -> float:
        """K_t = 60/(2π·KV): torque per ampere, N·m/A, equal to the back-EMF constant in V·s/rad."""
        return 60.0 / (2.0 * math.pi * self.kv_rpm_per_v)


class EscReport(NamedTuple):
    """One ESC's latest telemetry, in motor order (PX4 ``esc_report``)."""

    timestamp_us: int  #: vehicle time of this report (it stops advancing when the ESC is gone)
    rpm: int  #: shaft speed, rpm (positive: the motor's own direction)
    voltage_v: float  #: supply voltage the ESC measures, V
    current_a: float  #: supply current the ESC draws, A
    temperature_c: float  #: ESC temperature, °C
    online: bool  #: the ESC answers (False once it is gone)


class Motors:
    """The six motors and ESCs: failures in, telemetry out.

    ``airframe`` gives the propeller load (K_τ) and the speed at full command (Ω_max); ``params``
    the motor. :meth:`fail` breaks a motor; :meth:`sample` takes one telemetry sample of every
    ESC, and :attr:`reports` holds the latest (all zero and online before the first sample).
    """

    def __init__(self, airframe: AirframeParams, params: MotorParams) -> None:
        self.params = params
        self._k_tau = airframe.k_tau_nm_per_radps2
        self._omega_max = airframe.omega_max_radps
        self._kt = params.torque_constant_nm_per_a
        self.kinds: list[FailureKind | None] = [None] * ROTOR_COUNT
        self._shaft_speed = [0.0] * ROTOR_COUNT  # at the last sample; a lost propeller's motor speeds up from it
        self._temperature_c = [params.ambient_temperature_c] * ROTOR_COUNT
        self._lag_dt_s = -1.0
        self._speed_lag = 0.0
        self._thermal_lag = 0.0
        #: Telemetry samples taken (PX4 ``esc_status.counter``, 16 bits).
        self.counter = 0
        self.reports: tuple[EscReport, ...] = tuple(
            EscReport(0, 0, 0.0, 0.0, params.ambient_temperature_c, True) for _ in range(ROTOR_COUNT)
        )

    def fail(self, index: int, kind: FailureKind) -> None:
        """Motor ``index`` (0-based) fails as ``kind``, for good; a motor fails once (the first kind stays)."""
        if self.kinds[index] is None:
            self.kinds[index] = kind

    def unloaded_speed_radps(self, command: float) -> float:
        """Shaft speed of a motor without its propeller at the duty that spins it at Ω_max·√command
        with the propeller: Ω + R·K_τ·Ω²/K_t² (the same voltage, less the resistive drop)."""
        omega = 0.0 if command <= 0.0 else self._omega_max * math.sqrt(min(1.0, command))
        return omega + self.params.winding_resistance_ohm * self._k_tau * omega * omega / (self._kt * self._kt)

    def bus_current_a(self, speed_radps: float, load_torque_nm: float, bus_voltage_v: float) -> float:
        """Supply current of an ESC driving its motor at ``speed_radps`` against ``load_torque_nm``
        from ``bus_voltage_v``; 0 for a motor at rest."""
        if speed_radps <= 0.0 or bus_voltage_v <= 0.0:
            return 0.0
        p = self.params
        motor_current_a = load_torque_nm / self._kt + p.no_load_current_a
        motor_voltage_v = self._kt * speed_radps + p.winding_resistance_ohm * motor_current_a
        return motor_voltage_v * motor_current_a / (p.esc_efficiency * bus_voltage_v)

    def sample(
        self,
        time_us: int,
        dt_s: float,
        rotor_speeds_radps: list[float],
        commands: list[float],
        bus_voltage_v: float,
    ) -> None:
        """One telemetry sample of every ESC, ``dt_s`` after the previous one.

        ``rotor_speeds_radps``: the propellers' speeds (the physics'; 0 for a failed rotor);
        ``commands``: what each ESC is told, 0..1 (0 for a motor the autopilot stops);
        ``bus_voltage_v``: the battery's voltage.
        """
        p = self.params
        if dt_s != self._lag_dt_s:
            self._lag_dt_s = dt_s
            self._speed_lag = 1.0 - math.exp(-dt_s / p.unloaded_time_constant_s)
            self._thermal_lag = 1.0 - math.exp(-dt_s / p.esc_thermal_time_constant_s)
        # ESC temperature rise per ampere drawn: R_th · (1 - η) · V_bus (its loss is (1 - η)·I·V_bus).
        heating_k_per_a = p.esc_thermal_resistance_k_per_w * (1.0 - p.esc_efficiency) * bus_voltage_v
        ambient_c = p.ambient_temperature_c
        thermal_lag = self._thermal_lag
        k_tau = self._k_tau
        reports = list(self.reports)
        for i in range(ROTOR_COUNT):
            kind = self.kinds[i]
            if kind is None:  # the common case first
                speed = rotor_speeds_radps[i]
                current = self.bus_current_a(speed, k_tau * speed * speed, bus_voltage_v)
            elif kind is FailureKind.ESC:
                if reports[i].online:
                    reports[i] = reports[i]._replace(online=False)
                continue
            elif kind is FailureKind.STOP:
                speed = 0.0
                current = 0.0
            else:  # the propeller is gone
                speed = self._shaft_speed[i]
                speed += (self.unloaded_speed_radps(commands[i]) - speed) * self._speed_lag
                current = self.bus_current_a(speed, 0.0, bus_voltage_v)
            self._shaft_speed[i] = speed
            temperature = self._temperature_c[i]
            temperature += (ambient_c + heating_k_per_a * current - temperature) * thermal_lag
            self._temperature_c[i] = temperature
            reports[i] = EscReport(time_us, round(speed * RPM_PER_RADPS), bus_voltage_v, current, temperature, True)
        self.reports = tuple(reports)
        self.counter = (self.counter + 1) & 0xFFFF
