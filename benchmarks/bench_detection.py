"""The failure detectors measured: false alarms over fault-free flights, latency over failure flights.

Fault-free: missions/paper.toml without its failure, seeds 1-20 (its 5 m/s wind and light
turbulence), and the other shipped missions with seed 1 (hover, dash, mapping, figure8,
sih_square), each controller. Failures: paper.toml with each rotor failing in the take-off
(t = 1.5 s, 1.5 m up), the dash (t = 7 s, at about 15 m/s) and the mapping (t = 15 s and the
paper's 21 s), nominal (2.206 kg) and 25 % heavier (2.7575 kg), each controller, seed 1.

The failure is scripted (``--failure scripted``: annpd commands it, the autopilot stops the
motor's output) or one the built-in vehicle makes happen unannounced (``--failure stop``, ``prop``,
``esc``: ``[[event]] announced = false``), with or without ESC telemetry (``--no-esc``) and with
PX4's failure detector on (``--fd``: ``FD_ACT_EN = 1``, ``COM_ACT_FAIL_ACT`` stays 0, a warning);
``--response divert`` makes every failure flight divert to the secure site (the landing error is
then the divert's). Every flight is one ``annpd fly --speed max`` (``annpd_cli.flight.job``).
Prints the tables of docs/results.md, "Failure detection", and writes ``results.json``.

    python benchmarks/bench_detection.py [--jobs 2] [--out DIR] [--seeds 1-20]
        [--failure scripted|stop|prop|esc] [--no-esc] [--fd] [--response continue|divert]
        [--controllers annpd,pid,fcu] [--skip fault-free|failures]
        [--phases takeoff,dash,mapping,"mapping (21 s)"]
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import tempfile
import time
import tomllib
from collections import defaultdict
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))
from annpd_cli.flight.job import FlightJob, FlightResult, run_flight_jobs  # noqa: E402
from annpd_cli.study.toml_text import dumps  # noqa: E402

MISSIONS = REPO / "missions"
OTHER_MISSIONS = ("hover", "dash", "mapping", "figure8", "sih_square")
FAILURE_TIMES_S = {"takeoff": 1.5, "dash": 7.0, "mapping": 15.0, "mapping (21 s)": 21.0}
MASSES_KG = (2.206, 2.7575)
DETECTORS = ("px4_event", "px4_text", "px4_health", "motor_output", "esc_telemetry", "model_free")


def _paper(vehicle: dict[str, Any], failure: dict[str, Any] | None, event: dict[str, Any] | None) -> dict[str, Any]:
    """paper.toml with ``vehicle`` merged into its [vehicle], its event replaced by ``event``."""
    document = tomllib.loads((MISSIONS / "paper.toml").read_text())
    document["vehicle"] = {**document["vehicle"], **vehicle}
    document.pop("event", None)
    if event is not None:
        document["event"] = [event]
    if failure is not None:
        document["failure"] = failure
    return document


def _vehicle(args: argparse.Namespace) -> dict[str, Any]:
    vehicle: dict[str, Any] = {}
    if args.no_esc:
        vehicle["esc_telemetry"] = False
    if args.fd:
        vehicle["params"] = {"FD_ACT_EN": 1}
    return vehicle


def _write(folder: Path, name: str, document: dict[str, Any]) -> Path:
    document = {**document, "name": name}
    path = folder / f"{name}.toml"
    path.write_text(dumps(document))
    return path


def fault_free_jobs(args: argparse.Namespace, folder: Path) -> list[tuple[dict[str, Any], FlightJob]]:
    """(what the flight is, its job) of every fault-free flight."""
    jobs = []
    paper = _write(folder, "paper-fault-free", _paper(_vehicle(args), None, None))
    for controller in args.controllers:
        for seed in args.seeds:
            label = {"kind": "fault-free", "mission": "paper", "controller": controller, "seed": seed}
            jobs.append((label, FlightJob(paper, controller, seed, folder / "logs" / f"ff-{controller}-{seed}")))
        for mission in OTHER_MISSIONS:
            document = tomllib.loads((MISSIONS / f"{mission}.toml").read_text())
            document.pop("event", None)
            for phase in document["phase"]:  # a trajectory's CSV stays beside the shipped mission
                if "file" in phase:
                    phase["file"] = str(MISSIONS / phase["file"])
            path = _write(folder, f"{mission}-fault-free", document)
            label = {"kind": "fault-free", "mission": mission, "controller": controller, "seed": 1}
            jobs.append((label, FlightJob(path, controller, 1, folder / "logs" / f"ff-{controller}-{mission}")))
    return jobs


def failure_jobs(args: argparse.Namespace, folder: Path) -> list[tuple[dict[str, Any], FlightJob]]:
    """(what the flight is, its job) of every failure flight."""
    jobs = []
    failure = {"response": args.response}
    for phase in args.phases:
        t_s = FAILURE_TIMES_S[phase]
        for motor in range(1, 7):
            for mass_kg in MASSES_KG:
                event: dict[str, Any] = {"type": "motor_failure", "motor": motor, "at_s": t_s}
                if args.failure != "scripted":
                    event |= {"announced": False, "kind": args.failure}
                document = _paper({**_vehicle(args), "mass_kg": mass_kg}, failure, event)
                name = f"fail-m{motor}-t{t_s:g}-{mass_kg:g}kg"
                path = _write(folder, name, document)
                for controller in args.controllers:
                    label = {"kind": "failure", "phase": phase, "motor": motor, "mass_kg": mass_kg}
                    label |= {"controller": controller}
                    jobs.append((label, FlightJob(path, controller, 1, folder / "logs" / f"{name}-{controller}")))
    return jobs


def _outcome(label: dict[str, Any], result: FlightResult) -> dict[str, Any]:
    """What one flight found: its detectors' latencies, the model-free margin, the landing."""
    summary = result.summary or {}
    detection = summary.get("detection") or {}
    meta_path = result.log_dir / "meta.json" if result.log_dir is not None else None
    report = json.loads(meta_path.read_text()).get("detectors", {}) if meta_path and meta_path.is_file() else {}
    return {
        **label,
        "completed": summary.get("completed"),
        "crashed": summary.get("crashed"),
        "landing_error_m": (summary.get("landing") or {}).get("error_m"),
        "detectors": {d["by"]: d["latency_s"] for d in detection.get("detectors", [])},
        "model_free_peak_mps": report.get("model_free_peak_mps"),
        "error": result.error,
    }


