"""The vehicle facade: physics + environment + autopilot of the built-in Y6, one object, one clock.

This is the seam between the pure core and the MAVLink endpoint (``sim.mavlink``): the endpoint
calls ``step()`` at the pace its clock decides, forwards commands and setpoints, and streams
``telemetry()``. Everything here is deterministic: the same config and the same sequence of calls
give a bit-identical trajectory.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import ClassVar, NamedTuple

from pymavlink.dialects.v20 import common as mavlink

from sim.autopilot.autopilot import Autopilot
from sim.autopilot.events import Event
from sim.autopilot.health import MOTORS_ESCS
from sim.autopilot.modes import CommandResult, FlightMode, LandedState
from sim.autopilot.offboard import OffboardKind
from sim.autopilot.params import Parameters
from sim.autopilot.setpoints import OffboardSetpoint
from sim.environment.navigation import NavigationEstimator, SensorParams
from sim.environment.wind import WindModel, WindParams
from sim.failures import FailureSchedule, ScheduledFailure
from sim.physics.airframe import ROTOR_COUNT, AirframeParams
from sim.physics.battery import Battery, BatteryParams
from sim.physics.motors import EscReport, FailureKind, MotorParams, Motors
from sim.physics.multirotor import Multirotor
from sim.physics.rotation import Quat, Vec3

EARTH_RADIUS_M = 6378137.0  # WGS-84 equatorial radius, for the flat-earth lat/lon of the estimate
PHYSICS_DT_S = 0.002  # the physics step: a fixed 500 Hz
_STEP_US = 2000  # PHYSICS_DT_S in µs
_WIND_EVERY = 10  # turbulence filters at 50 Hz
_BATTERY_EVERY = 50  # battery at 10 Hz
_ESC_EVERY = 10  # ESC telemetry at 50 Hz, sampled just before each commander tick
ESC_SAMPLE_DT_S = _ESC_EVERY * PHYSICS_DT_S
_FAILURE_WORDS = {FailureKind.STOP: "stopped", FailureKind.PROP: "lost its propeller", FailureKind.ESC: "lost its ESC"}


@dataclass
class VehicleConfig:
    """What the command line of ``python -m sim`` configures."""

    seed: int = 1
    mass_kg: float | None = None  # None: the nominal 2.206 kg; else the real mass (params keep nominal)
    wind_speed_mps: float = 0.0
    wind_from_deg: float = 0.0
    turbulence: str = "none"  # none|light|moderate|severe (Dryden, MIL-F-8785C)
    noise: bool = True  # False: no turbulence, GPS/IMU noise or estimator lag (analytic tests)
    home_lat_deg: float = 47.397742  # PX4 SITL home
    home_lon_deg: float = 8.545594
    home_alt_m: float = 488.0
    gust_start_s: float | None = None  # optional gust window (vehicle time), added along the mean wind
    gust_duration_s: float = 0.0
    gust_speed_mps: float = 0.0
    #: PX4 parameters to boot with, {NAME: value}, over the vehicle's defaults (``--param``).
    params: dict[str, float] = field(default_factory=dict)
    #: DShot ESCs with telemetry (ESC_STATUS, ESC_INFO, the failure detector's input); False: PWM
    #: ESCs, nothing reported (``--no-esc-telemetry``).
    esc_telemetry: bool = True
    #: Unannounced motor failures, each at a vehicle time after arming (``--failure``).
    failures: tuple[ScheduledFailure, ...] = ()


class Telemetry(NamedTuple):
    """A snapshot of what the endpoint streams. Estimate fields = what PX4's EKF would publish.

    Frames: local NED (m, m/s, m/s²; origin = home), body FRD (rad/s), quaternions (w, x, y, z)
    body → NED. ``motor_outputs`` are the commands 0..1 sent to the ESCs (a motor the autopilot
    stops reads 0.0; one that failed unannounced keeps its command); ``motor_failed`` is the truth,
    which rotors give no thrust.
    Immutable. A named tuple rather than a frozen dataclass because the endpoint builds one for
    most physics steps: a frozen dataclass's ``__init__`` sets each of its 36 fields through
    ``object.__setattr__`` and cost about as much as a whole physics step.
    """

    time_us: int
    armed: bool
    mode: FlightMode
    landed_state: LandedState
    system_status: int  # MAV_STATE
    failsafe: bool
    position_ned_m: Vec3
    velocity_ned_mps: Vec3
    acceleration_ned_mps2: Vec3
    attitude_q_wxyz: Quat
    angular_rate_frd_radps: Vec3
    local_position_valid: bool
    global_position_valid: bool
    lat_deg: float
    lon_deg: float
    alt_msl_m: float
    alt_rel_m: float
    home_ned_m: Vec3
    home_lat_deg: float
    home_lon_deg: float
    home_alt_m: float
    motor_outputs: tuple[float, ...]
    motor_failed: tuple[bool, ...]
    battery_voltage_v: float
    battery_remaining_pct: float
    battery_current_a: float
    sensors_healthy: bool
    true_position_ned_m: Vec3
    true_velocity_ned_mps: Vec3
    true_attitude_q_wxyz: Quat
    attitude_setpoint_q_wxyz: Quat
    thrust_setpoint: float
    can_arm: bool  # the commander's arming checks pass now (MAV_SYS_STATUS_PREARM_CHECK)
    offboard_body_rates: bool  # OFFBOARD is flying body-rate setpoints (PX4 base_mode 129, not 145)
    hover_thrust_estimate: float  # PX4's hover_thrust_estimate (logged by PX4, not streamed), normalised
    hover_thrust_estimate_valid: bool
    esc_reports: tuple[EscReport, ...] | None  # each ESC's latest telemetry in motor order; None: PWM ESCs
    esc_counter: int  # ESC telemetry samples taken (PX4 esc_status.counter)
    motors_present: bool  # the motors/ESCs health component is present (ESC telemetry is coming)
    motors_healthy: bool  # ... and has no health failure (SYS_STATUS MOTOR_OUTPUTS health)
    health_blocks_arming: bool  # a health failure keeps the vehicle from arming (SYS_STATUS PREARM_CHECK)


_MOTOR_FAILURE_TYPES = frozenset({mavlink.FAILURE_TYPE_OK, mavlink.FAILURE_TYPE_OFF})


class Vehicle:
    """The built-in Y6 hexacopter with its PX4-like autopilot (see module docstring)."""

    PHYSICS_DT_S: ClassVar[float] = PHYSICS_DT_S

    def __init__(self, config: VehicleConfig) -> None:
        if config.mass_kg is not None and not config.mass_kg > 0.0:
            raise ValueError(f"mass_kg must be positive, not {config.mass_kg}")
        if not config.wind_speed_mps >= 0.0:
            raise ValueError(f"wind_speed_mps must be >= 0, not {config.wind_speed_mps}")
        self.config = config
        self.airframe = AirframeParams()
        # The airframe's real hover thrust is MPC_THR_HOVER's default; boot parameters come after,
        # as PX4 SITL applies PX4_PARAM_* after the airframe file.
        self.params = Parameters({"MPC_THR_HOVER": self.airframe.hover_thrust(), **config.params})
        self._physics = Multirotor(self.airframe, config.mass_kg)
        wind = WindParams(
            config.wind_speed_mps,
            config.wind_from_deg,
            config.turbulence,
            config.gust_start_s,
            config.gust_duration_s,
            config.gust_speed_mps,
        )
        if not config.noise:
            wind = dataclasses.replace(wind, turbulence="none")
        self._wind = WindModel(wind, config.seed)
        self._physics.set_wind(self._wind.wind_ned_mps)
        self._nav = NavigationEstimator(SensorParams(), config.seed, PHYSICS_DT_S, config.noise)
        self._autopilot = Autopilot(self.params, self.airframe, PHYSICS_DT_S)
        self._battery = Battery(BatteryParams())
        self._motors = Motors(self.airframe, MotorParams())
        self._failures = FailureSchedule(config.failures) if config.failures else None
        self._first_arm_us: int | None = None
        #: Lines for the vehicle's log (stderr), taken by :meth:`pop_log_lines`.
        self._log_lines: list[str] = []
        self._step = 0
        self._cos_home_lat = math.cos(math.radians(config.home_lat_deg))
        # The endpoint asks for telemetry several times per step; any input or step invalidates it.
        self._telemetry: Telemetry | None = None
        self._publish_estimate()

    # -- clock ---------------------------------------------------------------------------------------
    @property
    def time_us(self) -> int:
        """Vehicle time since boot, µs."""
        return self._step * _STEP_US

    def step(self) -> None:
        """Advance one physics step (2 ms), running every loop due at this time."""
        k = self._step
        phys = self._physics
        ap = self._autopilot
        commands = ap.update(k * _STEP_US)
        phys.set_motor_commands(commands)
        if k % _WIND_EVERY == 0:
            v = phys.velocity_ned_mps
            w = self._wind.wind_ned_mps
            airspeed = math.sqrt((v[0] - w[0]) ** 2 + (v[1] - w[1]) ** 2 + (v[2] - w[2]) ** 2)
            phys.set_wind(
                self._wind.update(k * PHYSICS_DT_S, _WIND_EVERY * PHYSICS_DT_S, -phys.position_ned_m[2], airspeed)
            )
        phys.update(PHYSICS_DT_S)
        if k % _BATTERY_EVERY == 0:
            self._battery.update(commands, _BATTERY_EVERY * PHYSICS_DT_S)
        self._step = k + 1
        self._telemetry = None
        if self._failures is not None:
            self._fail_when_due(self._failures)
        if (k + 1) % _ESC_EVERY == 0 and self.config.esc_telemetry:
            self._sample_escs(commands)
        self._nav.update(
            phys.position_ned_m, phys.velocity_ned_mps, phys.acceleration_ned_mps2, phys.attitude_q, phys.rate_frd_radps
        )
        self._publish_estimate()

    def _sample_escs(self, commands: list[float]) -> None:
        """One ESC telemetry sample (every ESC: a DShot telemetry frame) for the autopilot."""
        stopped = self._autopilot.stopped_mask
        to_escs = commands if not stopped else [0.0 if stopped & (1 << i) else c for i, c in enumerate(commands)]
        motors = self._motors
        motors.sample(
            self._step * _STEP_US, ESC_SAMPLE_DT_S, self._physics.rotor_speed_radps, to_escs, self._battery.voltage_v
        )
        self._autopilot.set_esc_reports(motors.reports)

    def _fail_when_due(self, schedule: FailureSchedule) -> None:
        """The scheduled failures due now (measured from the first arming), each once."""
        if self._first_arm_us is None:
            return
        now_us = self._step * _STEP_US
        for failure in schedule.take_due(now_us - self._first_arm_us):
            index = failure.motor - 1
            self._motors.fail(index, failure.kind)
            self._physics.set_rotor_failed(index, True)
            self._log_lines.append(
                f"sim: motor {failure.motor} {_FAILURE_WORDS[failure.kind]} (kind {failure.kind.value}) "
                f"at t={now_us / 1e6:.3f} s, {(now_us - self._first_arm_us) / 1e6:.3f} s after arming"
            )

    def pop_log_lines(self) -> list[str]:
        """Lines for the vehicle's log since the last call (a scheduled failure that happened)."""
        out, self._log_lines = self._log_lines, []
        return out

    def _publish_estimate(self) -> None:
        nav = self._nav
        self._autopilot.set_estimate(
            nav.position_ned_m,
            nav.velocity_ned_mps,
            nav.acceleration_ned_mps2,
            nav.attitude_q,
            nav.rate_frd_radps,
            nav.local_position_valid,
        )

    # -- commander -----------------------------------------------------------------------------------
    def arm(self, forced: bool = False) -> CommandResult:
        """MAV_CMD_COMPONENT_ARM_DISARM p1=1 (checks: estimate valid, landed, mode can run)."""
        self._telemetry = None
        result = self._autopilot.commander.arm(forced)
        if result == CommandResult.ACCEPTED and self._first_arm_us is None:
            self._first_arm_us = self.time_us  # scheduled failures count from here
        return result

    def disarm(self, forced: bool = False) -> CommandResult:
        """MAV_CMD_COMPONENT_ARM_DISARM p1=0; in the air only if forced."""
        self._telemetry = None
        return self._autopilot.commander.disarm(forced)

    def set_mode(self, mode: FlightMode) -> CommandResult:
        """MAV_CMD_DO_SET_MODE / SET_MODE."""
        self._telemetry = None
        return self._autopilot.commander.set_mode(mode)

    def takeoff(self, altitude_m: float | None = None) -> CommandResult:
        """MAV_CMD_NAV_TAKEOFF to ``altitude_m`` above home (None or NaN: MIS_TAKEOFF_ALT)."""
        self._telemetry = None
        return self._autopilot.commander.takeoff(altitude_m)

    def land(self) -> CommandResult:
        """MAV_CMD_NAV_LAND at the current position."""
        self._telemetry = None
        return self._autopilot.commander.land()

    def return_to_launch(self) -> CommandResult:
        """MAV_CMD_NAV_RETURN_TO_LAUNCH."""
        self._telemetry = None
        return self._autopilot.commander.return_to_launch()

    def inject_failure(self, unit: int, failure_type: int, instance: int) -> CommandResult:
        """MAV_CMD_INJECT_FAILURE: FAILURE_UNIT_SYSTEM_MOTOR, FAILURE_TYPE_OFF stops a rotor and
        FAILURE_TYPE_OK restores it; instance 1-6, 0 = all.

        DENIED when SYS_FAILURE_EN is 0 or the instance is out of range; UNSUPPORTED for other
        units or types. A stopped rotor gives zero thrust and torque; the allocation is unchanged,
        and the failure detector does not see the stop (PX4: the output is stopped on purpose).
        """
        report = self._autopilot.report
        if int(self.params.get("SYS_FAILURE_EN")) == 0:
            report.text(mavlink.MAV_SEVERITY_CRITICAL, "Failure injection disabled (SYS_FAILURE_EN = 0)")
            return CommandResult.DENIED
        if unit != mavlink.FAILURE_UNIT_SYSTEM_MOTOR or failure_type not in _MOTOR_FAILURE_TYPES:
            return CommandResult.UNSUPPORTED
        if not 0 <= instance <= ROTOR_COUNT:
            return CommandResult.DENIED
        self._telemetry = None
        indices = range(ROTOR_COUNT) if instance == 0 else (instance - 1,)
        failed = failure_type == mavlink.FAILURE_TYPE_OFF
        ap = self._autopilot
        for i in indices:
            # PX4's failure injector stops the output (motor_stop_mask): the motor's ESC is told
            # to stop, the failure detector sees NaN. A motor broken for real stays broken.
            ap.injected_stop_mask = ap.injected_stop_mask | (1 << i) if failed else ap.injected_stop_mask & ~(1 << i)
            self._physics.set_rotor_failed(i, failed or self._motors.kinds[i] is not None)
        return CommandResult.ACCEPTED

    # -- offboard ------------------------------------------------------------------------------------
    def set_offboard_setpoint(self, setpoint: OffboardSetpoint) -> None:
        """An offboard setpoint (decoded by :mod:`sim.mavlink.setpoints`): proof of life always,
        applied only in OFFBOARD (PX4 mavlink_receiver.cpp)."""
        self._telemetry = None
        self._autopilot.set_offboard_setpoint(setpoint)

    # -- state ---------------------------------------------------------------------------------------
    @property
    def state_revision(self) -> int:
        """Increments on every arm/disarm/mode/landed change (for an immediate HEARTBEAT)."""
        return self._autopilot.report.revision

    def pop_status_texts(self) -> list[tuple[int, str]]:
        """(MAV_SEVERITY, text) since the last call."""
        return self._autopilot.report.pop_texts()

    def pop_events(self) -> list[Event]:
        """The PX4 events the autopilot emitted since the last call (:mod:`sim.autopilot.events`)."""
        return self._autopilot.report.pop_events()

    def telemetry(self) -> Telemetry:
        """A snapshot of the vehicle's state (estimate, truth, setpoints, motors, battery).

        The same object is returned until the next step or input (it is immutable).
        """
        if self._telemetry is not None:
            return self._telemetry
        ap, nav, phys, cfg = self._autopilot, self._nav, self._physics, self.config
        commander, navigator = ap.commander, ap.navigator
        pos = nav.position_ned_m
        lat = cfg.home_lat_deg + math.degrees(pos[0] / EARTH_RADIUS_M)
        lon = cfg.home_lon_deg + math.degrees(pos[1] / (EARTH_RADIUS_M * self._cos_home_lat))
        stopped = ap.stopped_mask
        if commander.motors_cut:
            outputs: tuple[float, ...] = (0.0,) * ROTOR_COUNT
        elif stopped:
            outputs = tuple([0.0 if stopped & (1 << i) else c for i, c in enumerate(ap.motor_commands)])
        else:
            outputs = tuple(ap.motor_commands)
        health = commander.health
        if commander.terminated:
            status = mavlink.MAV_STATE_FLIGHT_TERMINATION
        elif commander.failsafe:
            status = mavlink.MAV_STATE_CRITICAL
        elif commander.armed:
            status = mavlink.MAV_STATE_ACTIVE
        else:
            status = mavlink.MAV_STATE_STANDBY
        valid = nav.local_position_valid
        self._telemetry = Telemetry(
            time_us=self._step * _STEP_US,
            armed=commander.armed,
            mode=commander.nav_mode,
            landed_state=commander.landed_state,
            system_status=status,
            failsafe=commander.failsafe,
            position_ned_m=pos,
            velocity_ned_mps=nav.velocity_ned_mps,
            acceleration_ned_mps2=nav.acceleration_ned_mps2,
            attitude_q_wxyz=nav.attitude_q,
            angular_rate_frd_radps=nav.rate_frd_radps,
            local_position_valid=valid,
            global_position_valid=valid,
            lat_deg=lat,
            lon_deg=lon,
            alt_msl_m=cfg.home_alt_m - pos[2],
            alt_rel_m=-pos[2],
            home_ned_m=navigator.home_ned_m,
            home_lat_deg=cfg.home_lat_deg,
            home_lon_deg=cfg.home_lon_deg,
            home_alt_m=cfg.home_alt_m,
            motor_outputs=outputs,
            motor_failed=phys.rotor_failed,
            battery_voltage_v=self._battery.voltage_v,
            battery_remaining_pct=100.0 * self._battery.remaining,
            battery_current_a=self._battery.current_a,
            sensors_healthy=True,
            true_position_ned_m=phys.position_ned_m,
            true_velocity_ned_mps=phys.velocity_ned_mps,
            true_attitude_q_wxyz=phys.attitude_q,
            attitude_setpoint_q_wxyz=navigator.attitude_sp_q,
            thrust_setpoint=navigator.thrust_sp,
            can_arm=commander.arming_check() is None,
            offboard_body_rates=commander.nav_mode == FlightMode.OFFBOARD
            and ap.offboard.kind is OffboardKind.BODY_RATES,
            hover_thrust_estimate=ap.hover_thrust_estimator.hover_thrust,
            hover_thrust_estimate_valid=ap.hover_thrust_estimator.valid,
            esc_reports=self._motors.reports if cfg.esc_telemetry else None,
            esc_counter=self._motors.counter,
            motors_present=bool(health.present & MOTORS_ESCS),
            motors_healthy=not health.error & MOTORS_ESCS,
            health_blocks_arming=health.arming_blocked != 0,
        )
        return self._telemetry
