"""The per-sample heart of a flight: one control step, one setpoint and one log row per state sample.

:class:`MissionRunner` is driven by the link (``Link.sample_handler``): every new LOCAL_POSITION_NED
from the vehicle becomes an :class:`~annpd_cli.state.Estimate`, the mission plan gives the reference
at that instant of mission time, the controller gives the setpoint, and the setpoint goes back
stamped with the sample's ``time_boot_ms`` (which the built-in vehicle's lockstep waits for).

Everything the runner tells the vehicle goes out just before the setpoint of a sample chosen by the
samples alone, never by the wall clock: the checklist before and after the mission (stream rates,
the vehicle's parameters read and the mission's ``[autopilot] params`` set, OFFBOARD, arm, and
after touchdown disarm) is a generator advanced once per sample, each step waiting for the
previous one's answer, which a lockstepping vehicle always sends before its next sample; timed
events (motor failures) go out at the sample at which they fall due. That is what makes a lockstep
flight repeatable to the bit. Mode changes count once the HEARTBEAT shows them
(:class:`~annpd_cli.link.ModeChange`, on vehicle time); arming likewise. The runner never blocks
and says nothing itself; the flight task (:mod:`annpd_cli.flight.session`) waits on its flags and
reports what it found (``vehicle``, ``differences``, ``warnings``).
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Generator
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

from pymavlink.dialects.v20 import common as mavlink

from ..control import PositionController, Setpoint
from ..flightlog import FlightLog
from ..link import Link, ModeChange, landed_state_name, result_name
from ..mission import VEHICLE_PARAMS, Mission, MotorEvent, Plan
from ..mission.model import Land
from ..state import Estimate, Reference, Vector3
from .errors import FlightAborted, VehicleMismatch
from .landing import FALLBACK_AFTER_S, FALLBACK_MODE, rate_descent_due, rate_descent_setpoint
from .limits import VehicleLimits, mission_errors, mission_warnings, same_value

if TYPE_CHECKING:
    from .view import FlightView


# Ground contact at the end of the land phase: the reference and the estimate both within this
# height of the ground (the altitude at mission start). From then on an attitude controller stops
# flying and spools the thrust down, as PX4's own landing does once its land detector sees ground
# contact; touchdown itself is the vehicle's word (EXTENDED_SYS_STATE ON_GROUND). The whole
# landing rule, with PID_FCU's climb-rate descent and the AUTO.LAND fallback: flight/landing.py.
GROUND_CONTACT_HEIGHT_M = 0.10
# ... or, with the reference below ground, the estimate within STALLED_HEIGHT_M of it and its
# vertical speed under STALLED_SPEED_MPS for STALLED_TIME_S (the GPS bias moves the ground level).
STALLED_HEIGHT_M = 0.5
STALLED_SPEED_MPS = 0.1
STALLED_TIME_S = 0.5
SPOOL_DOWN_S = 1.0
# A failure injected by someone else (``annpd fail motor`` from another terminal) shows in the
# vehicle's STATUSTEXT: the built-in vehicle says "Failure injected: motor N off" (or "ok", or
# "all motors"). Motor outputs cannot tell a stopped rotor from one commanded to zero.
_FAILURE_TEXT = re.compile(r"Failure injected: (?:motor (\d+)|(all motors)) (off|ok)")
PREFLIGHT_STREAM_S = 1.0  # vehicle seconds of setpoints before asking for OFFBOARD (PX4 wants a stream)
PARAM_RETRY_SAMPLES = 25  # ask again for a parameter after this many samples without an answer
PARAM_TRIES = 4  # then give up: the vehicle does not have it (an older PX4 without PARAM_ERROR)
ARM_CONFIRM_S = 3.0  # vehicle seconds from the arming ACK to a heartbeat showing it (PX4: 1 Hz)
# Streams the loop never reads: turned off on the built-in vehicle, where they cost lockstep time on
# both ends (the ground-station link keeps them all).
UNREAD_STREAMS = (
    mavlink.MAVLINK_MSG_ID_ATTITUDE,
    mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT,
    mavlink.MAVLINK_MSG_ID_ODOMETRY,
)


@dataclass(slots=True)
class RunnerState:
    """What the flight task watches (all times are mission time, seconds)."""

    params_read: bool = False  # the vehicle's parameters are in: ``vehicle`` and ``differences`` are set
    started: bool = False
    t_s: float = -math.inf
    phase: int = 0
    ground_contact: bool = False
    rate_descent: bool = False  # PID_FCU descends by climb rate (flight/landing.py)
    landing_fallback: bool = False  # AUTO.LAND was commanded: no touchdown in time
    touched_down: bool = False
    geofence_breached: bool = False
    overran: bool = False
    finished: bool = False
    last_error_m: float = 0.0


class MissionRunner:
    """Per-sample control, logging, event timing and the checklist of one flight.

    Args:
        link: the link; the runner sends setpoints, commands and event commands on it.
        mission: the validated mission (its plan is made at t = 0, from where the vehicle stands).
        controller_factory: ``controller_factory(vehicle) -> controller`` (``reset()``,
            ``update(t_s, reference, estimate) -> Setpoint``), called with the vehicle's
            :class:`~annpd_cli.flight.limits.VehicleLimits` once its parameters are read (and set).
        setpoint_kind: "attitude" or "position": what the controller sends, and so what the idle
            setpoints before the mission and after touchdown are.
        log: a ``FlightLog`` (``write_row(values)``) or ``None``.
        view: optional callable ``view(runner, estimate, reference, setpoint)`` for the live display.
        quiet_streams: turn off the streams the loop does not read (the built-in vehicle).
        wait_for_go: hold the checklist after reading the vehicle's parameters until :meth:`go` (a
            real vehicle: checks and confirmation first).
        fallback_after_s: mission seconds after the plan's end without touchdown before AUTO.LAND
            is commanded (``flight/landing.py``).
        overrun_s: abort margin after the fallback, in mission seconds.
        autopilot_params: the PX4 parameters the flight needs, {name: value}: the mission's
            ``[autopilot] params`` and any more (None: the mission's).
        set_params: set those that differ on the vehicle (after :meth:`go`); else only report them.
        builtin: the vehicle is the built-in one (it stops a motor whatever CA_FAILURE_MODE says).
    """

    def __init__(
        self,
        link: Link,
        mission: Mission,
        controller_factory: Callable[[VehicleLimits], PositionController],
        setpoint_kind: str,
        log: FlightLog | None = None,
        view: FlightView | None = None,
        quiet_streams: bool = False,
        wait_for_go: bool = False,
        fallback_after_s: float = FALLBACK_AFTER_S,
        overrun_s: float = 60.0,
        autopilot_params: dict[str, float] | None = None,
        set_params: bool = False,
        builtin: bool = False,
    ) -> None:
        self.link = link
        self.mission = mission
        self.controller_factory = controller_factory
        self.setpoint_kind = setpoint_kind
        self.log = log
        self.view = view
        self.geofence = mission.geofence
        self.fallback_after_s = fallback_after_s
        self.overrun_s = overrun_s
        self.fallback: ModeChange | None = None
        self.quiet_streams = quiet_streams
        self.autopilot_params = dict(mission.autopilot_params) if autopilot_params is None else autopilot_params
        self.set_params = set_params
        self.builtin = builtin
        self.state = RunnerState()
        self.controller: PositionController | None = None
        self.plan: Plan | None = None
        self.start_position_ned_m: Vector3 = (0.0, 0.0, 0.0)
        self.failed_motors: set[int] = set()
        self.event_log: list[tuple[float, str]] = []
        #: What the vehicle allows, once its parameters are read (with the parameters to be set).
        self.vehicle: VehicleLimits | None = None
        #: The parameters read at connect, {name: value}, before anything was set.
        self.vehicle_params: dict[str, float] = {}
        #: (name, the flight's value, the vehicle's value) of each autopilot parameter that differs.
        self.differences: list[tuple[str, float, float]] = []
        #: Where the mission asks more than the vehicle allows (``limits.mission_warnings``).
        self.warnings: list[str] = []
        #: (name, the value before) of each parameter set on the vehicle, in order: what to restore.
        self.changed_params: list[tuple[str, float]] = []
        self._go = not wait_for_go
        self._checklist: Generator[None, None, None] | None = self._flight_checklist()
        self._estimate: Estimate | None = None
        self._t0_s = 0.0
        self._events: list[MotorEvent] = []
        self._ground_contact_t_s = 0.0
        self._stalled_samples = 0
        self.sample_period_s = 1.0 / mission.rate_hz
        self._last_thrust = 0.0
        self._texts_seen = 0

    def go(self) -> None:
        """Let the checklist start (it starts at once unless ``wait_for_go``)."""
        self._go = True

    # ---------------------------------------------------------------- the checklist
    def _flight_checklist(self) -> Generator[None, None, None]:
        """Before and after the mission, one step per sample: a generator the sample handler advances."""
        link = self.link
        yield from self._command(
            mavlink.MAV_CMD_SET_MESSAGE_INTERVAL,
            mavlink.MAVLINK_MSG_ID_LOCAL_POSITION_NED,
            1e6 / self.mission.rate_hz,
            what="set the LOCAL_POSITION_NED rate",
        )
        if self.quiet_streams:
            for message_id in UNREAD_STREAMS:
                yield from self._command(
                    mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, message_id, -1.0, what=f"turn off stream {message_id}"
                )
        yield from self._read_vehicle_params()
        self.state.params_read = True
        while not self._go:
            yield
        if self.set_params:
            for name, wanted, before in self.differences:
                yield from self._set_param(name, wanted, before)
        assert self.vehicle is not None  # read above
        self.controller = self.controller_factory(self.vehicle)
        for _ in range(math.ceil(PREFLIGHT_STREAM_S * self.mission.rate_hz)):
            yield
        yield from self._change_mode("OFFBOARD", "nothing was armed")
        yield from self._command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1, what="arm")
        yield from self._confirm_armed_in_offboard()
        assert self._estimate is not None  # on_sample sets it before it advances the checklist
        self._begin(self._estimate)  # mission t = 0 is this sample
        while not self.state.touched_down:
            yield
        yield from self._command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0, what="disarm")
        while link.status.armed:
            yield
        yield  # one more row, so that the log itself shows the vehicle disarmed on the ground
        self.state.finished = True

    def _command(self, command: int, *params: float, what: str) -> Generator[None, None, None]:
        texts_seen = len(self.link.status.status_texts)
        pending = self.link.send_command(command, *params, before_next_setpoint=True)
        while not pending.done:
            yield
        assert pending.result is not None  # done
        if not pending.accepted:
            raise FlightAborted(
                f"the vehicle refused to {what}: {result_name(pending.result)}{self._said_since(texts_seen)}"
            )

    def _said_since(self, texts_seen: int) -> str:
        """The vehicle's last warning text since ``texts_seen``, as `` (it said: '...')``, or ""."""
        texts = [
            text
            for severity, text in self.link.status.status_texts[texts_seen:]
            if severity <= mavlink.MAV_SEVERITY_WARNING
        ]
        return f" (it said: {texts[-1]!r})" if texts else ""

    def _now_s(self) -> float:
        """Vehicle time of the current sample (s)."""
        assert self._estimate is not None  # on_sample sets it before it advances the checklist
        return self._estimate.t_s

    def _change_mode(self, mode: str, then: str) -> Generator[None, None, None]:
        """Switch to ``mode``, confirmed by the heartbeat (``ModeChange``) on vehicle time; a
        refusal aborts the flight, its message ending in ``then`` (the state left behind)."""
        change = ModeChange(self.link, mode, self._now_s(), before_next_setpoint=True)
        while not change.poll(self._now_s()):
            yield
        if change.refusal is not None:
            raise FlightAborted(f"{change.refusal}: {then}")

    def _confirm_armed_in_offboard(self) -> Generator[None, None, None]:
        """After the arming ACK: a heartbeat must show the vehicle armed, still in OFFBOARD."""
        link, since_s = self.link, self._now_s()
        while not (link.status.armed and link.status.mode == "OFFBOARD"):
            if self._now_s() - since_s > ARM_CONFIRM_S:
                state = "armed" if link.status.armed else "disarmed"
                link.send_command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0)  # on the ground: disarm, to be sure
                raise FlightAborted(
                    f"the vehicle accepted arming, but {ARM_CONFIRM_S:g} s later its heartbeat shows it {state} in "
                    f"{link.status.mode}, not armed in OFFBOARD"
                )
            yield

    def _read_vehicle_params(self) -> Generator[None, None, None]:
        """Read ``VEHICLE_PARAMS`` and the flight's autopilot parameters (all requested at once,
        the missing ones again every ``PARAM_RETRY_SAMPLES`` samples, ``PARAM_TRIES`` times), then
        find what the vehicle allows and where the mission does not fit it.

        Raises:
            VehicleMismatch: the mission cannot fly on this vehicle (``limits.mission_errors``).
        """
        link = self.link
        names = list(dict.fromkeys([*VEHICLE_PARAMS, *self.autopilot_params]))
        missing = names
        for _ in range(PARAM_TRIES):
            for name in missing:
                link.request_param(name)
            for _ in range(PARAM_RETRY_SAMPLES):
                yield
                missing = [n for n in names if n not in link.params and n not in link.param_errors]
                if not missing:
                    break
            if not missing:
                break
        values = {name: float(link.params[name]) for name in names if name in link.params}
        self.vehicle_params = values
        heartbeat = link.messages.get("HEARTBEAT")
        heartbeat_type = heartbeat.type if heartbeat is not None else None
        absent = {name for name in self.autopilot_params if name not in values}
        read = VehicleLimits.from_params(values, heartbeat_type)
        errors = mission_errors(self.mission, read, values, link.param_types, absent)
        errors += [
            f"the vehicle has no parameter {name}"
            for name in sorted(absent - {name for name, _ in self.mission.autopilot_params})
        ]
        if errors:
            more = f" (and {len(errors) - 1} more)" if len(errors) > 1 else ""
            raise VehicleMismatch(errors[0] + more)
        self.differences = [
            (name, wanted, values[name])
            for name, wanted in self.autopilot_params.items()
            if not same_value(wanted, values[name])
        ]
        flown = dict(values)
        if self.set_params:
            flown.update((name, wanted) for name, wanted, _ in self.differences)
        self.vehicle = VehicleLimits.from_params(flown, heartbeat_type)
        self.warnings = mission_warnings(self.mission, self.vehicle, self.setpoint_kind, self.builtin)

    def _set_param(self, name: str, wanted: float, before: float) -> Generator[None, None, None]:
        """PARAM_SET ``name`` = ``wanted`` and wait for the vehicle's PARAM_VALUE saying so."""
        link = self.link
        self.changed_params.append((name, before))  # restored even if the answer is lost
        for _ in range(PARAM_TRIES):
            link.send_param_set(name, wanted, before_next_setpoint=True)
            for _ in range(PARAM_RETRY_SAMPLES):
                yield
                if name in link.params:
                    break
            if name in link.params:
                break
        if name not in link.params:
            raise FlightAborted(f"the vehicle did not answer setting {name} to {wanted:g}: nothing was armed")
        if not same_value(float(link.params[name]), wanted):
            raise FlightAborted(
                f"the vehicle kept {name} at {link.params[name]:g}, not the flight's {wanted:g}: nothing was armed"
            )

    # ---------------------------------------------------------------- the sample handler
    def on_sample(self, msg: mavlink.MAVLink_local_position_ned_message) -> None:
        """Handle one LOCAL_POSITION_NED: estimate → reference → setpoint → log row."""
        if self.state.finished:  # the log ends at the first row after disarming, whatever the timing
            return
        link = self.link
        attitude = link.messages.get("ATTITUDE_QUATERNION")
        q = (attitude.q1, attitude.q2, attitude.q3, attitude.q4) if attitude is not None else (1.0, 0.0, 0.0, 0.0)
        t_vehicle_s = msg.time_boot_ms * 1e-3
        estimate = Estimate(t_vehicle_s, (msg.x, msg.y, msg.z), (msg.vx, msg.vy, msg.vz), q)
        state = self.state
        self._estimate = estimate
        events: list[str] = []
        if self._checklist is not None:
            try:
                next(self._checklist)
            except StopIteration:
                self._checklist = None
            except BaseException:
                self._checklist = None
                raise
        if state.started:
            assert self.plan is not None  # made when the mission starts
            t_s = t_vehicle_s - self._t0_s
            state.t_s = t_s
            self._fire_due_events(t_s, events)
            reference = self.plan.reference(t_s)
            state.phase = self.plan.phase_at(t_s)
            self._check_progress(t_s, estimate, events)
        else:
            reference = Reference(estimate.position_ned_m)
            t_s = -math.inf

        if self.fallback is not None:
            self.fallback.poll(t_vehicle_s)
        # After the fallback command our setpoints stop as soon as the vehicle has left OFFBOARD.
        handed_over = state.landing_fallback and link.status.mode != "OFFBOARD"
        flying = (
            state.started
            and not state.touched_down
            and not handed_over
            and (not state.ground_contact or self.setpoint_kind == "position")
        )
        setpoint: Setpoint | None = None
        if flying:
            assert self.controller is not None  # made before the mission starts
            setpoint = self.controller.update(t_vehicle_s, reference, estimate)
            if setpoint.kind == "position" and self._descend_by_rate(t_s, reference, estimate, events):
                position, velocity = rate_descent_setpoint(self._site_ned_m(), self._land_phase().descent_mps)
                setpoint = replace(setpoint, position_ned_m=position, velocity_ned_mps=velocity)
            self._send(msg.time_boot_ms, setpoint, estimate)
            if setpoint.thrust is not None:
                self._last_thrust = setpoint.thrust
        else:
            self._send_idle(msg.time_boot_ms, t_s, estimate, reference)
        if events:
            self.event_log.extend((t_s, token) for token in events)
        if self.log is not None:
            self.log.write_row(self._row(msg.time_boot_ms, t_s, reference, estimate, setpoint, ";".join(events)))
        if self.view is not None:
            self.view(self, estimate, reference, setpoint)

    def _begin(self, estimate: Estimate) -> None:
        assert self.controller is not None  # the checklist makes it first
        self.start_position_ned_m = estimate.position_ned_m
        self.plan = self.mission.plan(estimate.position_ned_m)
        self._events = list(self.plan.events)
        self._t0_s = estimate.t_s
        self.controller.reset()
        self.state.started = True

    def _land_phase(self) -> Land:
        phase = self.mission.phases[-1]
        assert isinstance(phase, Land)  # the loader insists on it
        return phase

    def _site_ned_m(self) -> Vector3:
        assert self.plan is not None  # the mission has started
        return self.plan.landing_site_ned_m

    def _descend_by_rate(self, t_s: float, reference: Reference, estimate: Estimate, tokens: list[str]) -> bool:
        """PID_FCU's climb-rate descent (flight/landing.py), latched once due."""
        state, plan = self.state, self.plan
        assert plan is not None  # the mission has started
        if (
            not state.rate_descent
            and t_s >= plan.phases[-1].t_start_s
            and rate_descent_due(reference, estimate, plan.landing_site_ned_m, self.start_position_ned_m[2])
        ):
            state.rate_descent = True
            tokens.append("rate_descent")
        return state.rate_descent

    def _fire_due_events(self, t_s: float, tokens: list[str]) -> None:
        while self._events and self._events[0].t_s <= t_s:
            event = self._events.pop(0)
            failure_type = mavlink.FAILURE_TYPE_OK if event.restore else mavlink.FAILURE_TYPE_OFF
            self.link.send_command(
                mavlink.MAV_CMD_INJECT_FAILURE,
                mavlink.FAILURE_UNIT_SYSTEM_MOTOR,
                failure_type,
                event.motor,
                before_next_setpoint=True,
            )
            if event.restore:
                self.failed_motors.discard(event.motor)
                tokens.append(f"motor_restore:{event.motor}")
            else:
                self.failed_motors.add(event.motor)
                tokens.append(f"motor_failure:{event.motor}")

    def _check_progress(self, t_s: float, estimate: Estimate, tokens: list[str]) -> None:
        state = self.state
        plan = self.plan
        assert plan is not None  # called once the mission has started
        landing = t_s >= plan.phases[-1].t_start_s and plan.phases[-1].type == "land"
        if landing and not state.ground_contact:
            ground_z = self.start_position_ned_m[2]
            height_m = ground_z - estimate.position_ned_m[2]
            reference_down = ground_z - plan.reference(t_s).position_ned_m[2] <= GROUND_CONTACT_HEIGHT_M
            # Stopped although the reference goes on down: on the ground, whatever a drifting GPS
            # bias says the height is (the estimate's ground level moves by centimetres in a flight).
            stalled = (
                reference_down and height_m < STALLED_HEIGHT_M and abs(estimate.velocity_ned_mps[2]) < STALLED_SPEED_MPS
            )
            self._stalled_samples = self._stalled_samples + 1 if stalled else 0
            if reference_down and (
                height_m <= GROUND_CONTACT_HEIGHT_M or self._stalled_samples * self.sample_period_s >= STALLED_TIME_S
            ):
                state.ground_contact = True
                self._ground_contact_t_s = t_s
                tokens.append("ground_contact")
        self._watch_failure_texts(tokens)
        if landing and not state.touched_down and self.on_the_ground():
            state.touched_down = True
            tokens.append("touchdown")
        if not state.touched_down and not state.landing_fallback and t_s > plan.duration_s + self.fallback_after_s:
            self._command_fallback(tokens)
        if (
            self.geofence is not None
            and not state.geofence_breached
            and not self.geofence.contains(estimate.position_ned_m)
        ):
            state.geofence_breached = True
            tokens.append("geofence")
        if t_s > plan.duration_s + self.fallback_after_s + self.overrun_s:
            state.overran = True

    def _command_fallback(self, tokens: list[str]) -> None:
        """No touchdown in time: command AUTO.LAND, right before this sample's setpoint (confirmed
        by the heartbeat on vehicle time: ``fallback``)."""
        self.state.landing_fallback = True
        tokens.append(f"landing_fallback:{FALLBACK_MODE}")  # flightlog.metrics.LANDING_FALLBACK_EVENT
        self.fallback = ModeChange(self.link, FALLBACK_MODE, self._now_s(), before_next_setpoint=True)

    def on_the_ground(self) -> bool:
        """In the land phase with the vehicle down: its land detector says ON_GROUND, or it has
        disarmed itself (PX4's auto-disarm) after our ground contact."""
        plan, state = self.plan, self.state
        if plan is None or not state.started or state.t_s < plan.phases[-1].t_start_s:
            return False
        link = self.link
        return link.status.landed_state == mavlink.MAV_LANDED_STATE_ON_GROUND or (
            state.ground_contact and not link.status.armed
        )

    def _watch_failure_texts(self, tokens: list[str]) -> None:
        texts = self.link.status.status_texts
        while self._texts_seen < len(texts):
            _, text = texts[self._texts_seen]
            self._texts_seen += 1
            match = _FAILURE_TEXT.search(text)
            if match is None:
                continue
            all_motors = self.vehicle.motors if self.vehicle is not None and self.vehicle.motors else 6
            motors = range(1, all_motors + 1) if match[2] else (int(match[1]),)
            for motor in motors:
                if match[3] == "off" and motor not in self.failed_motors:
                    self.failed_motors.add(motor)
                    tokens.append(f"motor_failure:{motor}")
                elif match[3] == "ok" and motor in self.failed_motors:
                    self.failed_motors.discard(motor)
                    tokens.append(f"motor_restore:{motor}")

    # ---------------------------------------------------------------- output
    def _send(self, time_boot_ms: int, setpoint: Setpoint, estimate: Estimate) -> None:
        if setpoint.kind == "attitude":
            assert setpoint.attitude_q_wxyz is not None and setpoint.thrust is not None  # what "attitude" means
            self.link.send_attitude_target(time_boot_ms, setpoint.attitude_q_wxyz, setpoint.thrust)
        else:
            # No position (a fault before any valid reference) means "stop where you are".
            position = setpoint.position_ned_m if setpoint.position_ned_m is not None else estimate.position_ned_m
            self.link.send_position_target(time_boot_ms, position, setpoint.velocity_ned_mps, setpoint.yaw_rad)

    def _send_idle(self, time_boot_ms: int, t_s: float, estimate: Estimate, reference: Reference) -> None:
        """Not flying: before the mission, or after ground contact or touchdown."""
        if self.setpoint_kind == "position":
            target = (
                estimate.position_ned_m
                if self.state.touched_down or not self.state.started
                else reference.position_ned_m
            )
            self.link.send_position_target(time_boot_ms, target, None, reference.yaw_rad)
            return
        thrust = 0.0
        if self.state.ground_contact and not self.state.touched_down:
            thrust = self._last_thrust * max(0.0, 1.0 - (t_s - self._ground_contact_t_s) / SPOOL_DOWN_S)
        self.link.send_attitude_target(time_boot_ms, _level_q(reference.yaw_rad), thrust)

    def _row(
        self,
        time_boot_ms: int,
        t_s: float,
        reference: Reference,
        estimate: Estimate,
        setpoint: Setpoint | None,
        event: str,
    ) -> list[object]:
        rp, rv = reference.position_ned_m, reference.velocity_ned_mps
        ep, ev = estimate.position_ned_m, estimate.velocity_ned_mps
        status = self.link.status
        phase = self.state.phase if self.state.started else 0
        phase_type = self.plan.phases[phase - 1].type if phase and self.plan is not None else "preflight"
        row: list[object] = [
            time_boot_ms,
            t_s if self.state.started else None,
            phase,
            phase_type,
            status.mode,
            int(status.armed),
            landed_state_name(status.landed_state),
            rp[0],
            rp[1],
            rp[2],
            rv[0],
            rv[1],
            rv[2],
            ep[0],
            ep[1],
            ep[2],
            ev[0],
            ev[1],
            ev[2],
            rp[0] - ep[0],
            rp[1] - ep[1],
            rp[2] - ep[2],
        ]
        self.state.last_error_m = math.sqrt((rp[0] - ep[0]) ** 2 + (rp[1] - ep[1]) ** 2 + (rp[2] - ep[2]) ** 2)
        if setpoint is None:
            row += [None] * 22
        else:
            row += _triple(setpoint.u_pd) + _triple(setpoint.u_ann) + _triple(setpoint.alpha)
            row += list(setpoint.attitude_q_wxyz) if setpoint.attitude_q_wxyz is not None else [None] * 4
            row.append(setpoint.thrust)
            row += _triple(setpoint.position_ned_m) + _triple(setpoint.velocity_ned_mps)
            row += [setpoint.hover_thrust, setpoint.hover_thrust_var]
        row += [
            ";".join(str(m) for m in sorted(self.failed_motors)),
            event,
            setpoint.fault if setpoint is not None and setpoint.fault else "",
        ]
        return row


def _triple(values: Vector3 | None) -> list[float | None]:
    return list(values) if values is not None else [None, None, None]


def _level_q(yaw_rad: float) -> tuple[float, float, float, float]:
    half = 0.5 * yaw_rad
    return (math.cos(half), 0.0, 0.0, math.sin(half))
