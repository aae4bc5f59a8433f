"""The flight itself, over a link that is open: from the first heartbeat to the first row after disarming.

``annpd_cli.flight.fly`` opens the log and the link (starting the built-in vehicle first), then
calls :func:`fly_mission`: the runner answers every state sample (``flight/runner.py``), while
this checklist waits on its flags: the vehicle's parameters and limits read and reported, a real
vehicle's preflight checks and confirmation, armed in OFFBOARD, the phases flown to touchdown (or
to the landing fallback), disarmed; Ctrl-C lands it (or holds it on the ground). On a real vehicle
the parameters ``--set-params`` changed are put back however the flight ended.

The controller is built once the vehicle's limits are known (``plugin.context``), and a
controller that fails in flight is the control step guard's to catch (``flight/control_step.py``):
then the flight ends landed by the autopilot (or, after a hang, in its offboard-loss failsafe)
with the fault in one line.

This module imports pymavlink, the runner and the controllers: ``fly`` imports it only once the
built-in vehicle's process is starting, so that both load at the same time.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

from pymavlink.dialects.v20 import common as mavlink

from ..control import PositionController
from ..flightlog import FlightLog
from ..link import HeartbeatLost, Link, LinkError, LinkTimeout, TransportError, change_mode
from ..mission import Mission
from ..plugin.adapters import build
from ..plugin.context import make_context, vehicle_warnings
from ..plugin.declaration import ControllerError
from .control_step import ControllerFault, StepTiming
from .errors import FlightAborted, FlightInterrupted
from .landing import FALLBACK_MODE
from .limits import VehicleLimits, difference_text
from .runner import MissionRunner
from .settings import FlightSettings
from .takeover import takeover_reason

if TYPE_CHECKING:
    from .options import Confirm, FlyOptions, Say
    from .view import FlightView

PREFLIGHT_TIMEOUT_S = 30.0  # wall seconds from the heartbeat to armed in OFFBOARD
PARAMS_TIMEOUT_S = 20.0  # wall seconds for the vehicle's parameters (4 tries of 25 samples at PX4's 30 Hz: 3.3 s)
RESTORE_TIMEOUT_S = 2.0  # wall seconds per parameter put back after a flight
TOUCHDOWN_DISARM_TIMEOUT_S = 10.0
MIN_BATTERY_PCT = 30.0
GPS_HEALTHY_TIMEOUT_S = 30.0  # wall seconds a real vehicle gets to report its GPS healthy
FAILSAFE_TIMEOUT_S = 10.0  # wall seconds after a hang for the vehicle's offboard-loss failsafe to show


def fly_mission(
    link: Link,
    log: FlightLog,
    options: FlyOptions,
    seed: int,
    builtin: bool,
    url: str,
    say: Say,
    warn: Say,
    confirm: Confirm | None,
    view: FlightView | None,
) -> None:
    """Fly ``options.mission`` over ``link`` (to the vehicle at ``url``; ``builtin``: the built-in
    one), every state sample answered and logged to ``log`` from the very first one. Raises
    :class:`FlightAborted` (:class:`FlightInterrupted` on Ctrl-C) or a link error."""
    # Answer every state sample from the very first one: a lockstepping vehicle then advances
    # only with us, from t = 0; the runner's checklist does the rest at sample-chosen instants.
    settings = FlightSettings(
        setpoint_kind=options.controller.setpoint_kind,
        log_columns=options.controller.log_columns,
        autopilot_params=dict(options.mission.autopilot_params),
        set_params=builtin or options.set_params,
        quiet_streams=builtin,
        wait_for_go=not builtin,
        builtin=builtin,
        fallback_after_s=options.landing_fallback_after_s,
    )
    factory = _controller_factory(options, seed, log.path)
    runner = MissionRunner(link, options.mission, factory, settings, log=log, view=view)
    link.sample_handler = runner.on_sample
    try:
        _fly_mission(link, runner, options, builtin, url, say, warn, confirm)
    finally:
        link.sample_handler = None
        runner.control.stop()
        _report_timing(runner.control.timing, log, warn)
        log.add_meta("detectors", runner.monitor.report())
        if not builtin:  # however the flight ended, while the log still records the link
            _restore_params(link, runner, say, warn)
    fault = runner.control.fault
    if fault is not None:
        raise FlightAborted(f"{_fault_text(fault, runner)}; the vehicle landed in {FALLBACK_MODE}; log in {log.path}")


def _fly_mission(
    link: Link,
    runner: MissionRunner,
    options: FlyOptions,
    builtin: bool,
    url: str,
    say: Say,
    warn: Say,
    confirm: Confirm | None,
) -> None:
    """From the first heartbeat to the first row after disarming."""
    mission = options.mission
    link.wait_heartbeat(timeout_s=20.0 if builtin else 10.0)
    if link.status.autopilot != mavlink.MAV_AUTOPILOT_PX4:
        raise FlightAborted(
            f"the autopilot on {url} is not PX4 (MAV_AUTOPILOT {link.status.autopilot}); annpd flies PX4 only"
        )
    if builtin:
        _report_vehicle(link, runner, options, builtin, say, warn)
    else:
        _preflight_real_vehicle(link, runner, mission, options, say, warn, confirm)
        runner.go()
    try:
        link.wait_until(lambda: runner.state.started, PREFLIGHT_TIMEOUT_S, "the vehicle to arm in OFFBOARD")
        say(f"armed in OFFBOARD: flying {mission.name} with {options.controller.name}")
        _fly_to_touchdown(link, runner, say)
        link.wait_until(lambda: runner.state.finished, TOUCHDOWN_DISARM_TIMEOUT_S, "the vehicle to disarm")
    except KeyboardInterrupt:
        outcome = _land_or_hold(link, runner)
        assert runner.log is not None  # fly gives the runner its log
        raise FlightInterrupted(f"interrupted: {outcome}; log in {runner.log.path}") from None


def _controller_factory(options: FlyOptions, seed: int, log_dir: Path) -> Callable[[VehicleLimits], PositionController]:
    """The runner's ``controller_factory``: the controller for the vehicle's limits (its hover
    thrust to start from; the limits of its attitude setpoints), given its context
    (``plugin.context``). What the controller's own code raises ends the flight before arming."""
    info = options.controller

    def make(vehicle: VehicleLimits) -> PositionController:
        gains = options.gains if options.gains is not None else info.default_gains()
        try:
            context, held = make_context(info, gains, vehicle, options.mission.rate_hz, seed, log_dir)
            return build(info, context, held)
        except ControllerError as exc:
            raise FlightAborted(f"{exc}: nothing was armed") from None
        except Exception as exc:  # noqa: BLE001 - a plug-in's constructor: anything it raises is one line
            raise FlightAborted(
                f"controller {info.name} ({info.source}) could not be built: {type(exc).__name__}: {exc}: "
                "nothing was armed"
            ) from None

    return make


