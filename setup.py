"""Build hook: compiles the pure cores with mypyc when annpd is installed (``pip install [-e] .``).

The modules below are plain, fully typed Python; mypyc turns each into a C extension that runs the
same code several times faster (docs/contracts.md, "The compiled core"). Nothing else changes: the
results are bit for bit those of the Python source (``tests/test_compiled_core.py``), because
mypyc keeps every floating-point operation and its order, and ``-ffp-contract=off`` stops the C
compiler from fusing multiply-adds on machines that have them.

Two groups, one per package, since ``annpd_cli`` and ``sim`` never import each other. Beside each
package the build writes ``<package>/_compiled.py`` (untracked): whether it compiled the group and,
if not, why. At import it checks that the sources are still the ones compiled: after an edit the
whole group runs from its source until the next install compiles it again. ``ANNPD_PURE_PYTHON=1``
at run time does the same on purpose; ``ANNPD_NO_COMPILE=1`` at install skips the compiler. A
failed compile installs the Python source: ``pip install -q`` hides what the build says, so
``annpd`` says it when it runs (``annpd_cli/core.py``), and the test suite fails on it.
"""

from __future__ import annotations

import contextlib
import hashlib
import io
import os
import secrets
import sys
from pathlib import Path

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

ROOT = Path(__file__).resolve().parent
#: This build's id in the packages' build records (what annpd has already warned about).
_BUILD_ID = secrets.token_hex(8)
#: setup.py commands that build extensions (the others only want metadata).
BUILD_COMMANDS = ("build", "build_ext", "bdist_wheel", "editable_wheel", "develop", "install")

#: Module files compiled, per package: the loops that run once per physics step or control step.
COMPILED_GROUPS: dict[str, list[str]] = {
    "sim": [
        "sim/physics/airframe.py",
        "sim/physics/battery.py",
        "sim/physics/motors.py",
        "sim/physics/multirotor.py",
        "sim/physics/rotation.py",
        "sim/environment/navigation.py",
        "sim/environment/noise.py",
        "sim/environment/wind.py",
        "sim/autopilot/allocator.py",
        "sim/autopilot/attitude_control.py",
        "sim/autopilot/autopilot.py",
        "sim/autopilot/commander.py",
        "sim/autopilot/events.py",
        "sim/autopilot/failsafe.py",
        "sim/autopilot/failure_detector.py",
        "sim/autopilot/health.py",
        "sim/autopilot/hover_thrust_estimator.py",
        "sim/autopilot/hysteresis.py",
        "sim/autopilot/land_detector.py",
        "sim/autopilot/modes.py",
        "sim/autopilot/navigator.py",
        "sim/autopilot/offboard.py",
        "sim/autopilot/params.py",
        "sim/autopilot/position_control.py",
        "sim/autopilot/setpoints.py",
        "sim/autopilot/state.py",
        "sim/clock.py",
        "sim/failures.py",
        "sim/mavlink/commands.py",
        "sim/mavlink/context.py",
        "sim/mavlink/counters.py",
        "sim/mavlink/endpoint.py",
        "sim/mavlink/event_buffer.py",
        "sim/mavlink/events.py",
        "sim/mavlink/extra_messages.py",
        "sim/mavlink/framing.py",
        "sim/mavlink/ftp.py",
        "sim/mavlink/gcs_heartbeat.py",
        "sim/mavlink/link.py",
        "sim/mavlink/link_monitor.py",
        "sim/mavlink/messages.py",
        "sim/mavlink/parameters.py",
        "sim/mavlink/px4.py",
        "sim/mavlink/replies.py",
        "sim/mavlink/setpoints.py",
        "sim/mavlink/signing.py",
        "sim/mavlink/streams.py",
        "sim/mavlink/transport.py",
        "sim/vehicle.py",
    ],
    "annpd_cli": [
        "annpd_cli/state.py",
        "annpd_cli/control/ann.py",
        "annpd_cli/control/attitude.py",
        "annpd_cli/control/controllers.py",
        "annpd_cli/control/gains.py",
        "annpd_cli/control/hover_thrust.py",
        "annpd_cli/control/pid.py",
        "annpd_cli/flight/control_step.py",
        "annpd_cli/flight/detection/esc.py",
        "annpd_cli/flight/detection/findings.py",
        "annpd_cli/flight/detection/model_free.py",
        "annpd_cli/flight/detection/monitor.py",
        "annpd_cli/flight/detection/outputs.py",
        "annpd_cli/flight/detection/verdict.py",
        "annpd_cli/flight/events.py",
        "annpd_cli/flight/landing.py",
        "annpd_cli/flight/runner.py",
        "annpd_cli/flight/snapshot.py",
        "annpd_cli/flight/status_reader.py",
        "annpd_cli/link/commands.py",
        "annpd_cli/link/connection.py",
        "annpd_cli/link/extra_messages.py",
        "annpd_cli/link/modes.py",
        "annpd_cli/link/params.py",
        "annpd_cli/link/setpoints.py",
        "annpd_cli/link/system.py",
        "annpd_cli/link/telemetry.py",
        "annpd_cli/mission/model.py",
        "annpd_cli/mission/plan.py",
        "annpd_cli/mission/profile.py",
        "annpd_cli/flightlog/columns.py",
    ],
}

