"""``annpd fly``: one mission, one controller, one vehicle, as a checklist.

1. Start the built-in vehicle (no ``--connect``) or open the link to the given autopilot.
2. Wait for its heartbeat. The runner's checklist, one step per state sample: LOCAL_POSITION_NED
   at the mission's rate, read the vehicle's parameters (``flight/limits.py``: its limits, motors,
   failure injection) and those of the mission's ``[autopilot] params``. Report what the vehicle
   allows and where the mission asks more (warnings), refuse what it cannot fly (a motor it does
   not have, a parameter it does not have); on a real vehicle run the preflight checks and ask for
   confirmation.
3. Set the ``[autopilot] params`` that differ (always on the built-in vehicle, on a real one only
   with ``--set-params``, restored when the flight ends), build the controller within the
   vehicle's tilt and thrust limits, stream setpoints for 1 s of vehicle time (PX4 refuses OFFBOARD
   without them), switch to OFFBOARD and arm, each confirmed by the HEARTBEAT.
4. Fly the phases; the runner fires the timed events; touchdown comes from EXTENDED_SYS_STATE, or
   from AUTO.LAND when it has not come in time (the landing rule: ``flight/landing.py``).
5. Disarm, write ``summary.json``, stop the built-in vehicle.
Ctrl-C commands AUTO.LAND (hold when already landed) and stops streaming, and says whether the
heartbeat showed the vehicle switch; a lost heartbeat leaves the vehicle to its own failsafe. The
log is written row by row throughout.
"""

from __future__ import annotations

import dataclasses
import sys
import tempfile
from collections.abc import Callable
from contextlib import ExitStack
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from pymavlink.dialects.v20 import common as mavlink

from .. import flightlog
from ..control import GAINS_BY_CONTROLLER, ControllerGains, FcuGains, PositionController, make_controller
from ..flightlog import FlightLog
from ..link import HeartbeatLost, Link, LinkError, LinkTimeout, TransportError, change_mode
from ..link.transport import UdpInTransport
from ..mission import Mission, VehicleConfig
from .builtin_vehicle import (
    OFFBOARD_REMOTE_BASE,
    BuiltinVehicle,
    VehicleEndpoints,
    VehicleStartError,
    candidate_instances,
    vehicle_ports_free,
)
from .landing import FALLBACK_AFTER_S, FALLBACK_MODE
from .limits import VehicleLimits, attitude_limits, difference_text, hover_thrust_within
from .runner import FlightAborted, MissionRunner, VehicleMismatch
from .view import FlightView

__all__ = ["FlightAborted", "FlightInterrupted", "FlightOutcome", "FlyOptions", "VehicleMismatch", "fly"]

Say = Callable[[str], None]
"""Where one-line progress messages go."""
Confirm = Callable[[str], bool]
"""Asks a yes/no question before arming a real vehicle."""

PREFLIGHT_TIMEOUT_S = 30.0  # wall seconds from the heartbeat to armed in OFFBOARD
PARAMS_TIMEOUT_S = 20.0  # wall seconds for the vehicle's parameters (4 tries of 25 samples at PX4's 30 Hz: 3.3 s)
RESTORE_TIMEOUT_S = 2.0  # wall seconds per parameter put back after a flight
TOUCHDOWN_DISARM_TIMEOUT_S = 10.0
MIN_BATTERY_PCT = 30.0
GPS_HEALTHY_TIMEOUT_S = 30.0  # wall seconds a real vehicle gets to report its GPS healthy


class FlightInterrupted(FlightAborted):
    """Ctrl-C: the vehicle was told to land (or hold) and streaming stopped."""


@dataclass
class FlyOptions:
    """Everything ``annpd fly`` was asked to do (see ``annpd fly --help`` for each option)."""

    mission: Mission
    mission_path: Path
    controller: str = "annpd"
    connect: str | None = None
    speed: str = "1"
    instance: int | None = None
    seed: int | None = None
    log_dir: Path = Path("logs")
    yes: bool = False
    signing_key: bytes | None = None
    require_signing: bool = False
    gains: ControllerGains | None = None
    """The flown controller's gains (None: its defaults); PID_FCU's are set on the built-in vehicle."""
    command_line: list[str] = field(default_factory=lambda: list(sys.argv))
    #: Mission seconds after the plan's end without touchdown before AUTO.LAND (flight/landing.py).
    landing_fallback_after_s: float = FALLBACK_AFTER_S
    #: Further ``python -m sim`` arguments for the built-in vehicle, after the mission's (e.g.
    #: ``["--param", "MPC_THR_HOVER=0.2"]``, docs/contracts.md §2); ignored with ``connect``.
    vehicle_args: list[str] = field(default_factory=list)
    #: ``--set-params``: on a real vehicle, set the autopilot parameters that differ (and restore them).
    set_params: bool = False


