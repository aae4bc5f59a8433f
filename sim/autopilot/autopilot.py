"""The PX4-like autopilot: the commander, the navigator and the control cascade, each at its rate.

Loop rates (with the vehicle's 2 ms steps): rate control and allocation 500 Hz, attitude control
250 Hz, navigator and position control 100 Hz, land detector and commander timers 50 Hz. What each
part does is in its own module: :mod:`~sim.autopilot.commander` (arming, modes, failsafes, landed
state), :mod:`~sim.autopilot.navigator` (what each mode flies), :mod:`~sim.autopilot.offboard`
(the latest offboard setpoint, COM_OF_LOSS_T), and the controllers
(:mod:`~sim.autopilot.position_control`, :mod:`~sim.autopilot.attitude_control`,
:mod:`~sim.autopilot.allocator`). PX4's hover-thrust estimator
(:mod:`~sim.autopilot.hover_thrust_estimator`) runs at the navigator's rate, before it; a valid
estimate goes to the position controller and the land detector, as on PX4, so MPC_THR_HOVER only
says where the estimate starts.
"""

from __future__ import annotations

import math

from sim.autopilot.allocator import Allocator
from sim.autopilot.attitude_control import AttitudeControl, AttitudeGains, RateControl, RateGains
from sim.autopilot.commander import Commander
from sim.autopilot.failure_detector import FailureDetectorParams, MotorFailureDetector
from sim.autopilot.hover_thrust_estimator import HoverThrustEstimator, HoverThrustParams
from sim.autopilot.land_detector import LandDetectorParams, z_vel_max_limit_mps
from sim.autopilot.modes import LandedState
from sim.autopilot.navigator import Navigator
from sim.autopilot.offboard import Offboard
from sim.autopilot.params import Parameters
from sim.autopilot.position_control import PositionControl, PositionGains
from sim.autopilot.setpoints import OffboardSetpoint
from sim.autopilot.state import Estimate, Report
from sim.physics.airframe import ROTOR_COUNT, AirframeParams
from sim.physics.motors import EscReport
from sim.physics.rotation import Quat, Vec3

DGYRO_CUTOFF_HZ = 30.0  # PX4 IMU_DGYRO_CUTOFF: low-pass of the differenced gyro for the rate D term
ATTITUDE_RATE_HZ = 250.0
NAVIGATOR_RATE_HZ = 100.0  # navigator and position controller
COMMANDER_RATE_HZ = 50.0  # land detector, auto-disarm, offboard-loss check
_ON_GROUND = LandedState.ON_GROUND
_NAN = math.nan
_STOPPED = [0.0] * ROTOR_COUNT  # every output at its disarmed value (flight termination)


