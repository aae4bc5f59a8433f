"""The commander: arming, mode changes and their checks, failsafes, auto-disarm, landed state.

As PX4's ``src/modules/commander/Commander.cpp`` and ``UserModeIntention.cpp``: mode changes are
always allowed disarmed; armed, the mode must be able to run (OFFBOARD needs a live offboard
signal, the position modes a valid position estimate). Arming from MAVLink always runs the checks.
The offboard-loss action is ``failsafe.cpp`` ``fromOffboardLossActParam(COM_OBL_RC_ACT)``; without
RC: 0 → POSCTL (hold position), 1 → ALTCTL, 2 → STABILIZED, 3 → AUTO.RTL, 4 → AUTO.LAND,
5 → AUTO.LOITER, 6 (terminate) and 7 → disarm at once (the vehicle falls). The fallback is latched
until the user selects a mode again (or disarms). The landed state comes from the land detector
(:mod:`~sim.autopilot.land_detector`, PX4's ``MulticopterLandDetector.cpp``), reported armed as
"Landing detected" / "Takeoff detected" (``Commander::landDetectorUpdate``); auto-disarm is
COM_DISARM_LAND after a flight ("Disarmed by landing") and COM_DISARM_PRFLT if the vehicle never
took off (``Commander::handleAutoDisarm``). The health checks (:mod:`~sim.autopilot.health`) run
here too, and the actuator-failure failsafe (:mod:`~sim.autopilot.failsafe`) acts on the failure
detector's flag, which the autopilot sets in :attr:`Commander.motor_failure` before each update.
"""

from __future__ import annotations

import math
from collections.abc import Callable

from pymavlink.dialects.v20 import common as mavlink

from sim.autopilot import events
from sim.autopilot.events import FailsafeAction, Log
from sim.autopilot.failsafe import CBRK_FLIGHTTERM_KEY, MODE_OF_ACTION, ActuatorFailsafe, Step
from sim.autopilot.health import HealthChecks
from sim.autopilot.land_detector import LandDetector, LandDetectorParams
from sim.autopilot.modes import CommandResult, FlightMode, LandedState
from sim.autopilot.navigator import Navigator
from sim.autopilot.offboard import Offboard
from sim.autopilot.params import Parameters
from sim.autopilot.state import Estimate, Report
from sim.physics.motors import EscReport

#: Modes that need a valid local position estimate.
_POSITION_MODES = frozenset(
    {
        FlightMode.POSCTL,
        FlightMode.ALTCTL,
        FlightMode.AUTO_TAKEOFF,
        FlightMode.AUTO_LOITER,
        FlightMode.AUTO_RTL,
        FlightMode.AUTO_LAND,
    }
)
#: COM_OBL_RC_ACT → the mode the offboard-loss failsafe switches to (any other value disarms).
_OFFBOARD_LOSS_MODES = {
    0: FlightMode.POSCTL,
    1: FlightMode.ALTCTL,
    2: FlightMode.STABILIZED,
    3: FlightMode.AUTO_RTL,
    4: FlightMode.AUTO_LAND,
    5: FlightMode.AUTO_LOITER,
}
_CRITICAL = mavlink.MAV_SEVERITY_CRITICAL
_INFO = mavlink.MAV_SEVERITY_INFO
_FAILSAFE_LEVELS = events.log_levels(Log.CRITICAL, Log.WARNING)  # framework.cpp notifyUser
_WARNING_LEVELS = events.log_levels(Log.WARNING)


