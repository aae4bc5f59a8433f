"""The compiled core (setup.py, mypyc) is the one in use, and it computes exactly what its Python source does.

The golden flight of tests/test_sim_vehicle.py runs here twice in fresh processes, once on the
compiled modules and once with ANNPD_PURE_PYTHON=1 (the sources), and both digests must equal the
pinned golden one: compiling changes the speed, never a bit of the result.
"""

from __future__ import annotations

import importlib
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
# The pinned-digest test itself, in a fresh process (so that ANNPD_PURE_PYTHON decides the imports).
_GOLDEN_SCRIPT = """
import sys
sys.path.insert(0, {tests!r})
import sim.physics.multirotor as core
from test_sim_vehicle import test_a_scripted_flight_reproduces_its_recorded_digest
test_a_scripted_flight_reproduces_its_recorded_digest()
print(core.__file__)
"""


# The client core: a deterministic run of each attitude controller along the paper mission's
# reference, hashed (compiled and pure must print the same digest).
_CONTROL_SCRIPT = """
import hashlib, math, struct
import annpd_cli.control.controllers as core
from annpd_cli.control import make_controller
from annpd_cli.mission import load_mission
from annpd_cli.state import Estimate
plan = load_mission({mission!r}).plan((0.0, 0.0, 0.0))
digest = hashlib.sha256()
for name in ("annpd", "pid"):
    controller = make_controller(name, hover_thrust=0.25, seed=7)
    p, v = [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]
    for k in range(1800):
        t_s = 0.02 * k
        reference = plan.reference(t_s)
        setpoint = controller.update(t_s, reference, Estimate(t_s, tuple(p), tuple(v), (1.0, 0.0, 0.0, 0.0)))
        for i in range(3):  # a crude plant: the estimate lags the reference
            v[i] = 0.9 * v[i] + 0.5 * (reference.position_ned_m[i] - p[i])
            p[i] += 0.02 * v[i]
        digest.update(struct.pack("<5d", *setpoint.attitude_q_wxyz, setpoint.thrust))
print(core.__file__)
print(digest.hexdigest())
"""


def _compiled(module: str) -> bool:
    return not importlib.import_module(module).__file__.endswith(".py")


@pytest.mark.skipif(os.environ.get("ANNPD_NO_COMPILE") == "1", reason="installed with ANNPD_NO_COMPILE=1")
def test_the_installed_core_is_compiled() -> None:
    # A failed compile installs the Python source with only a warning: this is where it shows.
    for module in ("sim.physics.multirotor", "annpd_cli.control.controllers"):
        assert _compiled(module), (
            f"{module} runs from its source: reinstall (pip install -v -e .) and read its warnings; mypyc must be "
            "able to compile every module listed in setup.py"
        )
    # ... and annpd and the vehicle say so themselves.
    env = {k: v for k, v in os.environ.items() if k != "ANNPD_PURE_PYTHON"}
    for program, said in ((["annpd_cli"], "annpd 0.1.0, core compiled"), (["sim"], "sim: core compiled")):
        done = subprocess.run(
            [sys.executable, "-m", *program, "--version"], capture_output=True, text=True, env=env, timeout=60
        )
        assert (done.returncode, done.stdout.strip(), done.stderr) == (0, said, "")


@pytest.mark.parametrize("pure", [False, True], ids=["compiled", "python-source"])
def test_compiled_and_source_give_the_same_golden_flight(pure: bool) -> None:
    env = dict(os.environ)
    env.pop("ANNPD_PURE_PYTHON", None)
    if pure:
        env["ANNPD_PURE_PYTHON"] = "1"
    done = subprocess.run(
        [sys.executable, "-c", _GOLDEN_SCRIPT.format(tests=str(ROOT / "tests"))],
        capture_output=True,
        text=True,
        env=env,
        timeout=120,
    )
    assert done.returncode == 0, done.stderr  # an AssertionError there: a digest differs
    assert done.stdout.strip().endswith(".py") == (pure or not _compiled("sim.physics.multirotor"))


def _control_digest(pure: bool) -> tuple[str, str]:
    env = dict(os.environ)
    env.pop("ANNPD_PURE_PYTHON", None)
    if pure:
        env["ANNPD_PURE_PYTHON"] = "1"
    script = _CONTROL_SCRIPT.format(mission=str(ROOT / "missions" / "paper.toml"))
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, env=env, timeout=120)
    assert done.returncode == 0, done.stderr
    module_file, digest = done.stdout.split()
    return module_file, digest


def test_compiled_and_source_controllers_give_the_same_setpoints() -> None:
    compiled_file, compiled_digest = _control_digest(pure=False)
    source_file, source_digest = _control_digest(pure=True)
    assert source_file.endswith(".py")
    assert compiled_file.endswith(".py") == (not _compiled("annpd_cli.control.controllers"))
    assert compiled_digest == source_digest
