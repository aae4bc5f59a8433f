"""``python -m annpd_cli.flight.worker_process``: the warm worker's own side (``worker.FlightWorker``
starts it): warm imports and vehicle, then one ``annpd`` command line per line of stdin, flown in
this process, and one JSON line of what it printed and its exit status per flight.

Apart from ``worker`` so that nothing the command line imports imports the command line back.
"""

from __future__ import annotations

import contextlib
import gc
import io
import json
import os
import sys
import traceback


def fly_here(args: list[str]) -> dict[str, object]:
    """Run one ``annpd`` command line in this process; its exit status and what it printed."""
    from annpd_cli.cli import run_command

    stdout, stderr = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr):
        try:
            status = run_command(args)
        except Exception:  # noqa: BLE001 (a bug in annpd: its traceback is the flight's error)
            traceback.print_exc()
            status = 1
    return {"returncode": status, "stdout": stdout.getvalue(), "stderr": stderr.getvalue()}


def main() -> None:
    """The worker: warm imports and vehicle, then one flight per line of stdin until its end."""
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    from annpd_cli.flight.builtin_vehicle import keep_vehicles_warm

    keep_vehicles_warm()
    # The flight's modules, loaded while the vehicle loads.
    import annpd_cli.cli
    import annpd_cli.flight.session  # noqa: F401

    answers = sys.stdout
    gc.freeze()  # the imports live as long as the worker: out of the cyclic collector's way
    for line in sys.stdin:
        answer = fly_here(json.loads(line))
        answers.write(json.dumps(answer) + "\n")
        answers.flush()


if __name__ == "__main__":
    main()