@dataclass
class FlightOutcome:
    """What a flight produced."""

    log_dir: Path
    summary: dict[str, Any]


def fly(
    options: FlyOptions,
    say: Say = print,
    confirm: Confirm | None = None,
    view: FlightView | None = None,
    warn: Say | None = None,
) -> FlightOutcome:
    """Fly ``options.mission``; returns the outcome, raises :class:`FlightAborted` (or a link error).

    Args:
        say: where one-line progress messages go.
        confirm: ``confirm(question) -> bool``, asked before arming a real vehicle (unless ``yes``).
        view: the live display, called once per control step.
        warn: where warnings go, one line each (None: ``say``, prefixed ``warning:``).
    """
    warning: Say = warn if warn is not None else (lambda text: say(f"warning: {text}"))
    mission = options.mission
    seed = options.seed if options.seed is not None else mission.vehicle.seed
    builtin = options.connect is None
    with ExitStack() as stack:
        if options.connect is not None:
            # A real vehicle first: a wrong URL or a silent port makes no log folder.
            url = options.connect
            link = Link(url, signing_key=options.signing_key, require_signing=options.require_signing)
            stack.callback(link.close)
            link.wait_heartbeat(timeout_s=10.0)
        log = FlightLog.create(
            options.log_dir, mission.name, options.controller, seed, meta=_log_meta(options, builtin)
        )
        stack.callback(log.close)
        if builtin:
            link, vehicle, endpoints = _start_builtin_vehicle(options, seed, log)
            stack.callback(link.close)
            stack.callback(vehicle.stop)
            instance = "ephemeral ports" if endpoints.instance is None else f"instance {endpoints.instance}"
            say(
                f"built-in vehicle: {instance}, sysid {endpoints.sysid}, offboard port {endpoints.offboard_port}, "
                f"ground-station port {endpoints.gcs_port} (annpd fail motor N --connect udpin://0.0.0.0:{endpoints.gcs_port})"
            )
            url = str(link.url)
        else:
            link.set_packet_hook(log.tlog.write)
            if mission.vehicle != VehicleConfig():
                warning(
                    f"{options.mission_path}: [vehicle] settings apply to the built-in vehicle only; ignored on {url}"
                )
        # Answer every state sample from the very first one: a lockstepping vehicle then advances
        # only with us, from t = 0; the runner's checklist does the rest at sample-chosen instants.
        runner = MissionRunner(
            link,
            mission,
            _controller_factory(options, seed),
            "position" if options.controller == "fcu" else "attitude",
            log=log,
            view=view,
            quiet_streams=builtin,
            wait_for_go=not builtin,
            fallback_after_s=options.landing_fallback_after_s,
            autopilot_params=dict(mission.autopilot_params),
            set_params=builtin or options.set_params,
            builtin=builtin,
        )
        link.sample_handler = runner.on_sample
        try:
            try:
                _fly_mission(link, runner, options, builtin, url, say, warning, confirm)
            finally:
                link.sample_handler = None
                if not builtin:  # however the flight ended, while the log still records the link
                    _restore_params(link, runner, say, warning)
        except BaseException:
            _summarise_cut_short(log)
            raise
        if builtin:
            vehicle.terminate()  # done with it: it stops while the summary is computed
        log.flush()  # the summary reads every row back
        summary = flightlog.build_summary(log.path, rows=log.rows_written())
        log.finish(summary)
        return FlightOutcome(log_dir=log.path, summary=summary)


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
    status = link.wait_heartbeat(timeout_s=20.0 if builtin else 10.0)
    if status.autopilot != mavlink.MAV_AUTOPILOT_PX4:
        raise FlightAborted(
            f"the autopilot on {url} is not PX4 (MAV_AUTOPILOT {status.autopilot}); annpd flies PX4 only"
        )
    if builtin:
        _report_vehicle(link, runner, options, builtin, say, warn)
    else:
        _preflight_real_vehicle(link, runner, mission, options, say, warn, confirm)
        runner.go()
    try:
        link.wait_until(lambda: runner.state.started, PREFLIGHT_TIMEOUT_S, "the vehicle to arm in OFFBOARD")
        say(f"armed in OFFBOARD: flying {mission.name} with {options.controller}")
        _fly_to_touchdown(link, runner, say)
        link.wait_until(lambda: runner.state.finished, TOUCHDOWN_DISARM_TIMEOUT_S, "the vehicle to disarm")
    except KeyboardInterrupt:
        outcome = _land_or_hold(link, runner)
        assert runner.log is not None  # fly gives the runner its log
        raise FlightInterrupted(f"interrupted: {outcome}; log in {runner.log.path}") from None