_GUARD = '''"""Written by setup.py when it built this package; not tracked by git.

``COMPILED`` says whether the build compiled the group's core with mypyc (``REASON``: why not).
A compiled module shadows its source, so after an edit of a source it would silently run the old
code: :func:`install` compares the sources with those compiled and, if any differs (or
ANNPD_PURE_PYTHON=1 is set), loads every module of the group from its source instead. mypyc links
the modules of a group to each other directly, so a group is compiled or pure as a whole.
``source_reason`` then says why the source runs ("" while the compiled modules do).
"""

import hashlib
import importlib.util
import os
import secrets
import sys
from pathlib import Path

GROUP = {group!r}
COMPILED = {compiled!r}
REASON = {reason!r}
#: Unique to this build: what a warning about it was already given for.
BUILD_ID = {build_id!r}
#: Module name -> SHA-256 of the source that was compiled.
SOURCES: dict[str, str] = {sources!r}
source_reason = REASON


class _SourceFinder:
    """Finds the group's modules as their Python sources, ahead of the compiled extensions."""

    def __init__(self, root: Path) -> None:
        self._root = root

    def find_spec(self, fullname, path=None, target=None):
        if fullname not in SOURCES:
            return None
        return importlib.util.spec_from_file_location(fullname, self._root / (fullname.replace(".", "/") + ".py"))


def install() -> None:
    """Use the sources instead of the compiled modules when they differ or ANNPD_PURE_PYTHON=1."""
    global source_reason
    if not COMPILED:
        return
    root = Path(__file__).resolve().parent.parent
    changed = [
        name
        for name, digest in SOURCES.items()
        if hashlib.sha256((root / (name.replace(".", "/") + ".py")).read_bytes()).hexdigest() != digest
    ]
    if os.environ.get("ANNPD_PURE_PYTHON") == "1":
        source_reason = "ANNPD_PURE_PYTHON=1 is set"
    elif changed:
        source_reason = f"{{changed[0]}} changed since it was compiled"
    else:
        return
    sys.meta_path.insert(0, _SourceFinder(root))
'''


def _module_name(path: str) -> str:
    return path.removesuffix(".py").replace("/", ".")


def _write_guard(package_dir: Path, paths: list[str], reason: str = "") -> None:
    """The build's record beside the package: compiled (``reason`` empty), or why not."""
    sources = {} if reason else {_module_name(p): hashlib.sha256((ROOT / p).read_bytes()).hexdigest() for p in paths}
    guard = _GUARD.format(
        group=package_dir.name, compiled=not reason, reason=reason, build_id=_BUILD_ID, sources=sources
    )
    (package_dir / "_compiled.py").write_text(guard)


