"""Stopping a child process: a signal it can handle, then SIGKILL after a grace period.

The vehicle (``python -m sim``) stops cleanly on SIGTERM; an ``annpd fly`` child lands and stops its
vehicle on SIGINT, as after Ctrl-C in a terminal. Either may hang, so a stop never waits forever.
"""

from __future__ import annotations

import os
import select
import signal
import subprocess
import time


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


class LineReader:
    """Whole lines from a child's stdout pipe, read without blocking past a deadline."""

    def __init__(self) -> None:
        self._buffer = b""

    def read_line(self, process: subprocess.Popen[bytes], deadline_s: float) -> bytes | None:
        """The next line (without its newline); None when the process exited (end of its output) or
        ``deadline_s`` (monotonic) passed first."""
        stdout = process.stdout
        assert stdout is not None  # stdout=PIPE
        while b"\n" not in self._buffer:
            remaining = deadline_s - time.monotonic()
            if remaining <= 0:
                return None
            ready, _, _ = select.select([stdout], [], [], min(remaining, 0.2))
            if ready:
                chunk = os.read(stdout.fileno(), 4096)
                if not chunk:
                    return None
                self._buffer += chunk
            elif process.poll() is not None:
                return None
        line, _, self._buffer = self._buffer.partition(b"\n")
        return line
