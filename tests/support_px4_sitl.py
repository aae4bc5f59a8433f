"""Run PX4 SITL (the SIH hexarotor) and ``annpd`` together in a private network namespace.

``PX4_SITL_DIR`` names a PX4-Autopilot checkout built for ``px4_sitl_default``; nothing of PX4 is
in this repository. :func:`skip_reason` says why PX4 SITL cannot run here (one line), or None.
:func:`run_with_px4` starts one ``unshare -n`` process (``unshare -rn`` when not root: PX4 SITL
sends to UDP 14550 and 14540+N whatever else runs, so each instance gets a loopback of its own)
that runs this file as a script: it boots PX4 in a fresh working directory (``PX4_SIM_MODEL=sihsim_hex``,
``PX4_SYS_AUTOSTART=10044``, boot parameters as ``PX4_PARAM_NAME=VALUE``, which PX4's rcS sets
after the airframe file), waits for "Startup script returned successfully", runs the given
``annpd`` commands one after the other with the offboard URL filled in, stops PX4 and prints one
JSON line: each command's exit status, stdout and stderr. A command may also be a
:func:`while_flying` pair: a ``fly`` started in the background, and a command run once its log
reaches a mission time (a user typing ``annpd fail motor 1`` in a second terminal).

PX4's lock file and shell socket (``/tmp/px4_lock-N``, ``/tmp/px4-sock-N``) are shared by every
network namespace, so the instance N is one whose lock is free.
"""

from __future__ import annotations

import fcntl
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from annpd_cli.flight.processes import stop_process

REPO = Path(__file__).resolve().parent.parent
AIRFRAME = "10044_sihsim_hex"
BOOT_TIMEOUT_S = 60.0
STOP_TIMEOUT_S = 10.0
URL_MARK = "{offboard}"  # replaced by the offboard URL in the annpd commands
GCS_MARK = "{gcs}"  # ... and by the ground-station URL
#: PX4 SITL's offboard link sends to 14540+N, the ground-station link to 14550.
OFFBOARD_PORT_BASE = 14540
GCS_PORT = 14550


def build_dir(px4_dir: Path) -> Path:
    return px4_dir / "build" / "px4_sitl_default"


def skip_reason() -> str | None:
    """Why the PX4 SITL tests cannot run here, in one line; None when they can."""
    px4_dir = os.environ.get("PX4_SITL_DIR")
    if not px4_dir:
        return "PX4_SITL_DIR is not set (a PX4-Autopilot checkout built for px4_sitl_default)"
    build = build_dir(Path(px4_dir))
    if not (build / "bin" / "px4").is_file():
        return f"no PX4 SITL build in {px4_dir}: {build / 'bin' / 'px4'} is missing"
    if not (build / "etc" / "init.d-posix" / "airframes" / AIRFRAME).is_file():
        return f"the PX4 build in {px4_dir} has no SIH hexarotor airframe {AIRFRAME}"
    if not shutil.which("unshare") or not shutil.which("ip"):
        return "a private network namespace needs unshare and ip (PX4 SITL's ports are fixed)"
    probe = subprocess.run([*_unshare(), "sh", "-c", "ip link set lo up"], capture_output=True)
    if probe.returncode != 0:
        return f"{' '.join(_unshare())} is not possible here: {probe.stderr.decode(errors='replace').strip()}"
    return None


def _unshare() -> list[str]:
    """A new network namespace: ``unshare -n`` as root, else inside a new user namespace (``-rn``)."""
    return ["unshare", "-n"] if os.geteuid() == 0 else ["unshare", "-rn"]


def run_with_px4(
    commands: list[list[str] | dict[str, object]], params: dict[str, str] | None = None, timeout_s: float = 600.0
) -> list[dict[str, object]]:
    """Boot PX4 SITL with boot ``params`` and run each ``annpd`` command (``URL_MARK`` and
    ``GCS_MARK`` in an argument become the URLs) in one private network namespace; returns each
    command's {"returncode", "stdout", "stderr"}, and PX4's console output as a last entry
    {"px4_log": ...}."""
    px4_dir = os.environ["PX4_SITL_DIR"]
    request = {"px4_dir": px4_dir, "commands": commands, "params": params or {}}
    done = subprocess.run(
        [*_unshare(), "sh", "-c", 'ip link set lo up && exec "$@"', "sh", sys.executable, __file__],
        input=json.dumps(request),
        capture_output=True,
        text=True,
        timeout=timeout_s,
        cwd=REPO,
    )
    lines = done.stdout.strip().splitlines()
    if done.returncode != 0 or not lines:
        raise RuntimeError(f"the PX4 SITL launcher failed (exit {done.returncode}): {done.stderr[-2000:]}")
    results: list[dict[str, object]] = json.loads(lines[-1])
    return results


# -- inside the namespace ------------------------------------------------------------------------


