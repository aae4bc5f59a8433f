"""``annpd fly``: its options checked and read into ``FlyOptions``, and the flight's errors whose
meaning depends on the vehicle (``fly``).

The checks that need no file come first, then the files in the order key, gains, mission, so that
the first bad one is the error.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

from annpd_cli.commands import options
from annpd_cli.commands.errors import BadInput, LinkDown

if TYPE_CHECKING:
    from annpd_cli.flight.fly import FlightOutcome, FlyOptions


def fly_options(
    mission_file: Path,
    *,
    controller: str,
    connect: str | None,
    speed: str,
    instance: int | None,
    signing_key: Path | None,
    require_signing: bool,
    gains: Path | None,
    **as_given: Any,
) -> FlyOptions:
    """``FlyOptions`` from ``annpd fly``'s values (``annpd fly --help``), each checked; ``as_given``
    are the fields that need no check (``seed``, ``log_dir``, ``yes``, ``set_params``).

    Raises:
        BadInput: a bad option, or one that does not apply (``--speed`` or ``--instance`` with
            ``--connect``; gains that are PX4 parameters, PID_FCU's, for a real autopilot).
        ControllerError: a controller that cannot be found or loaded (one line).
        SigningKeyError, GainsError, MissionError: a bad file (its own one-line error), or with
            ``--connect`` a mission whose failure is unannounced (the built-in vehicle's only).
    """
    from annpd_cli.control import load_gains
    from annpd_cli.flight.fly import FlyOptions
    from annpd_cli.mission import load_mission

    info = options.controller(controller)
    speed = options.speed(speed)
    _check_instance(instance)
    if connect is not None:
        if speed != "1" or instance is not None:
            raise BadInput("--speed and --instance apply to the built-in vehicle only, not with --connect")
        options.connect_url(connect)
    key = options.signing_key(signing_key, require_signing)
    controller_gains = load_gains(gains, info) if gains is not None else None
    if connect is not None and controller_gains is not None and info.px4_params(controller_gains):
        raise BadInput(
            f"--gains {gains}: {info.label}'s gains are PX4 parameters set on the built-in vehicle; "
            "on a real autopilot set them there"
        )
    mission = load_mission(mission_file)
    unannounced = mission.unannounced_events()
    if connect is not None and unannounced:
        raise mission.source.error(
            f"event[{unannounced[0].index}].announced",
            "an unannounced failure is the built-in vehicle's own (it fails the rotor on its clock); "
            "PX4 cannot schedule one: fly without --connect, or inject it with annpd fail motor",
        )
    return FlyOptions(
        mission=mission,
        mission_path=mission_file,
        controller=info,
        connect=connect,
        speed=speed,
        instance=instance,
        signing_key=key,
        require_signing=require_signing,
        gains=controller_gains,
        **as_given,
    )


def _check_instance(instance: int | None) -> None:
    """``--instance``: one of PX4 SITL's instances (``flight.builtin_vehicle.MAX_INSTANCE``)."""
    from annpd_cli.flight.builtin_vehicle import MAX_INSTANCE

    if instance is not None and not 0 <= instance <= MAX_INSTANCE:
        raise BadInput(f"--instance {instance}: PX4 SITL instances are 0-{MAX_INSTANCE}")


def fly(flight_options: FlyOptions, **kwargs: Any) -> FlightOutcome:
    """``flight.fly.fly(flight_options, **kwargs)``, with the errors that mean something else here:

    - Ctrl-C before the flight began (afterwards the flight says it: ``FlightInterrupted``);
    - a heartbeat lost or a reply not come: the link is down and the vehicle is left to its own
      failsafe;
    - a transport that cannot open: for the built-in vehicle, which annpd starts, a failure to start
      it (``VehicleStartError``); for ``--connect``, the link that never came up.
    """
    from annpd_cli.flight.builtin_vehicle import VehicleStartError
    from annpd_cli.flight.fly import fly as fly_flight
    from annpd_cli.link import HeartbeatLost, LinkTimeout, TransportError

    try:
        return fly_flight(flight_options, **kwargs)
    except (HeartbeatLost, LinkTimeout) as exc:
        raise LinkDown(f"{exc}; the vehicle is left to its own failsafe") from None
    except TransportError as exc:
        if flight_options.connect is None:
            raise VehicleStartError(str(exc)) from None
        raise
    except KeyboardInterrupt:
        raise KeyboardInterrupt("interrupted before the flight began") from None
