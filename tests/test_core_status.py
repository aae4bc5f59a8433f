"""Which core runs is never silent: ``annpd --version``, ``annpd doctor``, the vehicle's own word,
and, when an install fell back to the Python source, one warning per install with the build's
reason and the command that fixes it.

The fallback is made for real: the packages' sources are copied to a folder of their own and
setup.py's own record of a failed compile is written beside them (as a build whose C compiler
failed would), then the copy runs as annpd, first put on the path.
"""

from __future__ import annotations

import importlib.util
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from support_cli import private_netns_prefix

from annpd_cli.core import client_core

ROOT = Path(__file__).resolve().parent.parent
REASON = "the C compiler failed on the core (cc: not found)"


def _setup_module():
    """setup.py as a module (its ``setup()`` runs only as a build script)."""
    spec = importlib.util.spec_from_file_location("annpd_setup", ROOT / "setup.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _install(root: Path, failed_because: str) -> Path:
    """A copy of annpd_cli and sim under ``root`` with setup.py's record of their build: its
    sources only, because ``failed_because`` (or, if empty, compiled but for sources that match)."""
    for package in ("annpd_cli", "sim"):
        shutil.copytree(
            ROOT / package, root / package, ignore=shutil.ignore_patterns("*.so", "_compiled.py", "__pycache__")
        )
    setup = _setup_module()
    if failed_because:
        setup._install_source(failed_because, root)
    else:
        for package in ("annpd_cli", "sim"):
            setup._write_guard(root / package, [])
    return root


@pytest.fixture(scope="module")
def source_install(tmp_path_factory) -> Path:
    """annpd as a failed compile installs it."""
    return _install(tmp_path_factory.mktemp("source-install"), REASON)


def _run(install: Path, cache: Path, *args: str, pure: bool = False) -> subprocess.CompletedProcess[str]:
    env = dict(os.environ, PYTHONPATH=str(install), XDG_CACHE_HOME=str(cache))
    env.pop("ANNPD_PURE_PYTHON", None)
    if pure:
        env["ANNPD_PURE_PYTHON"] = "1"
    return subprocess.run(
        [*private_netns_prefix(), sys.executable, *args],
        cwd=install,
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
        stdin=subprocess.DEVNULL,
    )


def test_a_source_install_says_so_once_with_the_reason_and_the_fix(source_install, tmp_path):
    first = _run(source_install, tmp_path, "-m", "annpd_cli", "--version")
    assert first.returncode == 0, first.stderr
    assert first.stdout.strip() == f"annpd 0.1.0, core source ({REASON})"
    (warning,) = first.stderr.splitlines()
    assert warning.startswith("annpd: warning: the core runs from its Python source, about 1.5x slower: ")
    assert REASON in warning and "pip install -v" in warning
    again = _run(source_install, tmp_path, "-m", "annpd_cli", "--version")
    assert again.returncode == 0 and again.stderr == ""  # said once for this install
    elsewhere = _run(source_install, tmp_path / "another-home", "-m", "annpd_cli", "--version")
    assert elsewhere.stderr.splitlines() == [warning]  # remembered per user cache, not per process
    vehicle = _run(source_install, tmp_path, "-m", "sim", "--version")
    assert vehicle.returncode == 0 and vehicle.stdout.strip() == f"sim: core source ({REASON})"


def test_asking_for_the_source_is_reported_but_not_warned_about(tmp_path):
    install = _install(tmp_path / "install", "")
    done = _run(install, tmp_path, "-m", "annpd_cli", "--version", pure=True)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "annpd 0.1.0, core source (ANNPD_PURE_PYTHON=1 is set)"
    assert done.stderr == ""


def test_a_flight_records_which_core_flew_it(source_install, tmp_path):
    done = _run(
        source_install,
        tmp_path,
        "-m",
        "annpd_cli",
        "fly",
        str(ROOT / "missions" / "hover.toml"),
        "--speed",
        "max",
        "--quiet",
        "--log-dir",
        str(tmp_path / "logs"),
    )
    assert done.returncode == 0, done.stderr[-2000:]
    (log_dir,) = (tmp_path / "logs").iterdir()
    meta = json.loads((log_dir / "meta.json").read_text())
    assert meta["core"] == {"client": f"source ({REASON})", "vehicle": f"source ({REASON})"}


def test_doctor_reports_the_installed_core_and_the_vehicle_program():
    done = subprocess.run(
        [*private_netns_prefix(), sys.executable, "-m", "annpd_cli", "doctor", "--json"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
        stdin=subprocess.DEVNULL,
    )
    findings = {f["name"]: f for f in json.loads(done.stdout.strip().splitlines()[-1])}
    assert findings["client core"]["value"].startswith(client_core())
    assert findings["built-in vehicle core"]["value"] == client_core()  # one build made both
    assert findings["numpy"]["value"] == __import__("numpy").__version__
    assert findings["free vehicle ports"]["ok"]
    assert done.returncode == (0 if all(f["ok"] for f in findings.values()) else 1), done.stderr