def _report_vehicle(link: Link, runner: MissionRunner, options: FlyOptions, builtin: bool, say: Say, warn: Say) -> None:
    """Wait for the vehicle's parameters (the runner reads them), then say what it allows, warn
    where the mission asks more, and list the autopilot parameters that differ and what becomes
    of them. Raises :class:`VehicleMismatch` (from the runner) for what the vehicle cannot fly."""
    checklist = runner.checklist
    link.wait_until(lambda: checklist.params_read, PARAMS_TIMEOUT_S, "the vehicle's parameters")
    vehicle, mission = checklist.vehicle, options.mission
    assert vehicle is not None  # params_read
    say(f"vehicle: {vehicle.describe()}")
    if vehicle.assumed:
        warn(f"the vehicle gave no {', '.join(vehicle.assumed)}: PX4's default assumed")
    for name, wanted, actual in checklist.differences:
        if builtin:
            say(f"autopilot parameter {name}: {actual:g} -> {wanted:g} (set on the built-in vehicle)")
        elif options.set_params:
            warn(difference_text(mission, name, wanted, actual, "set for this flight, restored after it"))
        else:
            warn(
                difference_text(
                    mission, name, wanted, actual, "the flight goes on with the vehicle's value (--set-params sets it)"
                )
            )
    for text in checklist.warnings:
        warn(f"{options.mission_path}: {text}")
    gains = options.gains if options.gains is not None else options.controller.default_gains()
    try:
        limit_warnings = vehicle_warnings(gains, vehicle)
    except ValueError as exc:
        raise FlightAborted(f"{exc}: nothing was armed") from None
    for text in limit_warnings:
        warn(text)


def _restore_params(link: Link, runner: MissionRunner, say: Say, warn: Say) -> None:
    """After a flight on a real vehicle: put back every parameter ``--set-params`` changed, last
    first; the link may be gone, so each gets one short try and the rest are named."""
    pending = list(reversed(runner.checklist.changed_params))
    restored = []
    while pending:
        name, value = pending[0]
        try:
            link.params.set(name, value, timeout_s=RESTORE_TIMEOUT_S)
        except (HeartbeatLost, LinkTimeout, TransportError) as exc:
            left = ", ".join(f"{n} = {v:g}" for n, v in pending)
            warn(f"could not restore the vehicle's parameters ({exc}): set {left} again by hand")
            return
        restored.append(f"{name} = {value:g}")
        pending.pop(0)
    if restored:
        say(f"restored the vehicle's parameters: {', '.join(restored)}")