def _free_instance() -> int:
    """A PX4 instance N whose lock nobody holds (PX4 holds an fcntl write lock on its lock file
    while it runs: ``platforms/posix/src/px4/common/main.cpp``), from 9 down, clear of the 0 that
    other tools start first."""
    for instance in range(9, -1, -1):
        fd = os.open(f"/tmp/px4_lock-{instance}", os.O_RDWR | os.O_CREAT, 0o666)
        try:
            fcntl.lockf(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            continue
        finally:
            os.close(fd)  # releases the probe's lock: PX4 takes its own
        return instance
    raise RuntimeError("every PX4 SITL instance 0-9 is running")


def _boot_px4(px4_dir: Path, workdir: Path, instance: int, params: dict[str, str]) -> subprocess.Popen:
    build = build_dir(px4_dir)
    env = {
        **os.environ,
        "PX4_SIM_MODEL": "sihsim_hex",
        "PX4_SIMULATOR": "sihsim",
        "PX4_SYS_AUTOSTART": AIRFRAME.split("_")[0],
        **{f"PX4_PARAM_{name}": value for name, value in params.items()},
    }
    log = (workdir / "px4.log").open("w")
    process = subprocess.Popen(
        [str(build / "bin" / "px4"), "-i", str(instance), "-d", str(build / "etc")],
        cwd=workdir,
        env=env,
        stdin=subprocess.DEVNULL,
        stdout=log,
        stderr=subprocess.STDOUT,
    )
    deadline = time.monotonic() + BOOT_TIMEOUT_S
    while time.monotonic() < deadline:
        if "Startup script returned successfully" in (workdir / "px4.log").read_text(errors="replace"):
            return process
        if process.poll() is not None:
            break
        time.sleep(0.1)
    _stop(process)
    tail = (workdir / "px4.log").read_text(errors="replace")[-1500:]
    raise RuntimeError(f"PX4 did not boot within {BOOT_TIMEOUT_S:g} s: {tail}")


def _stop(process: subprocess.Popen) -> None:
    stop_process(process, grace_s=STOP_TIMEOUT_S)


MISSION_TIME_POLL_S = 0.2


def while_flying(fly: list[str], log_root: Path, at_mission_s: float, then: list[str]) -> dict[str, object]:
    """A command for :func:`run_with_px4`: ``annpd fly`` (``fly``, logging under ``log_root``)
    in the background, and ``then`` run once the flight's log has reached mission time
    ``at_mission_s``; their results are given in that order, the second with ``mission_s_after``:
    the flight's mission time once ``then`` had returned."""
    return {"fly": fly, "log_root": str(log_root), "at_mission_s": at_mission_s, "then": then}


def _mission_time_s(log_root: Path) -> float:
    """The latest mission time in the newest flight.csv under ``log_root`` (-inf before one)."""
    logs = sorted(log_root.glob("*/flight.csv")) if log_root.is_dir() else []
    if not logs:
        return float("-inf")
    lines = logs[-1].read_text(errors="replace").splitlines()
    column = lines[0].split(",").index("t_s") if lines else 0
    times = [line.split(",")[column] for line in lines[1:] if line.count(",") > column]
    return max((float(t) for t in times if t), default=float("-inf"))


def _run_while_flying(request: dict[str, object], substitute, results: list[dict[str, object]]) -> None:
    fly = subprocess.Popen(
        [sys.executable, "-m", "annpd_cli", *substitute(request["fly"])],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        stdin=subprocess.DEVNULL,
        text=True,
        cwd=REPO,
    )
    log_root = Path(str(request["log_root"]))
    then_result: dict[str, object] = {"returncode": None, "stdout": "", "stderr": "the flight ended before"}
    while fly.poll() is None:
        if _mission_time_s(log_root) >= float(request["at_mission_s"]):  # type: ignore[arg-type]
            done = subprocess.run(
                [sys.executable, "-m", "annpd_cli", *substitute(request["then"])],
                capture_output=True,
                text=True,
                stdin=subprocess.DEVNULL,
                cwd=REPO,
            )
            then_result = {"returncode": done.returncode, "stdout": done.stdout, "stderr": done.stderr}
            then_result["mission_s_after"] = _mission_time_s(log_root)  # it came before this mission time
            break
        time.sleep(MISSION_TIME_POLL_S)
    stdout, stderr = fly.communicate()
    results += [{"returncode": fly.returncode, "stdout": stdout, "stderr": stderr}, then_result]


def _main() -> None:
    request = json.loads(sys.stdin.read())
    px4_dir = Path(request["px4_dir"])
    results: list[dict[str, object]] = []
    with tempfile.TemporaryDirectory(prefix="annpd-px4-") as work:
        workdir = Path(work)
        instance = _free_instance()
        px4 = _boot_px4(px4_dir, workdir, instance, request["params"])
        offboard = f"udpin://0.0.0.0:{OFFBOARD_PORT_BASE + instance}"
        gcs = f"udpin://0.0.0.0:{GCS_PORT}"

        def substitute(command: list[str]) -> list[str]:
            return [arg.replace(URL_MARK, offboard).replace(GCS_MARK, gcs) for arg in command]

        try:
            for command in request["commands"]:
                if isinstance(command, dict):
                    _run_while_flying(command, substitute, results)
                    continue
                args = substitute(command)
                done = subprocess.run(
                    [sys.executable, "-m", "annpd_cli", *args],
                    capture_output=True,
                    text=True,
                    stdin=subprocess.DEVNULL,
                    cwd=REPO,
                )
                results.append({"returncode": done.returncode, "stdout": done.stdout, "stderr": done.stderr})
        finally:
            _stop(px4)
        results.append({"px4_log": (workdir / "px4.log").read_text(errors="replace")[-20000:]})
    print(json.dumps(results))


if __name__ == "__main__":
    _main()
