"""``annpd doctor``: the facts a user needs when something is off, each with a verdict.

Which core the client and the built-in vehicle run (a failed compile makes every flight slower),
the versions of what annpd is built on, whether the vehicle program starts, which PX4 SITL
instance's ports are free (``annpd fly`` takes the first free one, else ephemeral ports), a C
compiler for the next install, and a PX4 SITL build when ``PX4_SITL_DIR`` names one.
"""

from __future__ import annotations

import os
import platform
import shutil
import subprocess
import sysconfig
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path

from . import __version__
from .core import ON_PURPOSE, client_core, fix_command
from .flight.builtin_vehicle import MAX_INSTANCE, SIM_COMMAND, vehicle_ports_free

#: Distributions whose versions are reported (the runtime dependencies, and Ray for studies).
PACKAGES = ("pymavlink", "numpy", "typer", "rich", "matplotlib", "optuna", "pyserial", "ray")
VEHICLE_TIMEOUT_S = 30.0  # wall seconds for ``python -m sim --version`` (loads numpy and pymavlink)
PX4_BINARY = Path("build/px4_sitl_default/bin/px4")  # inside a PX4-Autopilot checkout (PX4_SITL_DIR)


@dataclass(frozen=True)
class Finding:
    """One fact: what was looked at, what was found, and whether it is as it should be."""

    name: str
    value: str
    ok: bool = True


def diagnose() -> list[Finding]:
    """Every finding, in the order a reader checks them."""
    return [
        Finding("annpd", f"{__version__} (Python {platform.python_version()}, {platform.machine()})"),
        _client_core(),
        _vehicle_core(),
        *(_package(name) for name in PACKAGES),
        _c_compiler(),
        _ports(),
        _px4_sitl(),
    ]


def _client_core() -> Finding:
    core = client_core()
    ok = core == "compiled" or ON_PURPOSE in core
    return Finding("client core", core if ok else f"{core}; to compile it: {fix_command()}", ok)


def _vehicle_core() -> Finding:
    """The built-in vehicle's own word on its core: proves its program starts, too."""
    command = [*SIM_COMMAND, "--version"]
    try:
        done = subprocess.run(command, capture_output=True, text=True, timeout=VEHICLE_TIMEOUT_S)
    except (OSError, subprocess.TimeoutExpired) as exc:
        return Finding("built-in vehicle", f"{' '.join(command)} did not run: {exc}", False)
    said = done.stdout.strip().removeprefix("sim: core ")
    if done.returncode != 0 or not said:
        last = (done.stderr.strip().splitlines() or ["no output"])[-1]
        return Finding("built-in vehicle", f"{' '.join(command)} failed (status {done.returncode}): {last}", False)
    return Finding("built-in vehicle core", said, said == "compiled" or ON_PURPOSE in said)


def _package(name: str) -> Finding:
    try:
        return Finding(name, metadata.version(name))
    except metadata.PackageNotFoundError:
        optional = name == "ray"
        return Finding(
            name, "not installed" + (" (only for --ray: pip install 'annpd[cluster]')" if optional else ""), optional
        )


def _c_compiler() -> Finding:
    """The compiler an install would compile the core with (Python's own CC, as setuptools uses)."""
    compiler = (sysconfig.get_config_var("CC") or "cc").split()[0]
    found = shutil.which(compiler)
    if found is None:
        return Finding("C compiler", f"{compiler} not found: an install would run the Python source of the core", False)
    return Finding("C compiler", found)


def _ports() -> Finding:
    """The first PX4 SITL instance whose vehicle ports (14580+N, 18570+N) are free."""
    for instance in range(MAX_INSTANCE + 1):
        if vehicle_ports_free(instance):
            busy = f" (0-{instance - 1} in use)" if instance else ""
            return Finding("free vehicle ports", f"instance {instance}{busy}")
    return Finding("free vehicle ports", f"none of instances 0-{MAX_INSTANCE}: annpd fly uses ephemeral ports", False)


def _px4_sitl() -> Finding:
    px4_dir = os.environ.get("PX4_SITL_DIR")
    if not px4_dir:
        return Finding("PX4 SITL", "PX4_SITL_DIR is not set (only the opt-in PX4 tests need it)")
    binary = Path(px4_dir) / PX4_BINARY
    if not os.access(binary, os.X_OK):
        return Finding("PX4 SITL", f"PX4_SITL_DIR={px4_dir}: no executable {binary}", False)
    return Finding("PX4 SITL", str(binary))
