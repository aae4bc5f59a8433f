"""Stopping a child process: a signal it can handle, then SIGKILL after a grace period.

The vehicle (``python -m sim``) stops cleanly on SIGTERM; an ``annpd fly`` child lands and stops its
vehicle on SIGINT, as after Ctrl-C in a terminal. Either may hang, so a stop never waits forever.
"""

from __future__ import annotations

import signal
import subprocess


def stop_process(process: subprocess.Popen, signal_number: int = signal.SIGTERM, grace_s: float = 5.0) -> int:
    """Send ``signal_number`` to ``process`` unless it has exited, wait up to ``grace_s`` (s) for it
    to exit, then SIGKILL it; returns its exit status (negative: the signal that ended it)."""
    if process.poll() is not None:
        return process.returncode
    process.send_signal(signal_number)
    try:
        return process.wait(grace_s)
    except subprocess.TimeoutExpired:
        process.kill()
        return process.wait()
