"""Throughput of ``annpd sweep``: the process pool on 1 and 2 cores, and a local Ray instance.

Goals: 2 cores ≥ 1.8 × one core; Ray local within 10 % of the process pool's time for
100 flights. Each run is a fresh study of short flights (missions/hover.toml, 31 s of flight,
about 2.5 s of wall time in lockstep) in a temporary folder, timed from the command's start to its
end. "1 core" and "2 cores" are ``taskset -c 0`` and ``taskset -c 0,1`` (where taskset exists), so
that the one-core run cannot borrow the second core for the vehicle's process. The CPU seconds
used (all children) are printed too: on a shared machine they tell load from a slow engine. The Ray
run happens inside a private network namespace (``unshare -n`` with loopback up, as root), as in
the tests, so that nothing leaves the machine; without one it is skipped.

    python benchmarks/bench_sweep.py [--flights 100] [--no-ray] [--no-one-core]

Run it on an otherwise idle machine: the numbers are wall-clock times.
"""

from __future__ import annotations

import argparse
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO / "tests"))
from support_cli import private_netns_prefix  # noqa: E402 (the tests' helper, beside them)


def time_sweep(flights: int, jobs: int, ray: bool, netns: list[str]) -> tuple[float, float]:
    """Wall and CPU seconds for one fresh ``annpd sweep`` of ``flights`` hover flights (PID_pos,
    seeds 1..N), on the first ``jobs`` cores."""
    with tempfile.TemporaryDirectory(prefix="annpd-bench-") as folder:
        study = Path(folder) / "bench.toml"
        study.write_text(
            f'name = "bench"\nmission = "{REPO / "missions" / "hover.toml"}"\ncontrollers = ["pid"]\n'
            f'seeds = "1-{flights}"\n'
        )
        command = [sys.executable, "-m", "annpd_cli", "sweep", str(study), "--out", str(Path(folder) / "out")]
        command += ["--jobs", str(jobs), "--json"] + (["--ray", "auto"] if ray else [])
        taskset = shutil.which("taskset")
        pin = [taskset, "-c", ",".join(str(cpu) for cpu in range(jobs))] if taskset else []
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        start = time.perf_counter()
        done = subprocess.run([*netns, *pin, *command], capture_output=True, text=True, cwd=REPO)
        elapsed = time.perf_counter() - start
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        if done.returncode != 0:
            raise SystemExit(f"sweep failed: {done.stderr.strip().splitlines()[-1:]}")
        cpu_s = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
        return elapsed, cpu_s


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--flights", type=int, default=100)
    parser.add_argument("--no-ray", action="store_true")
    parser.add_argument("--no-one-core", action="store_true", help="skip the 1-core run (the longest)")
    args = parser.parse_args()
    netns = private_netns_prefix()
    one = None
    if not args.no_one_core:
        one, one_cpu = time_sweep(args.flights, 1, False, netns)
        print(f"process pool, 1 core:  {one:7.1f} s  ({args.flights / one:5.2f} flights/s, {one_cpu:6.1f} CPU s)")
    two, two_cpu = time_sweep(args.flights, 2, False, netns)
    rate = f"({args.flights / two:5.2f} flights/s, {two_cpu:6.1f} CPU s)"
    speed_up = f"  speed-up {one / two:4.2f}x (goal >= 1.8x)" if one is not None else ""
    print(f"process pool, 2 cores: {two:7.1f} s  {rate}{speed_up}")
    if args.no_ray:
        return
    if not netns or not _has_ray():
        print("Ray local: skipped (needs Ray and a private network namespace: unshare -n, as root)")
        return
    ray, _ = time_sweep(args.flights, 2, True, netns)  # Ray's workers are not our children: no CPU s
    rate = f"({args.flights / ray:5.2f} flights/s)"
    print(
        f"Ray local, 2 CPUs:     {ray:7.1f} s  {rate}  {100 * (ray / two - 1):+5.1f} % vs the pool (goal within 10 %)"
    )


def _has_ray() -> bool:
    import importlib.util

    return importlib.util.find_spec("ray") is not None


if __name__ == "__main__":
    main()
