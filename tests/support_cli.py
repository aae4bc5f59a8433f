"""Run the ``annpd`` program as a user would, optionally inside a private network namespace.

``annpd fly`` without ``--connect`` starts the built-in vehicle on PX4 SITL's ports (the first free
instance) and sends ground-station traffic to UDP 14550, like PX4 SITL. Tests that fly the embedded
default therefore run inside their own network namespace (``unshare -n``, root only), where no
other program's ports exist; elsewhere they fall back to the host's loopback, where annpd's own
free-instance search keeps them clear of ports in use.

For tests that act at an instant they see happen rather than after a sleep: :func:`wait_for`, and
what Linux's /proc tells of a running annpd (:func:`child_processes`, :func:`process_state`,
:func:`pending_signals`).
"""

from __future__ import annotations

import functools
import os
import shutil
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
ANNPD = [sys.executable, "-m", "annpd_cli"]


@functools.cache
def private_netns_prefix() -> list[str]:
    """The command prefix that runs a program in a fresh network namespace with loopback up, or []."""
    unshare, ip = shutil.which("unshare"), shutil.which("ip")
    if os.geteuid() != 0 or not unshare or not ip:
        return []
    prefix = [unshare, "-n", "sh", "-c", f'{ip} link set lo up && exec "$@"', "sh"]
    probe = subprocess.run([*prefix, "true"], capture_output=True)
    return prefix if probe.returncode == 0 else []


def annpd(*args: str, netns: bool = True, timeout_s: float = 300.0, **kwargs) -> subprocess.CompletedProcess:
    """Run ``annpd ARGS`` to completion from the repository root; returns the completed process."""
    prefix = private_netns_prefix() if netns else []
    return subprocess.run(
        [*prefix, *ANNPD, *map(str, args)],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=timeout_s,
        stdin=subprocess.DEVNULL,
        **kwargs,
    )


def annpd_background(*args: str, netns: bool = True, **kwargs) -> subprocess.Popen:
    """Start ``annpd ARGS`` without waiting (stdout and stderr piped, text mode)."""
    prefix = private_netns_prefix() if netns else []
    return subprocess.Popen(
        [*prefix, *ANNPD, *map(str, args)],
        cwd=REPO,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        stdin=subprocess.DEVNULL,
        **kwargs,
    )


def child_processes(pid: int) -> dict[int, list[str]]:
    """The command lines, by process id, of the processes that process ``pid`` started and that
    still run (Linux's /proc; one that has exited has no command line and is left out)."""
    children = {}
    for task in Path(f"/proc/{pid}/task").glob("*"):
        try:
            child_ids = (task / "children").read_text().split()
        except OSError:  # the thread or the process has ended
            continue
        for child in map(int, child_ids):
            try:
                command = Path(f"/proc/{child}/cmdline").read_bytes().decode().split("\0")[:-1]
            except OSError:  # it has ended and been reaped
                continue
            if command:
                children[child] = command
    return children


def process_state(pid: int) -> str:
    """The state letter of process ``pid`` (``R``, ``S``, ``T`` stopped, ``Z`` exited...), or "" once
    it is gone."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return ""
    return stat[stat.rindex(")") + 2]


def pending_signals(pid: int) -> set[int]:
    """The signals sent to process ``pid`` and not yet handled (a stopped process keeps them)."""
    try:
        lines = Path(f"/proc/{pid}/status").read_text().splitlines()
    except OSError:
        return set()
    mask = 0
    for line in lines:
        if line.startswith(("SigPnd:", "ShdPnd:")):
            mask |= int(line.split()[1], 16)
    return {number for number in range(1, 65) if mask & (1 << (number - 1))}


def wait_for(condition: Callable[[], bool], timeout_s: float, what: str) -> None:
    """Poll ``condition()`` (every 2 ms: an event such as a file or a process appearing is then
    acted on at once) until it holds; AssertionError naming ``what`` after ``timeout_s``."""
    deadline = time.monotonic() + timeout_s
    while not condition():
        assert time.monotonic() < deadline, f"timed out waiting for {what}"
        time.sleep(0.002)