def _report_timing(timing: StepTiming, log: FlightLog, warn: Say) -> None:
    """The controller's steps against their budget: in meta.json always, a warning when any step
    took longer (the budget is the control period at real time, wall seconds)."""
    log.add_meta("control_timing", dataclasses.asdict(timing))
    if timing.over_budget:
        warn(
            f"the controller's step took longer than its budget of {timing.budget_s * 1e3:.3g} ms (the control "
            f"period at real time) at {timing.over_budget} of {timing.steps} steps, first at step "
            f"{timing.first_over_step}, at most {timing.worst_s * 1e3:.3g} ms (step {timing.worst_step})"
        )


def _fault_text(fault: ControllerFault, runner: MissionRunner) -> str:
    return f"controller fault at step {fault.step} (t = {runner.mission_time_s(fault.t_s):.2f} s): {fault.reason}"


def _watch_fault(link: Link, runner: MissionRunner, said: bool, say: Say) -> bool:
    """Say once what the guard caught; after a hang, wait for the vehicle's offboard-loss
    failsafe to show in its heartbeat and end the flight (FlightAborted). Returns whether said."""
    fault = runner.control.fault
    if fault is None:
        return said
    if not said:
        then = (
            "no setpoint since: the vehicle's offboard-loss failsafe takes over"
            if fault.hung
            else (f"{FALLBACK_MODE} commanded")
        )
        say(f"{_fault_text(fault, runner)}: {then}")
    if fault.hung:
        link.wait_until(lambda: link.status.mode != "OFFBOARD", FAILSAFE_TIMEOUT_S, "the offboard-loss failsafe")
        assert runner.log is not None  # fly gives the runner its log
        raise FlightAborted(
            f"{_fault_text(fault, runner)}: no setpoint since; the vehicle's offboard-loss failsafe took over: "
            f"it is in {link.status.mode}; log in {runner.log.path}"
        )
    return True


def _fly_to_touchdown(link: Link, runner: MissionRunner, say: Say) -> None:
    state, landing, settings = runner.state, runner.landing, runner.settings
    fallback_said = fault_said = False
    lines_said = 0
    while not landing.touched_down:
        link.pump(0.05)
        link.check_heartbeat()
        fault_said = _watch_fault(link, runner, fault_said, say)
        for line in runner.failure_lines[lines_said:]:
            say(line)
        lines_said = len(runner.failure_lines)
        if not link.status.armed and state.started and not runner.on_the_ground():
            raise FlightAborted(f"the vehicle disarmed in flight at t = {state.t_s:.1f} s (mode {link.status.mode})")
        fallback = runner.fallback
        if fallback is not None and not fallback_said and runner.control.fault is None:
            say(
                f"no touchdown {settings.fallback_after_s:g} s after the plan ended: "
                f"{FALLBACK_MODE} commanded (the landing fallback)"
            )
            fallback_said = True
        if fallback is not None and fallback.refusal is not None:
            raise FlightAborted(
                f"{fallback.refusal}, the landing fallback: it is left in {link.status.mode}"
                + (" without setpoints, to its offboard-loss failsafe" if link.status.mode == "OFFBOARD" else "")
            )
        if runner.taken_over is not None:
            _follow_takeover(link, runner, say)
        if landing.geofence_breached:
            raise FlightAborted(f"geofence left at t = {state.t_s:.1f} s: {_land_or_hold(link, runner)}")
        if landing.overran:
            raise FlightAborted(
                f"no touchdown {settings.fallback_after_s + settings.overrun_s:g} s after the plan ended, "
                f"{settings.overrun_s:g} s after {FALLBACK_MODE}"
            )


def _follow_takeover(link: Link, runner: MissionRunner, say: Say) -> None:
    """PX4 (or someone else) took the vehicle out of OFFBOARD: say who and why, stop the controller,
    log until the vehicle disarms (at most ``overrun_s`` mission seconds), then end the flight."""
    status, state, monitor = link.status, runner.state, runner.monitor
    mode, t_s = runner.taken_over, runner.taken_over_t_s

    def reason() -> str:  # what the vehicle has said by now (its texts trail its heartbeat)
        return takeover_reason(
            status.status_texts[monitor.texts_at_begin :],
            status.events[monitor.events_at_begin :],
            status.system_status,
            monitor.detections,
        )

    why = reason()
    say(f"PX4 took over at t = {t_s:.1f} s in {mode} ({why}): annpd stopped commanding, logging until it disarms")
    overrun_s = runner.settings.overrun_s
    while not state.finished and state.t_s <= t_s + overrun_s:
        link.pump(0.05)
        link.check_heartbeat()
    outcome = (
        f"it disarmed at t = {state.t_s:.1f} s"
        if state.finished
        else f"{overrun_s:g} s later it is still armed in {status.mode}, in PX4's hands"
    )
    raise FlightAborted(f"PX4 took over at t = {t_s:.1f} s in {mode} ({reason()}); {outcome}")


