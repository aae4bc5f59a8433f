"""Fly a mission through ``annpd_cli.flight.fly.fly`` with options the command line does not have.

``fly_with_options(mission, controller, log_dir, **options)`` runs a real process (inside a
private network namespace where the test has one, as ``support_cli.annpd``) that builds
``FlyOptions`` with the controller of that name (``find_controller``) and the given extra fields
(``vehicle_args``, ``landing_fallback_after_s``), flies on the built-in vehicle in lockstep and
prints summary.json as its last stdout line.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path
from typing import Any

from support_cli import REPO, private_netns_prefix

_SCRIPT = """
import json, sys
from pathlib import Path
from annpd_cli.flight.fly import FlyOptions, fly
from annpd_cli.mission import load_mission
from annpd_cli.plugin.registry import find_controller
args = json.loads(sys.argv[1])
mission_path = Path(args.pop("mission"))
options = FlyOptions(mission=load_mission(mission_path), mission_path=mission_path, speed="max",
                     controller=find_controller(args.pop("controller")), log_dir=Path(args.pop("log_dir")), **args)
outcome = fly(options, say=lambda text: print(text, file=sys.stderr))
print(json.dumps(outcome.summary))
"""


def fly_with_options(
    mission: Path | str, controller: str, log_dir: Path, timeout_s: float = 300.0, **options: Any
) -> subprocess.CompletedProcess:
    """Run one flight; ``options`` are further ``FlyOptions`` fields (JSON-able values)."""
    args = {"mission": str(mission), "controller": controller, "log_dir": str(log_dir), **options}
    return subprocess.run(
        [*private_netns_prefix(), sys.executable, "-c", _SCRIPT, json.dumps(args)],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=timeout_s,
        stdin=subprocess.DEVNULL,
    )


def summary_of(done: subprocess.CompletedProcess) -> dict[str, Any]:
    """The summary a successful :func:`fly_with_options` printed last."""
    assert done.returncode == 0, f"exit {done.returncode}: {done.stderr[-3000:]}"
    summary: dict[str, Any] = json.loads(done.stdout.strip().splitlines()[-1])
    return summary
