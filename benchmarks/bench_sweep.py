"""What a study's flight costs: ``annpd sweep``'s flights per second on 1 and 2 jobs, each flight's
wall time beyond its own lockstep loop, and Ray local.

Each run is a fresh study of short flights (``missions/hover.toml``, PID_pos, seeds 1..N: 31 s of
flight each) in a temporary folder, timed from the command's start to its end. "1 job" runs under
``taskset -c 0`` and "2 jobs" under ``taskset -c 0,1`` (where taskset exists), so that one job
cannot borrow the second core for its vehicle. The CPU seconds of all children are printed too: on
a shared machine they tell load from a slow engine.

The loop's own time is what each flight's vehicle measured, from its first sample to its last (the
``after W s wall`` of its ``vehicle.log``'s last line); the overhead is the rest of the wall time
per flight: ``slots × wall / flights - mean loop``, as a share of the wall time per flight. Part
of it is the study's own fixed cost, paid once however many flights it has (the command's start-up,
the figures at the end): timed as a rerun of the same study, which finds every flight done, it is
also taken off the wall time for the "steady" overhead, what a flight costs in a long study. Both
engines are measured alternately (``--rounds``), because two processes in lockstep run at very
different speeds from one minute to the next on a shared machine: compare only numbers of one run.

The cold engine (each flight a fresh ``annpd fly`` process and vehicle process) is chosen with
``ANNPD_STUDY_WORKERS=cold``; the default keeps warm workers. The Ray run happens inside a private
network namespace (``unshare -rn``, loopback only), as in the tests; without one it is skipped.

    python benchmarks/bench_sweep.py [--flights 40] [--rounds 2] [--engines cold,warm] [--ray]
"""

from __future__ import annotations

import argparse
import os
import re
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO / "tests"))
from support_cli import private_netns_prefix  # noqa: E402 (the tests' helper, beside them)

_LOOP_WALL = re.compile(r"sim: stopped at vehicle t=[\d.]+ s after (?P<wall_s>[\d.]+) s wall")


@dataclass(frozen=True)
class Run:
    """One sweep: its wall and CPU seconds and each flight's loop time (vehicle-measured)."""

    engine: str
    jobs: int
    flights: int
    wall_s: float
    cpu_s: float
    loop_s: list[float]
    fixed_s: float

    @property
    def flights_per_s(self) -> float:
        return self.flights / self.wall_s

    @property
    def overhead(self) -> float:
        """Share of the wall time per flight (per slot) beyond the flight's own loop."""
        return self._overhead(self.wall_s)

    @property
    def steady_overhead(self) -> float:
        """The same without the study's fixed cost (``fixed_s``)."""
        return self._overhead(self.wall_s - self.fixed_s)

    def _overhead(self, wall_s: float) -> float:
        per_flight_s = self.jobs * wall_s / self.flights
        return (per_flight_s - statistics.mean(self.loop_s)) / per_flight_s

    def line(self) -> str:
        return (
            f"{self.engine:>5} {self.jobs} job(s): {self.wall_s:6.1f} s wall, {self.flights_per_s:5.2f} flights/s, "
            f"{self.cpu_s:6.1f} CPU s, loop {statistics.mean(self.loop_s):.3f} s/flight "
            f"(min {min(self.loop_s):.3f}, max {max(self.loop_s):.3f}), overhead {100 * self.overhead:5.1f} %, "
            f"fixed {self.fixed_s:.1f} s, steady overhead {100 * self.steady_overhead:5.1f} %"
        )


