"""``annpd fail motor`` and ``annpd mission check --connect``: their options checked, then the
vehicle asked (``failure``, ``flight.vehicle_check``), whose errors are raised as they are."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

from annpd_cli.commands import options
from annpd_cli.commands.errors import BadInput

if TYPE_CHECKING:
    from annpd_cli.flight.vehicle_check import VehicleCheck
    from annpd_cli.mission import Mission


def fail_motor(
    connect: str,
    motor: int,
    *,
    restore: bool,
    sysid: int | None,
    timeout_s: float,
    warn: Callable[[str], None],
    signing_key: Path | None,
    require_signing: bool,
) -> str:
    """Stop (or restore) ``motor`` (1-based) of the vehicle at ``connect``; returns the vehicle's answer
    (``failure.inject_motor_failure``).

    Raises:
        BadInput: a motor number below 1, ``--require-signing`` without a key, a bad ``--connect``.
        SigningKeyError: a bad key file. And ``inject_motor_failure``'s errors.
    """
    if motor < 1:
        raise BadInput(f"motor {motor}: motors are numbered from 1")
    key = options.signing_key(signing_key, require_signing)
    options.connect_url(connect)
    from annpd_cli.failure import inject_motor_failure

    return inject_motor_failure(
        connect,
        motor,
        restore=restore,
        target_system=sysid,
        timeout_s=timeout_s,
        warn=warn,
        signing_key=key,
        require_signing=require_signing,
    )


def check_strict(strict: bool, connect: str | None) -> None:
    """``--strict`` counts the warnings of the vehicle's check: it needs ``--connect``."""
    if strict and connect is None:
        raise BadInput("--strict applies with --connect")


def check_on_vehicle(
    mission: Mission, connect: str, *, timeout_s: float, signing_key: Path | None, require_signing: bool
) -> VehicleCheck:
    """``mission`` checked against the limits of the vehicle at ``connect``
    (``flight.vehicle_check.check_on_vehicle``, whose errors are raised as they are).

    Raises:
        BadInput: ``--require-signing`` without a key, a bad ``--connect``.
        SigningKeyError: a bad key file.
    """
    key = options.signing_key(signing_key, require_signing)
    options.connect_url(connect)
    from annpd_cli.flight.vehicle_check import check_on_vehicle as check

    return check(mission, connect, timeout_s=timeout_s, signing_key=key, require_signing=require_signing)