def _controller_factory(options: FlyOptions, seed: int) -> Callable[[VehicleLimits], PositionController]:
    """The runner's ``controller_factory``: the controller for the vehicle's limits (its hover
    thrust to start from; the attitude mapping within its tilt and thrust limits)."""

    def make(vehicle: VehicleLimits) -> PositionController:
        gains = options.gains or GAINS_BY_CONTROLLER[options.controller]()
        if isinstance(gains, FcuGains):  # PX4's own position controller: its limits are its own
            return make_controller(options.controller, hover_thrust=vehicle.hover_thrust, gains=gains, seed=seed)
        attitude, _ = attitude_limits(gains.attitude, vehicle)  # checked (and warned about) at connect
        return make_controller(
            options.controller,
            hover_thrust=hover_thrust_within(vehicle, attitude),
            gains=dataclasses.replace(gains, attitude=attitude),
            seed=seed,
        )

    return make


def _report_vehicle(link: Link, runner: MissionRunner, options: FlyOptions, builtin: bool, say: Say, warn: Say) -> None:
    """Wait for the vehicle's parameters (the runner reads them), then say what it allows, warn
    where the mission asks more, and list the autopilot parameters that differ and what becomes
    of them. Raises :class:`VehicleMismatch` (from the runner) for what the vehicle cannot fly."""
    link.wait_until(lambda: runner.state.params_read, PARAMS_TIMEOUT_S, "the vehicle's parameters")
    vehicle, mission = runner.vehicle, options.mission
    assert vehicle is not None  # params_read
    say(f"vehicle: {vehicle.describe()}")
    if vehicle.assumed:
        warn(f"the vehicle gave no {', '.join(vehicle.assumed)}: PX4's default assumed")
    for name, wanted, actual in runner.differences:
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
    for text in runner.warnings:
        warn(f"{options.mission_path}: {text}")
    gains = options.gains or GAINS_BY_CONTROLLER[options.controller]()
    if not isinstance(gains, FcuGains):
        try:
            _, limit_warnings = attitude_limits(gains.attitude, vehicle)
        except ValueError as exc:
            raise FlightAborted(f"{exc}: nothing was armed") from None
        for text in limit_warnings:
            warn(text)


def _restore_params(link: Link, runner: MissionRunner, say: Say, warn: Say) -> None:
    """After a flight on a real vehicle: put back every parameter ``--set-params`` changed, last
    first; the link may be gone, so each gets one short try and the rest are named."""
    pending = list(reversed(runner.changed_params))
    restored = []
    while pending:
        name, value = pending[0]
        try:
            link.set_param(name, value, timeout_s=RESTORE_TIMEOUT_S)
        except (HeartbeatLost, LinkTimeout, TransportError) as exc:
            left = ", ".join(f"{n} = {v:g}" for n, v in pending)
            warn(f"could not restore the vehicle's parameters ({exc}): set {left} again by hand")
            return
        restored.append(f"{name} = {value:g}")
        pending.pop(0)
    if restored:
        say(f"restored the vehicle's parameters: {', '.join(restored)}")


def _summarise_cut_short(log: FlightLog) -> None:
    """A flight that ended early still gets its summary.json (``completed`` false), if the rows allow."""
    try:
        log.flush()
        log.finish(flightlog.build_summary(log.path))
    except (OSError, ValueError, KeyError):
        log.close()  # nothing to summarise yet: the rows stay, ``annpd report`` can try later


def _log_meta(options: FlyOptions, builtin: bool) -> dict[str, Any]:
    """What the log records before the first row: the plan as seen from home (the phases' times do
    not depend on where exactly the vehicle stands at t = 0)."""
    plan = options.mission.plan((0.0, 0.0, 0.0))
    site = plan.landing_site_ned_m
    return {
        "mission_path": str(options.mission_path),
        "vehicle": "builtin" if builtin else options.connect,
        "speed": options.speed if builtin else "1",
        "rate_hz": options.mission.rate_hz,
        "landing_target_ne_m": [site[0], site[1]] if site is not None else None,
        "failure_plan": [
            {"type": "motor_restore" if e.restore else "motor_failure", "motor": e.motor, "t_s": e.t_s}
            for e in plan.events
        ],
        "phases": [{"type": p.type, "t_start_s": p.t_start_s, "t_end_s": p.t_end_s} for p in plan.phases],
        "duration_s": plan.duration_s,
        # Every gain the flight used, defaults included, so a log says how it was flown.
        "controller_gains": dataclasses.asdict(options.gains or GAINS_BY_CONTROLLER[options.controller]()),
        "command_line": options.command_line,
    }