def _install_source(reason: str, target: Path = ROOT) -> None:
    """Record in each package under ``target`` that its Python source is installed, and why. The
    build backend's output is hidden by ``pip install -q``, so ``annpd`` itself says it when it runs
    (annpd_cli/core.py): this line is for ``pip install -v``."""
    print(f"annpd: {reason}: installing the Python source of the core (slower)", file=sys.stderr)
    for package, paths in COMPILED_GROUPS.items():
        _write_guard(target / package, paths, reason)


def _remove_previous_build(root: Path = ROOT) -> None:
    """Drop the guards and extensions of an earlier (or a failed) build under ``root`` (the packages
    have no other extensions), so that none outlives its source or a module taken off the list."""
    for package in COMPILED_GROUPS:
        (root / package / "_compiled.py").unlink(missing_ok=True)
        for extension in (root / package).rglob("*.so"):
            extension.unlink()
        for library in root.glob(f"{package}_core__mypyc.*.so"):
            library.unlink()


class BuildCompiledCore(build_ext):
    """build_ext, then the guard beside each compiled package (in place for editable installs)."""

    def run(self) -> None:
        target = ROOT if self.inplace else Path(self.build_lib)
        try:
            super().run()
        except Exception as exc:  # noqa: BLE001 - a failed compile must not fail the install
            _remove_previous_build(target)
            _install_source(f"the C compiler failed on the core ({exc})", target)
            return
        for package, paths in COMPILED_GROUPS.items():
            _write_guard(target / package, paths)


def _compiled_extensions() -> list[Extension]:
    """mypyc's extensions for every group; none (pure Python) when asked, or when mypyc refuses."""
    if not any(command in sys.argv for command in BUILD_COMMANDS):
        return []  # metadata only: nothing to compile
    _remove_previous_build()
    if os.environ.get("ANNPD_NO_COMPILE") == "1":
        _install_source("installed with ANNPD_NO_COMPILE=1")
        return []
    try:
        from mypyc.build import mypycify
    except ImportError:
        _install_source("mypyc is not available (pip install --no-build-isolation without mypy?)")
        return []
    extensions: list[Extension] = []
    said = io.StringIO()  # mypyc prints its errors to stdout: kept for the reason, then passed on
    try:
        for package, paths in COMPILED_GROUPS.items():
            # The modules outside the list that the core imports (the CLI's, with rich and typer)
            # are read for their types only: their errors, or a dependency that the isolated build
            # environment lacks, must not stop the compile (tests/test_lint.py type-checks them).
            with contextlib.redirect_stdout(said):
                group = mypycify(
                    ["--follow-imports=silent", *paths], opt_level="3", debug_level="0", group_name=f"{package}_core"
                )
            for extension in group:
                # mypyc's extensions of a group may share one argument list: add the flag once.
                if "-ffp-contract=off" not in extension.extra_compile_args:
                    extension.extra_compile_args.append("-ffp-contract=off")
            extensions += group
    except (SystemExit, Exception) as exc:  # noqa: BLE001 - e.g. a type error: install the source
        print(said.getvalue(), end="", file=sys.stderr)
        _install_source(f"mypyc cannot compile the core: {_first_error(said.getvalue(), exc)}")
        return []
    print(said.getvalue(), end="")
    return extensions


def _first_error(output: str, exc: BaseException) -> str:
    """The first error mypyc printed (its SystemExit carries only an exit status), else the exception."""
    errors = [line.strip() for line in output.splitlines() if ": error:" in line]
    if errors:
        more = f" (and {len(errors) - 1} more)" if len(errors) > 1 else ""
        return errors[0] + more
    text = str(exc).strip()
    return text.splitlines()[0] if text else type(exc).__name__


if __name__ == "__main__":  # as setuptools' build backend runs it (tests import it for its records)
    setup(ext_modules=_compiled_extensions(), cmdclass={"build_ext": BuildCompiledCore})