class Commander:
    """Arming state, the user's mode and the mode flown (``nav_mode``), failsafe, landed state.

    Commands (:meth:`arm`, :meth:`set_mode`, ...) may come at any time; :meth:`update` runs the
    land detector, auto-disarm and the offboard-loss check at 50 Hz. ``time_us`` is the autopilot
    time of its latest update, set by the autopilot every step. ``on_arming`` is called on arming
    (the controllers' integrators start afresh).
    """

    def __init__(
        self,
        params: Parameters,
        estimate: Estimate,
        offboard: Offboard,
        navigator: Navigator,
        report: Report,
        on_arming: Callable[[], None],
    ) -> None:
        self._params = params
        self._est = estimate
        self._offboard = offboard
        self._navigator = navigator
        self._report = report
        self._on_arming = on_arming
        self._supported_modes = navigator.flyable_modes
        #: The land detector; the autopilot keeps its ``params`` in step with the parameters.
        self.land_detector = LandDetector(LandDetectorParams())
        self.time_us = 0
        self.armed = False
        self.user_mode = FlightMode.POSCTL  # PX4 boots in POSCTL ("Position") by default
        self.nav_mode = FlightMode.POSCTL
        self.failsafe = False
        self.landed_state = LandedState.ON_GROUND
        self._arm_time_us = 0
        self._landed_since_us: int | None = 0
        self._has_flown = False
        #: PX4's health and arming checks for the motors and ESCs.
        self.health = HealthChecks(report)
        #: Inputs the autopilot sets before each update: the failure detector's motor flag and the
        #: ESCs' latest reports (None: the vehicle has no ESC telemetry).
        self.motor_failure = False
        self.esc_reports: tuple[EscReport, ...] | None = None
        #: Flight termination (COM_ACT_FAIL_ACT 4) until disarm; ``motors_cut``: its outputs are off.
        self.terminated = False
        self.motors_cut = False
        self._motor_failure_handled = False
        self._actuator_failsafe = ActuatorFailsafe()

    @property
    def landed(self) -> bool:
        """True while the land detector says ON_GROUND."""
        return self.landed_state == LandedState.ON_GROUND

    @property
    def ground_contact(self) -> bool:
        """The land detector's first stage (the position controller then holds minimum thrust)."""
        return self.land_detector.ground_contact

    # -- checks ------------------------------------------------------------------------------------
    def offboard_signal_fresh(self) -> bool:
        """PX4 ``offboardCheck``: a setpoint within COM_OF_LOSS_T, and the estimate it needs."""
        return self._offboard.signal_fresh(
            self.time_us, self._params.get("COM_OF_LOSS_T"), self._est.local_position_valid
        )

    def _can_run(self, mode: FlightMode) -> str | None:
        """None if ``mode`` can run now, else the reason it cannot."""
        if mode == FlightMode.OFFBOARD and not self.offboard_signal_fresh():
            return "no offboard signal"
        if mode in _POSITION_MODES and not self._est.local_position_valid:
            return "no valid position estimate"
        return None

    def arming_check(self) -> str | None:
        """None if the vehicle may arm now (estimate valid, landed, the mode can run), else why not."""
        if not self._est.local_position_valid:
            return "no valid position estimate"
        if not self.landed:
            return "vehicle not landed"
        if self.health.arming_blocked:
            return "Resolve system health failures first"
        return self._can_run(self.nav_mode)

    def can_run_modes(self) -> int:
        """The modes that can run now as PX4's ``navigation_mode_group_t`` bits (1 << nav_state)."""
        mask = 0
        for mode in self._supported_modes:
            if mode.nav_state >= 0 and self._can_run(mode) is None:
                mask |= 1 << mode.nav_state
        return mask

    # -- commands ----------------------------------------------------------------------------------
    def arm(self, forced: bool = False) -> CommandResult:
        """Arm (MAV_CMD_COMPONENT_ARM_DISARM p1=1). MAVLink arming always runs the checks (PX4)."""
        del forced  # PX4: arming from MAVLink runs every check, forced or not
        if self.armed:
            return CommandResult.ACCEPTED
        self._run_health_checks(force=True)  # PX4 reports the checks on an arming request
        reason = self.arming_check()
        if reason is not None:
            self._report.text(_CRITICAL, f"Arming denied: {reason}")
            return CommandResult.TEMPORARILY_REJECTED
        self.armed = True
        self._arm_time_us = self.time_us
        self._has_flown = False
        self._on_arming()
        self._navigator.enter(self.nav_mode, self.armed)
        self._report.text(_INFO, "Armed by external command")
        self._report.changed()
        return CommandResult.ACCEPTED

    def disarm(self, forced: bool = False) -> CommandResult:
        """Disarm (p1=0); in the air only when forced (p2=21196), as PX4."""
        if not self.armed:
            return CommandResult.ACCEPTED
        if not forced and not self.landed:
            self._report.text(_CRITICAL, "Disarming denied: not landed")
            return CommandResult.TEMPORARILY_REJECTED
        self._disarm("Disarmed by external command")
        return CommandResult.ACCEPTED

    def set_mode(self, mode: FlightMode) -> CommandResult:
        """MAV_CMD_DO_SET_MODE: always accepted disarmed; armed, the mode must be able to run.

        AUTO.TAKEOFF selected this way climbs to MIS_TAKEOFF_ALT.
        """
        return self._change_mode(mode, None)

    def takeoff(self, altitude_m: float | None = None) -> CommandResult:
        """MAV_CMD_NAV_TAKEOFF: AUTO.TAKEOFF to ``altitude_m`` above home (None or NaN: MIS_TAKEOFF_ALT)."""
        return _accepted_or_rejected(self._change_mode(FlightMode.AUTO_TAKEOFF, altitude_m))

    def land(self) -> CommandResult:
        """MAV_CMD_NAV_LAND: AUTO.LAND at the current position."""
        return _accepted_or_rejected(self.set_mode(FlightMode.AUTO_LAND))

    def return_to_launch(self) -> CommandResult:
        """MAV_CMD_NAV_RETURN_TO_LAUNCH: AUTO.RTL."""
        return _accepted_or_rejected(self.set_mode(FlightMode.AUTO_RTL))

    def hand_over(self, mode: FlightMode) -> None:
        """The navigator finished its mode and flies ``mode`` now (AUTO.TAKEOFF → AUTO.LOITER)."""
        self.user_mode = self.nav_mode = mode
        self._report.changed()

    def _change_mode(self, mode: FlightMode, takeoff_alt_m: float | None) -> CommandResult:
        if mode not in self._supported_modes:
            self._report.text(_CRITICAL, f"Mode {mode.px4_name} not supported")
            return CommandResult.UNSUPPORTED
        if self.armed:
            reason = self._can_run(mode)
            if reason is not None:
                self._report.text(_CRITICAL, f"Switching to {mode.px4_name} is currently not possible: {reason}")
                return CommandResult.TEMPORARILY_REJECTED
        self.user_mode = mode
        self.failsafe = False
        self._actuator_failsafe.cancel()  # a mode the user selects takes over from the failsafe
        if mode == FlightMode.AUTO_TAKEOFF:
            if takeoff_alt_m is None or not math.isfinite(takeoff_alt_m):
                takeoff_alt_m = self._params.get("MIS_TAKEOFF_ALT")
            self._navigator.takeoff_alt_m = float(takeoff_alt_m)
        if mode != self.nav_mode or mode == FlightMode.AUTO_TAKEOFF:  # a takeoff restarts from here
            self.nav_mode = mode
            self._navigator.enter(mode, self.armed)
        self._report.changed()
        return CommandResult.ACCEPTED

    def _disarm(self, text: str) -> None:
        self.armed = False
        self.failsafe = False
        self.terminated = self.motors_cut = False
        self._actuator_failsafe.cancel()
        self.nav_mode = self.user_mode
        self._report.text(_INFO, text)
        self._report.changed()

    # -- the 50 Hz loop ----------------------------------------------------------------------------
    def update(self) -> None:
        """Land detector, landed state, auto-disarm and the offboard-loss failsafe."""
        t_us = self.time_us
        est, navigator, detector = self._est, self._navigator, self.land_detector
        detector.set_armed(self.armed)
        detector.set_local_position(est.velocity_ned_mps, est.local_position_valid)
        detector.set_angular_rate(est.rate_frd_radps)
        detector.set_acceleration(est.acceleration_ned_mps2)
        detector.set_thrust(navigator.thrust_sp if self.armed else 0.0)
        detector.set_control_mode(navigator.climb_rate_control(self.nav_mode), navigator.velocity_sp_z_mps)
        detector.update(t_us)
        landed = detector.landed
        if self.armed and landed != self.landed:
            self._report.text(_INFO, "Landing detected" if landed else "Takeoff detected")
        if landed:
            state = LandedState.ON_GROUND
        elif self.nav_mode == FlightMode.AUTO_TAKEOFF:
            state = LandedState.TAKEOFF
        elif self._navigator.landing(self.nav_mode):
            state = LandedState.LANDING
        else:
            state = LandedState.IN_AIR
        if state != self.landed_state:
            if state == LandedState.ON_GROUND:
                self._landed_since_us = t_us
            elif self.landed_state == LandedState.ON_GROUND:
                self._landed_since_us = None
                self._has_flown = True
            self.landed_state = state
            self._report.changed()
        self._run_health_checks(force=False)
        if not self.armed:
            self._motor_failure_handled = False
            return
        if self._auto_disarm_due(t_us):
            self._disarm("Disarmed by landing" if self._has_flown else "Disarmed by auto preflight disarming")
            return
        if self.motor_failure and not self._motor_failure_handled:
            self._motor_failure_handled = True
            self._apply_failsafe(
                self._actuator_failsafe.on_motor_failure(
                    t_us, int(self._params.get("COM_ACT_FAIL_ACT")), self._params.get("COM_FAIL_ACT_T")
                )
            )
        step = self._actuator_failsafe.update(t_us)
        if step is not None:
            self._apply_failsafe(step)
        if self.nav_mode == FlightMode.OFFBOARD and not self.offboard_signal_fresh():
            self._offboard_lost()

    def _run_health_checks(self, force: bool) -> None:
        """PX4's health checks (every 100 ms, on a change of the motor flag, or now when forced)."""
        if not (force or self.health.due(self.time_us, self.motor_failure)):
            return
        self.health.run(
            self.time_us,
            self.armed,
            self.can_run_modes(),
            self.esc_reports,
            self.motor_failure,
            int(self._params.get("COM_ARM_CHK_ESCS")) != 0,
            force,
        )

    def _apply_failsafe(self, step: Step) -> None:
        """Carry out an actuator-failure failsafe step (framework.cpp ``notifyUser``: the event of the
        user's mode and the action, and its STATUSTEXT)."""
        report = self._report
        user_mode = self.user_mode.custom_mode
        time_ms = self.time_us // 1000
        if step.action is FailsafeAction.WARN:
            report.event(events.FAILSAFE_WARN, _WARNING_LEVELS, events.failsafe_arguments(user_mode), time_ms)
            return
        if step.hold_s is not None:
            arguments = events.failsafe_arguments(user_mode, step.action, step.hold_s)
            report.event(events.FAILSAFE_HOLD, _FAILSAFE_LEVELS, arguments, time_ms)
            report.text(_CRITICAL, f"Failsafe activated: entering Hold for {step.hold_s} seconds\t")
            mode: FlightMode | None = FlightMode.AUTO_LOITER
        else:
            report.event(events.FAILSAFE, _FAILSAFE_LEVELS, events.failsafe_arguments(user_mode, step.action), time_ms)
            report.text(_CRITICAL, "Failsafe activated\t")
            mode = MODE_OF_ACTION.get(step.action)
        self.failsafe = True
        if step.action is FailsafeAction.TERMINATE:
            self.terminated = True
            self.motors_cut = int(self._params.get("CBRK_FLIGHTTERM")) != CBRK_FLIGHTTERM_KEY
        elif mode is not None and mode != self.nav_mode:
            self.nav_mode = mode
            self._navigator.enter(mode, self.armed)
        self._report.changed()

    def _auto_disarm_due(self, t_us: int) -> bool:
        """COM_DISARM_LAND after a flight, COM_DISARM_PRFLT after arming if it never took off."""
        if self._landed_since_us is None:
            return False
        if self._has_flown:
            limit_s = self._params.get("COM_DISARM_LAND")
            since_us = self._landed_since_us
        else:
            limit_s = self._params.get("COM_DISARM_PRFLT")
            since_us = max(self._landed_since_us, self._arm_time_us)
        return limit_s > 0.0 and t_us - since_us >= limit_s * 1e6

    def _offboard_lost(self) -> None:
        """Apply COM_OBL_RC_ACT (see the module docstring for what each action does without RC)."""
        action = int(self._params.get("COM_OBL_RC_ACT"))
        self._report.text(_CRITICAL, "Failsafe activated: offboard signal lost")
        mode = _OFFBOARD_LOSS_MODES.get(action)
        if mode is None:  # 6 (terminate), 7 (disarm) and anything unknown
            self._disarm("Disarmed by offboard loss failsafe")
            return
        self.failsafe = True
        self.nav_mode = mode
        self._navigator.enter(mode, self.armed)
        self._report.changed()


def _accepted_or_rejected(result: CommandResult) -> CommandResult:
    """A NAV command's ACK: ACCEPTED, or TEMPORARILY_REJECTED whatever the mode change said."""
    return CommandResult.ACCEPTED if result == CommandResult.ACCEPTED else CommandResult.TEMPORARILY_REJECTED
