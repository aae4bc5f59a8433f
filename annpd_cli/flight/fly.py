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
Steps 2-4 are ``flight/session.py``, imported while the built-in vehicle starts (both load
pymavlink and numpy, about 0.1 s each, at the same time). Ctrl-C commands AUTO.LAND (hold when
already landed) and stops streaming, and says whether the heartbeat showed the vehicle switch; a
lost heartbeat leaves the vehicle to its own failsafe. The log is written row by row throughout.
"""

from __future__ import annotations

import dataclasses
import tempfile
from contextlib import ExitStack
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .. import flightlog
from ..core import client_core
from ..flightlog import FlightLog
from ..link import TransportError
from ..link.transport import UdpInTransport
from ..mission import VehicleConfig
from .builtin_vehicle import (
    OFFBOARD_REMOTE_BASE,
    BuiltinVehicle,
    VehicleStartError,
    candidate_instances,
    vehicle_ports_free,
)
from .errors import FlightAborted, FlightInterrupted, VehicleMismatch
from .options import Confirm, FlyOptions, Say

if TYPE_CHECKING:
    from ..link import Link
    from .view import FlightView

__all__ = ["FlightAborted", "FlightInterrupted", "FlightOutcome", "FlyOptions", "VehicleMismatch", "fly"]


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
            from ..link import Link

            url = options.connect
            link = Link(url, signing_key=options.signing_key, require_signing=options.require_signing)
            stack.callback(link.close)
            link.wait_heartbeat(timeout_s=10.0)
        log = _create_log(options, seed, builtin)
        stack.callback(log.close)
        if builtin:
            link, vehicle = _start_builtin_vehicle(options, seed, log, say)
            stack.callback(link.close)
            stack.callback(vehicle.stop)
            url = str(link.url)
        else:
            link.set_packet_hook(log.tlog.write)
            if mission.vehicle != VehicleConfig():
                warning(
                    f"{options.mission_path}: [vehicle] settings apply to the built-in vehicle only; ignored on {url}"
                )
        from .session import fly_mission  # imported already while a built-in vehicle started

        try:
            fly_mission(link, log, options, seed, builtin, url, say, warning, confirm, view)
        except BaseException:
            _summarise_cut_short(log)
            raise
        if builtin:
            vehicle.terminate()  # done with it: it stops while the summary is computed
        log.flush()  # on disk before the summary (which reads flight.csv back when the rows were not kept)
        summary = flightlog.build_summary(log.path, rows=log.rows_written())
        log.finish(summary)
        return FlightOutcome(log_dir=log.path, summary=summary)


def _summarise_cut_short(log: FlightLog) -> None:
    """A flight that ended early still gets its summary.json (``completed`` false), if the rows allow."""
    try:
        log.flush()
        log.finish(flightlog.build_summary(log.path))
    except (OSError, ValueError, KeyError):
        log.close()  # nothing to summarise yet: the rows stay, ``annpd report`` can try later


def _create_log(options: FlyOptions, seed: int, builtin: bool) -> FlightLog:
    """The flight's log folder, its meta.json written and flight.csv's header with the
    controller's own columns after the fixed ones."""
    info = options.controller
    meta = _log_meta(options, builtin)
    return FlightLog.create(
        options.log_dir, options.mission.name, info.name, seed, meta=meta, controller_columns=info.log_columns
    )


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
            if e.announced
        ],
        # What the built-in vehicle was asked to fail itself (its log says when it did).
        "unannounced_failures": [
            {"motor": e.motor, "kind": e.kind, "after_arm_s": e.t_s} for e in plan.events if not e.announced
        ],
        "phases": [{"type": p.type, "t_start_s": p.t_start_s, "t_end_s": p.t_end_s} for p in plan.phases],
        "duration_s": plan.duration_s,
        # Which controller, from where, and every gain the flight used, defaults included, so a
        # log says how it was flown.
        "controller_label": options.controller.label,
        "controller_source": options.controller.source,
        "controller_gains": dataclasses.asdict(
            options.gains if options.gains is not None else options.controller.default_gains()
        ),
        "command_line": options.command_line,
        # Which core flew: the client's here, the built-in vehicle's once it reports it as it starts.
        "core": {"client": client_core(), "vehicle": None},
    }


def _start_builtin_vehicle(options: FlyOptions, seed: int, log: FlightLog, say: Say) -> tuple[Link, BuiltinVehicle]:
    """Claim an instance by binding its client port first (race-free), start the vehicle on it,
    and open the link on that port once the vehicle listens."""
    for instance in candidate_instances(options.instance):
        if instance is not None and not vehicle_ports_free(instance):
            continue
        port = 0 if instance is None else OFFBOARD_REMOTE_BASE + instance
        try:
            transport = UdpInTransport("127.0.0.1", port)
        except TransportError:
            continue
        try:
            return _start_on(transport, f"udpin://127.0.0.1:{port}", instance, options, seed, log, say)
        except BaseException:
            transport.close()
            raise
    where = f"instance {options.instance}" if options.instance is not None else "any instance"
    raise VehicleStartError(f"cannot start the built-in vehicle on {where}: its UDP ports are in use")


def _start_on(
    transport: UdpInTransport, url: str, instance: int | None, options: FlyOptions, seed: int, log: FlightLog, say: Say
) -> tuple[Link, BuiltinVehicle]:
    """Start the vehicle sending to ``transport``'s port; the link over it once the vehicle listens."""
    vehicle_args = options.mission.vehicle_args(seed) + options.vehicle_args + _boot_params(options)
    with tempfile.TemporaryDirectory(prefix="annpd-key-") as key_dir:
        if options.signing_key is not None:
            # The vehicle reads the key once at start; the file (mode 0600) is gone right after.
            key_file = Path(key_dir) / "signing.key"
            key_file.touch(mode=0o600)
            key_file.write_bytes(options.signing_key)
            vehicle_args += ["--signing-key", str(key_file)]
        vehicle = BuiltinVehicle(
            instance, transport.local_port, options.speed, vehicle_args, log_path=log.path / "vehicle.log"
        )
        vehicle.spawn()
        try:
            # The vehicle takes about 0.2 s to start (Python, numpy, pymavlink). Meanwhile the flight's
            # own modules load: the link and runner (pymavlink), the controllers' numpy.
            import numpy  # noqa: F401

            from ..link import Link
            from . import session  # noqa: F401

            endpoints = vehicle.wait_until_listening()
        except BaseException:
            vehicle.stop()
            raise
    link = Link(
        url,
        transport=transport,
        packet_hook=log.tlog.write,
        signing_key=options.signing_key,
        require_signing=options.require_signing,
    )
    log.add_meta("core", {**log.meta["core"], "vehicle": endpoints.core})
    where = "ephemeral ports" if endpoints.instance is None else f"instance {endpoints.instance}"
    say(
        f"built-in vehicle: {where}, sysid {endpoints.sysid}, offboard port {endpoints.offboard_port}, "
        f"ground-station port {endpoints.gcs_port} (annpd fail motor N --connect udpin://0.0.0.0:{endpoints.gcs_port})"
    )
    return link, vehicle


def _boot_params(options: FlyOptions) -> list[str]:
    """Gains that are PX4 parameters (PID_FCU's) as the built-in vehicle's boot parameters
    (``python -m sim --param NAME=VALUE``): those that differ from the autopilot's defaults."""
    if options.gains is None:
        return []
    params = options.controller.px4_params(options.gains)
    return [arg for name, value in params.items() for arg in ("--param", f"{name}={value!r}")]