def _land_or_hold(link: Link, runner: MissionRunner) -> str:
    """Ctrl-C or the geofence: land where it is (hold if already on the ground), stop streaming,
    never block long; returns what became of the vehicle, in words (its heartbeat's word, not the
    command's)."""
    link.sample_handler = None
    mode = "AUTO.LOITER" if runner.landing.touched_down or not link.status.armed else "AUTO.LAND"
    try:
        change = change_mode(link, mode)
    except LinkError as exc:
        return f"could not command {mode} ({exc}): the vehicle is left to its own failsafe"
    if change.confirmed:
        return f"the vehicle is in {mode} (its heartbeat says so)"
    left = " without setpoints: its offboard-loss failsafe takes over" if link.status.mode == "OFFBOARD" else ""
    return f"{change.refusal}; it is in {link.status.mode}{left}"


def _gps_healthy(link: Link) -> bool:
    """SYS_STATUS says GPS healthy (or does not report a GPS at all, e.g. motion capture)."""
    sys_status = link.messages.get("SYS_STATUS")
    if sys_status is None:
        return False
    gps = mavlink.MAV_SYS_STATUS_SENSOR_GPS
    return not sys_status.onboard_control_sensors_present & gps or bool(sys_status.onboard_control_sensors_health & gps)


def _armable(link: Link) -> bool:
    """SYS_STATUS says the vehicle's arming checks pass in its current mode (PX4 sets the health
    bit MAV_SYS_STATUS_PREARM_CHECK then, ``streams/SYS_STATUS.hpp``; MAVSDK's ``is_armable``)."""
    sys_status = link.messages.get("SYS_STATUS")
    return sys_status is not None and bool(
        sys_status.onboard_control_sensors_health & mavlink.MAV_SYS_STATUS_PREARM_CHECK
    )


def _preflight_real_vehicle(
    link: Link,
    runner: MissionRunner,
    mission: Mission,
    options: FlyOptions,
    say: Say,
    warn: Say,
    confirm: Confirm | None,
) -> None:
    """The checks a person next to a real vehicle expects, what it allows and where the mission
    asks more, then an explicit confirmation."""
    status = link.status
    if status.armed:
        raise FlightAborted(
            f"the vehicle is already armed (mode {status.mode}); annpd takes off only from a disarmed vehicle"
        )
    link.wait_until(
        lambda: "LOCAL_POSITION_NED" in link.messages, 5.0, "a local position estimate (LOCAL_POSITION_NED)"
    )
    if not _gps_healthy(link):
        say("waiting for the vehicle's GPS to be healthy (a freshly booted PX4 takes a few seconds)")
        link.wait_until(lambda: _gps_healthy(link), GPS_HEALTHY_TIMEOUT_S, "the vehicle's GPS to be healthy")
    if not _armable(link):
        # A freshly booted PX4 refuses to arm for a few seconds ("Resolve system health failures first").
        say("waiting for the vehicle's arming checks to pass")
        link.wait_until(lambda: _armable(link), GPS_HEALTHY_TIMEOUT_S, "the vehicle's arming checks to pass")
    battery = link.messages.get("BATTERY_STATUS")
    if battery is not None and 0 <= battery.battery_remaining < MIN_BATTERY_PCT:
        raise FlightAborted(f"battery at {battery.battery_remaining} %: below {MIN_BATTERY_PCT:g} %")
    if mission.geofence.radius_m is None and mission.geofence.max_altitude_m is None:
        raise FlightAborted(f"{options.mission_path}: a real vehicle needs a [geofence] in the mission")
    lpn = link.messages["LOCAL_POSITION_NED"]
    say(
        f"vehicle sysid {link.target_system}: PX4, mode {status.mode}, at N {lpn.x:.1f} E {lpn.y:.1f} "
        f"alt {-lpn.z:.1f} m" + (f", battery {battery.battery_remaining} %" if battery is not None else "")
    )
    _report_vehicle(link, runner, options, False, say, warn)
    question = f"Arm and fly '{mission.name}' with {options.controller.name} on {link.url}?"
    if not options.yes and (confirm is None or not confirm(question)):
        raise FlightAborted("not confirmed: nothing was armed")