def _stats(values: list[float]) -> str:
    if not values:
        return "–"
    return f"{statistics.median(values):.2f} / {max(values):.2f}"


def fault_free_table(outcomes: list[dict[str, Any]]) -> str:
    """Per controller and mission: flights, false alarms by detector, the model-free peak."""
    lines = [
        "| controller | missions | flights | flights with a detection | by | model-free peak (m/s), median / max |",
        "|---|---|---|---|---|---|",
    ]
    groups: dict[tuple[str, str], list[dict[str, Any]]] = defaultdict(list)
    for o in outcomes:
        groups[o["controller"], "paper, seeds" if o["mission"] == "paper" else "the others"].append(o)
    for (controller, missions), group in sorted(groups.items()):
        alarms = [o for o in group if o["detectors"]]
        by = sorted({d for o in alarms for d in o["detectors"]})
        peaks = [o["model_free_peak_mps"] for o in group if o["model_free_peak_mps"] is not None]
        lines.append(
            f"| {controller} | {missions} | {len(group)} | {len(alarms)} | {', '.join(by) or '–'} | {_stats(peaks)} |"
        )
    return "\n".join(lines)


def failure_table(outcomes: list[dict[str, Any]]) -> str:
    """Per controller and phase: each detector's detections and latency (median / max), the
    landing error, crashes."""
    header = "| controller | phase | flights | " + " | ".join(
        f"{d}: found, latency (s) median / max" for d in DETECTORS
    )
    lines = [header + " | landing error (m) median / max | crashed |", "|---" * (5 + len(DETECTORS)) + "|"]
    groups: dict[tuple[str, str], list[dict[str, Any]]] = defaultdict(list)
    for o in outcomes:
        groups[o["controller"], o["phase"]].append(o)
    for (controller, phase), group in sorted(
        groups.items(), key=lambda item: (item[0][0], FAILURE_TIMES_S[item[0][1]])
    ):
        cells = []
        for detector in DETECTORS:
            latencies = [o["detectors"][detector] for o in group if detector in o["detectors"]]
            cells.append(f"{len(latencies)}/{len(group)}, {_stats(latencies)}" if latencies else "–")
        errors = [o["landing_error_m"] for o in group if o["landing_error_m"] is not None]
        crashed = sum(bool(o["crashed"]) for o in group)
        lines.append(f"| {controller} | {phase} | {len(group)} | {' | '.join(cells)} | {_stats(errors)} | {crashed} |")
    return "\n".join(lines)