def time_sweep(engine: str, flights: int, jobs: int, ray: bool, netns: list[str]) -> Run:
    """One fresh ``annpd sweep`` of ``flights`` hover flights on the first ``jobs`` cores."""
    with tempfile.TemporaryDirectory(prefix="annpd-bench-") as folder:
        study = Path(folder) / "bench.toml"
        study.write_text(
            f'name = "bench"\nmission = "{REPO / "missions" / "hover.toml"}"\ncontrollers = ["pid"]\n'
            f'seeds = "1-{flights}"\n'
        )
        out = Path(folder) / "out"
        command = [sys.executable, "-m", "annpd_cli", "sweep", str(study), "--out", str(out)]
        command += ["--jobs", str(jobs), "--json"] + (["--ray", "auto"] if ray else [])
        taskset = shutil.which("taskset")
        pin = [taskset, "-c", ",".join(str(cpu) for cpu in range(jobs))] if taskset else []
        env = dict(os.environ, ANNPD_STUDY_WORKERS=engine)
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        elapsed = _timed([*netns, *pin, *command], env)
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu_s = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
        fixed_s = _timed([*netns, *pin, *command], env)  # every flight done: start-up, table, figures
        loops = [_loop_s(log) for log in out.rglob("vehicle.log")]
        if len(loops) != flights:
            raise SystemExit(f"expected {flights} vehicle logs, found {len(loops)}")
        return Run(engine + (" ray" if ray else ""), jobs, flights, elapsed, cpu_s, loops, fixed_s)


def _timed(command: list[str], env: dict[str, str]) -> float:
    """Wall seconds of ``command`` (run from the repository root), which must succeed."""
    start = time.perf_counter()
    done = subprocess.run(command, capture_output=True, text=True, cwd=REPO, env=env)
    elapsed = time.perf_counter() - start
    if done.returncode != 0:
        raise SystemExit(f"sweep failed: {done.stderr.strip().splitlines()[-3:]}")
    return elapsed


def _loop_s(vehicle_log: Path) -> float:
    """The wall seconds the vehicle's loop ran, from its log's last line."""
    match = _LOOP_WALL.search(vehicle_log.read_text(encoding="utf-8", errors="replace"))
    if match is None:
        raise SystemExit(f"{vehicle_log}: no 'stopped at' line")
    return float(match["wall_s"])


def _spread(values: list[float]) -> str:
    return f"{statistics.median(values):.2f} (min {min(values):.2f}, max {max(values):.2f})"


def report(runs: list[Run], engines: list[str]) -> None:
    """Per engine: flights/s and overhead, median and spread; then warm over cold and 2 jobs over 1."""
    for engine in engines:
        for jobs in (1, 2):
            mine = [run for run in runs if run.engine == engine and run.jobs == jobs]
            if mine:
                rates = _spread([r.flights_per_s for r in mine])
                overheads = _spread([100 * r.overhead for r in mine])
                steady = _spread([100 * r.steady_overhead for r in mine])
                print(
                    f"{engine:>5} {jobs} job(s), {len(mine)} run(s): flights/s {rates}, overhead % {overheads}, "
                    f"steady {steady}"
                )
        one = [r.flights_per_s for r in runs if r.engine == engine and r.jobs == 1]
        two = [r.flights_per_s for r in runs if r.engine == engine and r.jobs == 2]
        if one and two:
            ratios = [b / a for a, b in zip(one, two, strict=False)]
            print(f"{engine:>5} 2 jobs over 1 (per round): {_spread(ratios)}")
    if "cold" in engines and "warm" in engines:
        for jobs in (1, 2):
            cold = [r.flights_per_s for r in runs if r.engine == "cold" and r.jobs == jobs]
            warm = [r.flights_per_s for r in runs if r.engine == "warm" and r.jobs == jobs]
            if cold and warm:
                ratios = [w / c for c, w in zip(cold, warm, strict=False)]
                print(f"warm over cold, {jobs} job(s) (per round): {_spread(ratios)} (goal >= 3x)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--flights", type=int, default=40)
    parser.add_argument("--rounds", type=int, default=2, help="each engine and job count this many times, alternated")
    parser.add_argument("--engines", default="cold,warm", help="comma-separated: cold, warm")
    parser.add_argument("--jobs", default="1,2", help="comma-separated job counts")
    parser.add_argument("--ray", action="store_true", help="also a local Ray instance, 2 jobs, per engine")
    args = parser.parse_args()
    engines = args.engines.split(",")
    netns = private_netns_prefix()
    runs: list[Run] = []
    for _ in range(args.rounds):
        for jobs in (int(text) for text in args.jobs.split(",")):
            for engine in engines:
                runs.append(time_sweep(engine, args.flights, jobs, False, netns))
                print(runs[-1].line(), flush=True)
        if args.ray and netns:
            for engine in engines:
                print(time_sweep(engine, args.flights, 2, True, netns).line(), flush=True)
    report(runs, engines)


if __name__ == "__main__":
    main()
