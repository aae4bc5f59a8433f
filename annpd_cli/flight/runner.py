"""The per-sample heart of a flight: one control step, one setpoint and one log row per state sample.

:class:`MissionRunner` is driven by the link (``Link.sample_handler``): every new LOCAL_POSITION_NED
from the vehicle becomes an :class:`~annpd_cli.state.Estimate`, and :meth:`MissionRunner.on_sample`
runs the sample through parts with one job each:

1. the checklist before and after the mission (``flight/checklist.py``);
2. during the mission: the timed motor events (``flight/events.py``), the plan's reference and
   phase, the landing monitor on our estimate (ground contact), the status reader on what the
   vehicle says (``flight/status_reader.py``), the landing monitor on that (touchdown, the
   AUTO.LAND fallback, the geofence, the overrun: ``flight/landing.py``);
3. the control step (``flight/control_step.py``): the controller's setpoint, or an idle one,
   stamped with the sample's ``time_boot_ms`` (which the built-in vehicle's lockstep waits for);
   when its guard stops a controller that failed, the autopilot lands the vehicle (AUTO.LAND, as
   the landing fallback) or, after a hang, its offboard-loss failsafe flies it;
4. during the mission: the failure monitor (``flight/detection/``) on what the vehicle says and
   on the setpoint just sent, and the mission's response to what it finds (``flight/response.py``);
5. the log row (``flightlog.columns.flight_row``) and the view's snapshot (``flight/snapshot.py``).

Everything the runner tells the vehicle goes out just before the setpoint of a sample chosen by the
samples alone, never by the wall clock: that is what makes a lockstep flight repeatable to the bit.
The plan is the runner's (``plan``, made at t = 0 from where the vehicle stands): a response to a
failure that changes the flight replaces it, gives it to the landing monitor and the event
scheduler, and records it in meta.json (``response``). Once PX4 has taken the vehicle over
(``taken_over``: a failsafe, or anyone else's mode change) the controller no longer flies: each
sample is answered with a setpoint to hold where the vehicle is (PX4 flies none outside OFFBOARD;
the built-in vehicle's lockstep needs one per sample), and the log runs on to the first row after
the vehicle disarmed. The runner never blocks and says nothing itself; the flight task
(:mod:`annpd_cli.flight.session`) waits on its flags and reports what the checklist found.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

from pymavlink.dialects.v20 import common as mavlink

from ..control import PositionController, Setpoint
from ..flightlog import FlightLog
from ..flightlog.columns import flight_row
from ..link import Link, ModeChange
from ..mission import Mission, Plan
from ..mission.model import Land
from ..state import Estimate, Reference
from .checklist import Checklist
from .control_step import ControllerFault, ControlStep
from .detection import FailureMonitor
from .events import EventScheduler
from .landing import FALLBACK_MODE, LandingMonitor
from .limits import VehicleLimits
from .response import FailureResponder, Response
from .settings import FlightSettings
from .snapshot import FlightSnapshot, position_error_m
from .status_reader import DEFAULT_MOTORS, StatusReader

if TYPE_CHECKING:
    from .view import FlightView


@dataclass(slots=True)
class RunnerState:
    """Where the flight loop is (mission time in seconds)."""

    started: bool = False  # the mission has begun (t = 0 was a sample)
    t_s: float = -math.inf
    phase: int = 0
    finished: bool = False  # the last row is written: the first after the vehicle disarmed


class MissionRunner:
    """Per-sample control, logging, event timing and the checklist of one flight.

    Args:
        link: the link; the runner's parts send setpoints, commands and parameters on it.
        mission: the validated mission (its plan is made at t = 0, from where the vehicle stands).
        controller_factory: ``controller_factory(vehicle) -> controller`` (``reset()``,
            ``update(t_s, reference, estimate) -> Setpoint``), called with the vehicle's
            :class:`~annpd_cli.flight.limits.VehicleLimits` once its parameters are read (and set).
        settings: how the flight runs (:class:`~annpd_cli.flight.settings.FlightSettings`).
        log: a ``FlightLog`` (``write_row(values)``) or ``None``.
        view: optional callable ``view(snapshot)`` for the live display.

    Parts: ``checklist``, ``events``, ``status`` (the status reader), ``landing`` (the landing
    monitor), ``control`` (the control step), ``monitor`` (the failure monitor) and ``responder``
    (the mission's response; ``responses`` what it did); ``fallback`` is the AUTO.LAND mode change
    once the landing monitor called for it; ``taken_over`` the mode PX4 took the vehicle over in,
    ``taken_over_t_s`` when.
    """

    def __init__(
        self,
        link: Link,
        mission: Mission,
        controller_factory: Callable[[VehicleLimits], PositionController],
        settings: FlightSettings,
        log: FlightLog | None = None,
        view: FlightView | None = None,
    ) -> None:
        self.link = link
        self.mission = mission
        self.settings = settings
        self.log = log
        self.view = view
        self.state = RunnerState()
        self.plan: Plan | None = None
        self.failed_motors: set[int] = set()
        self.checklist = Checklist(link, mission, settings, controller_factory)
        self.events = EventScheduler(link.commands, self.failed_motors)
        self.status = StatusReader(link.status)
        self.monitor = FailureMonitor(link.status, link.messages)
        self.responder = FailureResponder(mission)
        self.responses: list[Response] = []
        #: What the monitor found and the mission did about it, one line each, in order (the flight task says them).
        self.failure_lines: list[str] = []
        self.taken_over: str | None = None
        self.taken_over_t_s = math.nan  # mission time (s) of the sample that saw it
        self._takeover_logged = False
        land = mission.phases[-1]
        assert isinstance(land, Land)  # the loader insists on it
        self.landing = LandingMonitor(
            mission.geofence, land.descent_mps, 1.0 / mission.rate_hz, settings.fallback_after_s, settings.overrun_s
        )
        self.control = ControlStep(link.setpoints, settings.setpoint_kind, 1.0 / mission.rate_hz)
        self.fallback: ModeChange | None = None
        self._t0_s = 0.0
        self._log_width = len(settings.log_columns)

    def go(self) -> None:
        """Let the checklist go on past the vehicle's parameters (at once unless ``wait_for_go``)."""
        self.checklist.go()

    def mission_time_s(self, t_vehicle_s: float) -> float:
        """The mission time (s) of vehicle time ``t_vehicle_s`` (s), once the mission has begun."""
        return t_vehicle_s - self._t0_s

    def on_the_ground(self) -> bool:
        """In the land phase with the vehicle down, as the vehicle says now (``LandingMonitor.on_the_ground``)."""
        return self.landing.on_the_ground(self.state.t_s, self.status.on_ground, self.link.status.armed)

    # ---------------------------------------------------------------- the sample handler
    def on_sample(self, msg: mavlink.MAVLink_local_position_ned_message) -> None:
        """Handle one LOCAL_POSITION_NED: checklist → events, reference, monitors → setpoint → log row."""
        if self.state.finished:  # the log ends at the first row after disarming, whatever the timing
            return
        attitude = self.link.messages.get("ATTITUDE_QUATERNION")
        q = (attitude.q1, attitude.q2, attitude.q3, attitude.q4) if attitude is not None else (1.0, 0.0, 0.0, 0.0)
        estimate = Estimate(msg.time_boot_ms * 1e-3, (msg.x, msg.y, msg.z), (msg.vx, msg.vy, msg.vz), q)
        tokens: list[str] = []
        self._advance_checklist(estimate)
        if self.state.started:
            t_s = estimate.t_s - self._t0_s
            reference = self._follow_mission(t_s, estimate, tokens)
            self._watch_takeover(t_s)
        else:
            t_s, reference = -math.inf, Reference(estimate.position_ned_m)
        if self.fallback is not None:
            self.fallback.poll(estimate.t_s)
        setpoint = self._control(msg.time_boot_ms, t_s, reference, estimate, tokens)
        if self.state.started and not self.landing.touched_down:
            self._watch_failures(t_s, estimate, setpoint, tokens)
        if self.taken_over is not None and not self._takeover_logged:
            self._takeover_logged = True
            tokens.append(f"px4_takeover:{self.taken_over}")
        if self.log is not None:
            self.log.write_row(self._row(msg.time_boot_ms, t_s, reference, estimate, setpoint, tokens))
        if self.view is not None:
            self.view(self._snapshot(reference, estimate, setpoint, tokens))

    def _advance_checklist(self, estimate: Estimate) -> None:
        """Before the mission, a step of the checklist (the mission begins at the sample where it
        ends); after touchdown, a step of the one after it."""
        if not self.state.started:
            if self.checklist.before_mission(estimate.t_s):
                self._begin(estimate)
        elif self.taken_over is not None:
            if not self.link.status.armed:
                self.state.finished = True  # PX4 landed it and disarmed: this row shows it
        elif self.landing.touched_down and self.checklist.after_mission(estimate.t_s):
            self.state.finished = True

    def _begin(self, estimate: Estimate) -> None:
        """Mission t = 0 is this sample: plan from where the vehicle stands, start every part."""
        checklist = self.checklist
        assert checklist.controller is not None and checklist.vehicle is not None  # the checklist made them
        plan = self.mission.plan(estimate.position_ned_m)
        self.plan = plan
        self.events.schedule(plan.events)
        self.monitor.begin(checklist.vehicle.motors or DEFAULT_MOTORS, estimate.position_ned_m[2])
        self.landing.begin(plan, estimate.position_ned_m[2])
        self.control.start(checklist.controller, checklist.vehicle.hover_thrust)
        self._t0_s = estimate.t_s
        self.state.started = True

    def _follow_mission(self, t_s: float, estimate: Estimate, tokens: list[str]) -> Reference:
        """Mission time ``t_s``: the events due, the plan's reference and phase, the monitors; the reference."""
        plan, landing = self.plan, self.landing
        assert plan is not None  # made as the mission begins
        self.state.t_s = t_s
        self.events.fire_due(t_s, tokens)
        reference = plan.reference(t_s)
        self.state.phase = plan.phase_at(t_s)
        landing.watch_ground(t_s, reference, estimate, tokens)
        landing.watch_vehicle(t_s, estimate, self.status.on_ground, self.link.status.armed, tokens)
        if landing.landing_fallback and self.fallback is None and self.taken_over is None:
            # No touchdown in time: AUTO.LAND right before this sample's setpoint, confirmed by the
            # heartbeat on vehicle time.
            self.fallback = ModeChange(self.link, FALLBACK_MODE, estimate.t_s, before_next_setpoint=True)
        return reference

    def _watch_takeover(self, t_s: float) -> None:
        """PX4 (or anyone else) took the vehicle out of OFFBOARD before touchdown: the controller
        stops from this sample. Read here, per sample, the takeover falls on the same sample of a
        lockstep flight however busy the machine; the modes annpd itself brought about (its landing
        fallback's AUTO.LAND, the offboard-loss failsafe after a hung controller) are none."""
        fault = self.control.fault
        if self.taken_over is not None or self.landing.touched_down or (fault is not None and fault.hung):
            return
        mode = self.link.status.mode
        if mode != "OFFBOARD" and not (self.fallback is not None and mode == FALLBACK_MODE):
            self.taken_over, self.taken_over_t_s = mode, t_s

    def _control(
        self, time_boot_ms: int, t_s: float, reference: Reference, estimate: Estimate, tokens: list[str]
    ) -> Setpoint | None:
        """This sample's setpoint, sent: the controller's while it flies (PID_FCU's climb-rate
        descent at the end; the guard's safe one after a fault), else an idle one (None returned
        then); nothing at all once the controller hung."""
        control, landing = self.control, self.landing
        if control.fault is not None and control.fault.hung:
            return None  # the setpoints stopped with it: the vehicle's offboard-loss failsafe flies
        if self.taken_over is not None:
            control.send_hold(time_boot_ms, estimate, reference.yaw_rad)
            return None
        if not landing.controller_flies(self.link.status.mode, control.setpoint_kind):
            control.send_idle(time_boot_ms, t_s, estimate, reference, landing)
            return None
        faulted = control.fault is not None
        setpoint = control.update(estimate.t_s, reference, estimate)
        if not faulted and control.fault is not None:
            self._controller_failed(control.fault, estimate, tokens)
        if setpoint is None:  # it hung: nothing goes out; the row says why
            fault = control.fault.reason if control.fault is not None else None
            return Setpoint(kind=control.setpoint_kind, fault=fault)
        if setpoint.kind == "position" and landing.descend_by_rate(t_s, reference, estimate, tokens):
            position, velocity = landing.rate_descent_target()
            setpoint = replace(setpoint, position_ned_m=position, velocity_ned_mps=velocity)
        control.send(time_boot_ms, setpoint, estimate)
        return setpoint

    def _controller_failed(self, fault: ControllerFault, estimate: Estimate, tokens: list[str]) -> None:
        """The controller failed at this step: the autopilot lands the vehicle where it is (AUTO.LAND
        right before this sample's setpoint), unless the step hung: then its offboard-loss failsafe."""
        tokens.append(f"controller_fault:{fault.step}")  # flightlog.columns.CONTROLLER_FAULT_EVENT
        self.landing.hand_over()
        if not fault.hung and self.fallback is None:
            self.fallback = ModeChange(self.link, FALLBACK_MODE, estimate.t_s, before_next_setpoint=True)

    # ---------------------------------------------------------------- failures
    def _watch_failures(self, t_s: float, estimate: Estimate, setpoint: Setpoint | None, tokens: list[str]) -> None:
        """The failure monitor on this sample (the setpoint just sent), and the response to what it found."""
        flying = setpoint is not None and not self.landing.ground_contact and self.taken_over is None
        attitude = setpoint is not None and setpoint.kind == "attitude"
        found = self.monitor.update(
            t_s,
            estimate,
            setpoint.thrust if attitude and setpoint is not None else None,
            setpoint.hover_thrust if attitude and setpoint is not None else None,
            flying,
            tokens,
        )
        for detection in found:
            assert self.plan is not None  # the mission has begun
            self.failure_lines.append(detection.describe())
            response = self.responder.respond(detection, self.plan, estimate.position_ned_m)
            if response is None:
                continue
            self.responses.append(response)
            self.failure_lines.append(response.describe())
            tokens.append(f"failure_response:{response.action}")
            if response.plan is not None:
                self._replan(response, response.plan)

    def _replan(self, response: Response, plan: Plan) -> None:
        """Fly ``plan`` from now on: the landing monitor and the event scheduler follow it, and
        meta.json's ``phases``, ``landing_target_ne_m`` and ``duration_s`` become its (the summary
        measures the flight against the plan it flew), the mission's kept in ``response``."""
        self.plan = plan
        self.landing.begin(plan, self.landing.ground_z_m)
        self.events.schedule(plan.events)
        if self.log is not None:  # the plan flown; the mission's beside it
            meta, site = self.log.meta, plan.landing_site_ned_m
            flown = {
                "phases": [{"type": p.type, "t_start_s": p.t_start_s, "t_end_s": p.t_end_s} for p in plan.phases],
                "landing_target_ne_m": [site[0], site[1]],
                "duration_s": plan.duration_s,
            }
            mission = {f"mission_{key}": meta.get(key) for key in flown}
            meta.update(flown)
            self.log.add_meta(
                "response",
                {"action": response.action, "t_s": response.detection.t_s, "by": response.detection.by, **mission},
            )

    # ---------------------------------------------------------------- what is recorded
    def _phase_type(self) -> str:
        phase, plan = self.state.phase, self.plan
        return plan.phases[phase - 1].type if phase and plan is not None else "preflight"

    def _row(
        self,
        time_boot_ms: int,
        t_s: float,
        reference: Reference,
        estimate: Estimate,
        setpoint: Setpoint | None,
        tokens: list[str],
    ) -> list[object]:
        state, status = self.state, self.link.status
        row = flight_row(
            time_boot_ms,
            t_s if state.started else None,
            state.phase,
            self._phase_type(),
            status.mode,
            status.armed,
            self.status.landed_state_name,
            reference,
            estimate,
            setpoint,
            self.failed_motors,
            tokens,
        )
        if self._log_width:  # the controller's own columns, after the fixed ones
            flew = setpoint is not None and self.control.fault is None
            values = getattr(self.control.controller, "last_log_values", None)  # the plug-in adapter's
            row += values if flew and values is not None else (None,) * self._log_width
        return row

    def _snapshot(
        self, reference: Reference, estimate: Estimate, setpoint: Setpoint | None, tokens: list[str]
    ) -> FlightSnapshot:
        state, plan, status = self.state, self.plan, self.link.status
        return FlightSnapshot(
            started=state.started,
            t_s=state.t_s,
            phase=state.phase,
            phase_count=len(plan.phases) if plan is not None else 0,
            phase_type=self._phase_type(),
            duration_s=plan.duration_s if plan is not None else 0.0,
            error_m=position_error_m(reference, estimate),
            mode=status.mode,
            armed=status.armed,
            failed_motors=tuple(sorted(self.failed_motors)),
            events=tuple(tokens),
            u_ann=setpoint.u_ann if setpoint is not None else None,
            alpha=setpoint.alpha if setpoint is not None else None,
            failure=self.failure_lines[-1] if self.failure_lines else None,
        )