def _seeds(text: str) -> list[int]:
    low, _, high = text.partition("-")
    return list(range(int(low), int(high or low) + 1))


def _phases(text: str) -> list[str]:
    phases = [phase.strip() for phase in text.split(",")]
    unknown = [phase for phase in phases if phase not in FAILURE_TIMES_S]
    if unknown:
        raise argparse.ArgumentTypeError(f"unknown phase {unknown[0]!r}: one of {', '.join(FAILURE_TIMES_S)}")
    return phases


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--out", type=Path, default=None)
    parser.add_argument("--seeds", type=_seeds, default=_seeds("1-20"))
    parser.add_argument("--failure", choices=("scripted", "stop", "prop", "esc"), default="scripted")
    parser.add_argument("--no-esc", action="store_true")
    parser.add_argument("--fd", action="store_true")
    parser.add_argument("--response", choices=("continue", "divert", "land"), default="continue")
    parser.add_argument("--controllers", type=lambda text: text.split(","), default=["annpd", "pid", "fcu"])
    parser.add_argument("--skip", choices=("fault-free", "failures"), default=None)
    parser.add_argument("--phases", type=_phases, default=list(FAILURE_TIMES_S))
    args = parser.parse_args()
    folder = args.out or Path(tempfile.mkdtemp(prefix="annpd-bench-detection-"))
    folder.mkdir(parents=True, exist_ok=True)
    jobs = [] if args.skip == "fault-free" else fault_free_jobs(args, folder)
    jobs += [] if args.skip == "failures" else failure_jobs(args, folder)
    started = time.monotonic()
    results = run_flight_jobs([job for _, job in jobs], args.jobs)
    outcomes = [_outcome(label, result) for (label, _), result in zip(jobs, results, strict=True)]
    (folder / "results.json").write_text(json.dumps({"options": vars(args) | {"out": str(folder)}, "flights": outcomes},
                                                    indent=1, default=str))  # fmt: skip
    options = f"failure {args.failure}, ESC telemetry {'off' if args.no_esc else 'on'}, FD_ACT_EN {int(args.fd)}"
    print(f"{len(outcomes)} flights in {time.monotonic() - started:.0f} s ({options}); results in {folder}")
    fault_free = [o for o in outcomes if o["kind"] == "fault-free"]
    if fault_free:
        print("\nFault-free flights:\n" + fault_free_table(fault_free))
    failures = [o for o in outcomes if o["kind"] == "failure"]
    if failures:
        print(f"\nFailure flights (response {args.response}):\n" + failure_table(failures))
    broken = [o for o in outcomes if o["error"] and not o["completed"]]
    for o in broken:
        print(f"not completed: {o}")


if __name__ == "__main__":
    main()