def _start_builtin_vehicle(
    options: FlyOptions, seed: int, log: FlightLog
) -> tuple[Link, BuiltinVehicle, VehicleEndpoints]:
    """Claim an instance by binding its client port first (race-free), then start the vehicle on it."""
    for instance in candidate_instances(options.instance):
        if instance is not None and not vehicle_ports_free(instance):
            continue
        port = 0 if instance is None else OFFBOARD_REMOTE_BASE + instance
        try:
            link = Link(
                f"udpin://127.0.0.1:{port}",
                packet_hook=log.tlog.write,
                signing_key=options.signing_key,
                require_signing=options.require_signing,
            )
        except TransportError:
            continue
        vehicle_args = options.mission.vehicle_args(seed) + options.vehicle_args + _boot_params(options.gains)
        with tempfile.TemporaryDirectory(prefix="annpd-key-") as key_dir:
            if options.signing_key is not None:
                # The vehicle reads the key once at start; the file (mode 0600) is gone right after.
                key_file = Path(key_dir) / "signing.key"
                key_file.touch(mode=0o600)
                key_file.write_bytes(options.signing_key)
                vehicle_args += ["--signing-key", str(key_file)]
            transport = link.transport
            assert isinstance(transport, UdpInTransport)  # the udpin:// URL above
            vehicle = BuiltinVehicle(
                instance, transport.local_port, options.speed, vehicle_args, log_path=log.path / "vehicle.log"
            )
            vehicle.spawn()
            # numpy (the networks' seeded initial weights, the summary) takes about 0.1 s to import:
            # import it now, while the vehicle starts in its own process, rather than after.
            import numpy  # noqa: F401

            try:
                endpoints = vehicle.wait_until_listening()
            except VehicleStartError:
                link.close()
                raise
        return link, vehicle, endpoints
    where = f"instance {options.instance}" if options.instance is not None else "any instance"
    raise VehicleStartError(f"cannot start the built-in vehicle on {where}: its UDP ports are in use")


def _boot_params(gains: ControllerGains | None) -> list[str]:
    """PID_FCU's gains as the built-in vehicle's boot parameters (``python -m sim --param NAME=VALUE``)."""
    if not isinstance(gains, FcuGains):
        return []
    return [arg for name, value in gains.px4_params().items() for arg in ("--param", f"{name}={value!r}")]


def _fly_to_touchdown(link: Link, runner: MissionRunner, say: Say) -> None:
    state = runner.state
    fallback_said = False
    while not state.touched_down:
        link.pump(0.05)
        link.check_heartbeat()
        if not link.status.armed and state.started and not runner.on_the_ground():
            raise FlightAborted(f"the vehicle disarmed in flight at t = {state.t_s:.1f} s (mode {link.status.mode})")
        fallback = runner.fallback
        if fallback is not None and not fallback_said:
            say(
                f"no touchdown {runner.fallback_after_s:g} s after the plan ended: "
                f"{FALLBACK_MODE} commanded (the landing fallback)"
            )
            fallback_said = True
        if fallback is not None and fallback.refusal is not None:
            raise FlightAborted(
                f"{fallback.refusal}, the landing fallback: it is left in {link.status.mode}"
                + (" without setpoints, to its offboard-loss failsafe" if link.status.mode == "OFFBOARD" else "")
            )
        allowed_modes = ("OFFBOARD", FALLBACK_MODE) if fallback is not None else ("OFFBOARD",)
        if link.status.mode not in allowed_modes:
            raise FlightAborted(f"the vehicle left OFFBOARD for {link.status.mode} at t = {state.t_s:.1f} s")
        if state.geofence_breached:
            raise FlightAborted(f"geofence left at t = {state.t_s:.1f} s: {_land_or_hold(link, runner)}")
        if state.overran:
            raise FlightAborted(
                f"no touchdown {runner.fallback_after_s + runner.overrun_s:g} s after the plan ended, "
                f"{runner.overrun_s:g} s after {FALLBACK_MODE}"
            )


def _land_or_hold(link: Link, runner: MissionRunner) -> str:
    """Ctrl-C or the geofence: land where it is (hold if already on the ground), stop streaming,
    never block long; returns what became of the vehicle, in words (its heartbeat's word, not the
    command's)."""
    link.sample_handler = None
    mode = "AUTO.LOITER" if runner.state.touched_down or not link.status.armed else "AUTO.LAND"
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
    question = f"Arm and fly '{mission.name}' with {options.controller} on {link.url}?"
    if not options.yes and (confirm is None or not confirm(question)):
        raise FlightAborted("not confirmed: nothing was armed")