class Autopilot:
    """Commander + navigator + PX4 control cascade for one vehicle.

    Per physics step of ``step_dt_s``: :meth:`set_estimate`, then :meth:`update` → motor
    commands (0..1). The rate loop runs every step; the slower loops every whole number of steps.
    Commands (``commander.arm``, ``commander.set_mode``, ...) and offboard setpoints
    (:meth:`set_offboard_setpoint`) may come between steps.
    """

    def __init__(self, params: Parameters, airframe: AirframeParams, step_dt_s: float) -> None:
        self.params = params
        self._dt_s = step_dt_s
        self._attitude_every = max(1, round(1.0 / (ATTITUDE_RATE_HZ * step_dt_s)))
        self._navigator_every = max(1, round(1.0 / (NAVIGATOR_RATE_HZ * step_dt_s)))
        self._commander_every = max(1, round(1.0 / (COMMANDER_RATE_HZ * step_dt_s)))
        self._navigator_dt_s = self._navigator_every * step_dt_s
        self._inv_dt_s = 1.0 / step_dt_s
        self._dgyro_alpha = step_dt_s / (step_dt_s + 1.0 / (2.0 * math.pi * DGYRO_CUTOFF_HZ))
        self._allocator = Allocator(airframe)
        self._att = AttitudeControl(AttitudeGains())
        self._rate = RateControl(RateGains())
        self._pos = PositionControl(PositionGains(), params.get("MPC_THR_HOVER"))
        #: PX4's hover-thrust estimator (its ``hover_thrust``, ``valid``, ...).
        self.hover_thrust_estimator = HoverThrustEstimator(HoverThrustParams())
        self.estimate = Estimate()
        self.report = Report()
        self.offboard = Offboard()
        self.navigator = Navigator(params, self.estimate, self.offboard, self.report, self._pos)
        self.commander = Commander(params, self.estimate, self.offboard, self.navigator, self.report, self._on_arming)
        #: PX4's actuator failure detector, fed by :meth:`set_esc_reports`.
        self.failure_detector = MotorFailureDetector()
        #: Motors the autopilot stops on purpose (bit n = motor n+1): MAV_CMD_INJECT_FAILURE motor
        #: OFF (PX4's ``motor_stop_mask``) and motors the allocator removed (CA_FAILURE_MODE 1).
        self.injected_stop_mask = 0
        self._esc_reports: tuple[EscReport, ...] | None = None
        self._esc_reports_new = False
        self._params_revision = -1
        self._apply_params()
        self._step = 0
        self._time_us = 0
        self._ang_acc: Vec3 = (0.0, 0.0, 0.0)
        self._prev_rate: Vec3 = (0.0, 0.0, 0.0)
        self.motor_commands = [0.0] * ROTOR_COUNT

    # -- inputs ------------------------------------------------------------------------------------
    def set_estimate(
        self,
        position_ned_m: Vec3,
        velocity_ned_mps: Vec3,
        acceleration_ned_mps2: Vec3,
        attitude_q: Quat,
        rate_frd_radps: Vec3,
        local_position_valid: bool,
    ) -> None:
        """The state estimate the controllers use (what PX4's EKF would publish)."""
        est = self.estimate
        est.position_ned_m = position_ned_m
        est.velocity_ned_mps = velocity_ned_mps
        est.acceleration_ned_mps2 = acceleration_ned_mps2
        est.attitude_q_wxyz = attitude_q
        est.rate_frd_radps = rate_frd_radps
        est.local_position_valid = local_position_valid

    def set_offboard_setpoint(self, setpoint: OffboardSetpoint) -> None:
        """An offboard setpoint: proof of life always, flown only in OFFBOARD (PX4 semantics)."""
        self.offboard.set(setpoint, self._time_us)

    def set_esc_reports(self, reports: tuple[EscReport, ...]) -> None:
        """A new ESC telemetry sample (PX4 ``esc_status``), in motor order; the failure detector and
        the health checks take it at the next commander tick. Never called without ESC telemetry."""
        self._esc_reports = reports
        self._esc_reports_new = True

    @property
    def stopped_mask(self) -> int:
        """Motors whose output is stopped (PX4 NaN in ``actuator_motors``): injected or removed."""
        return self.injected_stop_mask | self._allocator.removed_mask

    def detector_commands(self) -> list[float]:
        """PX4's ``actuator_motors.control``: the allocator's outputs, NaN for a stopped motor."""
        stopped = self.stopped_mask
        if not stopped:
            return self.motor_commands
        return [_NAN if stopped & (1 << i) else c for i, c in enumerate(self.motor_commands)]

    # -- the loops ---------------------------------------------------------------------------------
    def update(self, time_us: int) -> list[float]:
        """Run every loop due at ``time_us``; returns the motor commands for the next physics step."""
        self._time_us = time_us
        commander, navigator = self.commander, self.navigator
        commander.time_us = time_us
        step = self._step
        self._step = step + 1
        if step % self._commander_every == 0:
            self._apply_params()
            self._detect_motor_failures(time_us)
            commander.update()
            self._handle_motor_failures()
        if step % self._navigator_every == 0:
            self._estimate_hover_thrust(time_us)
            next_mode = navigator.update(
                commander.nav_mode, commander.armed, commander.landed, commander.ground_contact, self._navigator_dt_s
            )
            if next_mode is not None:
                commander.hand_over(next_mode)
        rate_control = self._rate
        rate_sp_direct = navigator.rate_sp_frd_radps  # set by the navigator tick above
        if rate_sp_direct is not None:
            rate_control.set_rate_setpoint(rate_sp_direct)
        elif step % self._attitude_every == 0:
            att = self._att
            att.set_attitude_setpoint(navigator.attitude_sp_q, navigator.yaw_rate_ff_radps)
            rate_control.set_rate_setpoint(att.update(self.estimate.attitude_q_wxyz))
        # Angular acceleration for the rate D term: differenced gyro, 30 Hz low-pass (IMU_DGYRO_CUTOFF).
        rx, ry, rz = rate = self.estimate.rate_frd_radps
        px, py, pz = self._prev_rate
        self._prev_rate = rate
        a = self._dgyro_alpha
        inv_dt = self._inv_dt_s
        ax, ay, az = self._ang_acc
        ax += a * ((rx - px) * inv_dt - ax)
        ay += a * ((ry - py) * inv_dt - ay)
        az += a * ((rz - pz) * inv_dt - az)
        ang_acc = self._ang_acc = (ax, ay, az)
        if not commander.armed:
            rate_control.reset_integral()
            self.motor_commands = [0.0] * ROTOR_COUNT
            return self.motor_commands
        alloc = self._allocator
        rate_control.set_saturation(alloc.saturation_positive, alloc.saturation_negative)
        torque = rate_control.update(rate, ang_acc, self._dt_s, commander.landed_state is _ON_GROUND)
        commands = self.motor_commands = alloc.update(navigator.thrust_sp, torque)
        if commander.motors_cut:
            return _STOPPED  # flight termination: every output at its disarmed value
        return commands

    def _detect_motor_failures(self, time_us: int) -> None:
        """The failure detector on a new ESC sample (PX4 runs it in Commander on each new
        ``esc_status``), and its flag and the reports for the commander's checks."""
        commander = self.commander
        reports = self._esc_reports
        if self._esc_reports_new and reports is not None:
            self._esc_reports_new = False
            self.failure_detector.update(time_us, commander.armed, reports, self.detector_commands())
        commander.motor_failure = self.failure_detector.motor_failure
        commander.esc_reports = reports

    def _handle_motor_failures(self) -> None:
        """PX4 ControlAllocator ``check_for_motor_failures``: with CA_FAILURE_MODE 1 the first motor
        the detector flags, alone, is taken out of the allocation; all come back when the flag
        clears (at disarm)."""
        alloc = self._allocator
        detector = self.failure_detector
        if int(self.params.get("CA_FAILURE_MODE")) <= 0:
            return
        if detector.motor_failure:
            mask = detector.mask
            if alloc.removed_mask == 0 and mask != 0 and mask & (mask - 1) == 0:
                alloc.remove_motor(mask.bit_length() - 1)
        elif alloc.removed_mask:
            alloc.restore_motors()

    def _estimate_hover_thrust(self, time_us: int) -> None:
        """One step of the hover-thrust estimator; a valid estimate goes to the position
        controller (``updateHoverThrust``) and the land detector, as PX4's modules take it."""
        commander, est = self.commander, self.estimate
        hte = self.hover_thrust_estimator
        hte.set_armed(commander.armed)
        hte.set_landed(commander.landed)
        hte.set_local_position(est.position_ned_m, est.velocity_ned_mps, est.acceleration_ned_mps2)
        hte.set_thrust(self._allocator.allocated_thrust if commander.armed else 0.0, est.attitude_q_wxyz)
        hte.update(time_us)
        if hte.published and hte.valid:
            self._pos.update_hover_thrust(hte.hover_thrust)
            commander.land_detector.set_hover_thrust_estimate(hte.hover_thrust, time_us)

    def _on_arming(self) -> None:
        """Fresh integrators for a new flight."""
        self._rate.reset_integral()
        self._pos.reset_integrals()

    def _apply_params(self) -> None:
        """Re-read controller gains from the parameter store (PX4 ``parameter_update``)."""
        p = self.params
        if p.revision == self._params_revision:
            return
        g = p.get
        # PX4 MulticopterLandDetector::_update_params bounds LNDMC_Z_VEL_MAX by the landing speeds
        # and writes the bound back to the parameter.
        z_vel_limit = z_vel_max_limit_mps(g("MPC_LAND_SPEED"), g("MPC_LAND_CRWL"))
        if g("LNDMC_Z_VEL_MAX") > z_vel_limit:
            p.set("LNDMC_Z_VEL_MAX", z_vel_limit)
        self._params_revision = p.revision
        self.commander.land_detector.params = LandDetectorParams(
            g("LNDMC_Z_VEL_MAX"),
            g("LNDMC_XY_VEL_MAX"),
            math.radians(g("LNDMC_ROT_MAX")),
            g("MPC_THR_MIN"),
            g("MPC_THR_HOVER"),
            g("MPC_MANTHR_MIN"),
        )
        self.hover_thrust_estimator.set_params(
            HoverThrustParams(
                g("MPC_THR_HOVER"),
                g("HTE_HT_NOISE"),
                g("HTE_ACC_GATE"),
                g("HTE_HT_ERR_INIT"),
                g("HTE_VXY_THR"),
                g("HTE_VZ_THR"),
                g("HTE_THR_RANGE"),
            )
        )
        self._allocator.desaturate = int(g("CA_METHOD")) != 0
        self.failure_detector.params = FailureDetectorParams(
            int(g("FD_ACT_EN")) != 0,
            g("FD_ACT_MOT_THR"),
            g("FD_ACT_MOT_C2T"),
            int(g("FD_ACT_MOT_TOUT")),
            g("FD_ACT_LOW_OFF"),
            g("FD_ACT_HIGH_OFF"),
        )
        self._att.set_gains(
            AttitudeGains(
                g("MC_ROLL_P"),
                g("MC_PITCH_P"),
                g("MC_YAW_P"),
                g("MC_YAW_WEIGHT"),
                math.radians(g("MC_ROLLRATE_MAX")),
                math.radians(g("MC_PITCHRATE_MAX")),
                math.radians(g("MC_YAWRATE_MAX")),
            )
        )
        self._rate.gains = RateGains(
            (g("MC_ROLLRATE_P"), g("MC_PITCHRATE_P"), g("MC_YAWRATE_P")),
            (g("MC_ROLLRATE_I"), g("MC_PITCHRATE_I"), g("MC_YAWRATE_I")),
            (g("MC_ROLLRATE_D"), g("MC_PITCHRATE_D"), g("MC_YAWRATE_D")),
            (g("MC_RR_INT_LIM"), g("MC_PR_INT_LIM"), g("MC_YR_INT_LIM")),
        )
        self._pos.gains = PositionGains(
            (g("MPC_XY_P"), g("MPC_XY_P"), g("MPC_Z_P")),
            (g("MPC_XY_VEL_P_ACC"), g("MPC_XY_VEL_P_ACC"), g("MPC_Z_VEL_P_ACC")),
            (g("MPC_XY_VEL_I_ACC"), g("MPC_XY_VEL_I_ACC"), g("MPC_Z_VEL_I_ACC")),
            (g("MPC_XY_VEL_D_ACC"), g("MPC_XY_VEL_D_ACC"), g("MPC_Z_VEL_D_ACC")),
            g("MPC_XY_VEL_MAX"),
            g("MPC_Z_VEL_MAX_UP"),
            g("MPC_Z_VEL_MAX_DN"),
            math.radians(g("MPC_TILTMAX_AIR")),
            g("MPC_THR_MIN"),
            g("MPC_THR_MAX"),
            g("MPC_THR_XY_MARG"),
        )
