"""``annpd compare``: every controller × seed on the built-in vehicle, in parallel, and Table 1.

Each run is a separate ``annpd fly --speed max --json`` process with its own built-in vehicle and
ports (``annpd_cli.flight.job``). The result holds mean ± standard deviation over seeds of each
metric, the published results the controllers declare beside ours (the paper's Table 1 for the
built-in three) and the ratios of mean errors each declares (ANN-PD's to each baseline's).
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

from rich.table import Table

from .flight.job import FlightJob, FlightResult, run_flight_jobs
from .plugin.builtin import BUILTINS
from .plugin.declaration import ControllerInfo
from .plugin.registry import controller_label, declared_ratios


def _get(summary: dict[str, Any], *path: str) -> float | None:
    value: Any = summary
    for key in path:
        if not isinstance(value, dict) or value.get(key) is None:
            return None
        value = value[key]
    return float(value)


# (key in compare.json, label, unit, how to read it from a summary.json)
METRICS: list[tuple[str, str, str, Callable[[dict[str, Any]], float | None]]] = [
    ("mean_error_m", "mean error", "m", lambda s: _get(s, "tracking", "mean_error_m")),
    ("mae_x_m", "MAE north", "m", lambda s: _get(s, "tracking", "mae_m", "x")),
    ("mae_y_m", "MAE east", "m", lambda s: _get(s, "tracking", "mae_m", "y")),
    ("mae_z_m", "MAE down", "m", lambda s: _get(s, "tracking", "mae_m", "z")),
    ("rmse_m", "RMSE", "m", lambda s: _get(s, "tracking", "rmse_m")),
    ("max_speed_mps", "max speed", "m/s", lambda s: _get(s, "max_speed_mps")),
    ("max_accel_mps2", "max acceleration", "m/s²", lambda s: _get(s, "max_accel_mps2")),
    ("landing_error_m", "landing error", "m", lambda s: _get(s, "landing", "error_m")),
    ("altitude_drop_m", "altitude drop after failure", "m", lambda s: _get(s, "failure", "altitude_drop_m")),
]


class CompareError(ValueError):
    """Bad compare arguments; the message is one line."""


def default_out_dir(mission_name: str) -> Path:
    """Where ``annpd compare`` writes without ``--out``: ``logs/compare-<mission>``."""
    return Path("logs") / f"compare-{mission_name}"


def parse_seeds(text: str, option: str | None = "--seeds") -> list[int]:
    """Seeds from ``"1-10"``, ``"3"`` or ``"1,4,7-9"``; an error names ``option`` and the text
    (None: the text alone, for a file's field that names itself).

    Raises:
        CompareError: not of that form, or empty.
    """
    named = f"{option} {text!r}" if option else repr(text)
    seeds: list[int] = []
    for part in text.split(","):
        first, dash, last = part.strip().partition("-")
        try:
            low, high = int(first), int(last if dash else first)
        except ValueError:
            raise CompareError(f"{named}: use a list such as 1-10 or 1,3,5") from None
        if high < low:
            raise CompareError(f"{named}: range {part.strip()!r} runs backwards")
        seeds.extend(range(low, high + 1))
    return list(dict.fromkeys(seeds))


def parse_gains_options(values: Sequence[str], controllers: Sequence[ControllerInfo]) -> dict[str, Path]:
    """The gains file of each controller (by name) from ``--gains`` values, each file read and
    checked once.

    A value is ``CONTROLLER=FILE`` (that controller's gains file) or a bare ``FILE``, for the
    controller the file names (``control.gains_file``).

    Raises:
        CompareError: a controller not among ``controllers``, or two files for one controller.
        GainsError: a bad gains file, or one of another controller than ``CONTROLLER=``.
    """
    from .control import load_gains, load_gains_file

    flown = {info.name: info for info in controllers}
    chosen: dict[str, Path] = {}
    for value in values:
        name, equals, rest = value.partition("=")
        if equals and name in flown:
            path = Path(rest)
            load_gains(path, flown[name])
            controller = name
        else:
            path = Path(value)
            from .plugin.registry import known_controllers

            controller = load_gains_file(path, known_controllers())[0].name
        if controller not in flown:
            raise CompareError(f"--gains {value}: {controller} is not among the controllers flown")
        if controller in chosen:
            raise CompareError(f"--gains {value}: {controller} already has {chosen[controller]}")
        chosen[controller] = path
    return chosen


def run_compare(
    mission_path: Path,
    mission_name: str,
    controllers: list[ControllerInfo],
    seeds: list[int],
    jobs: int,
    speed: str,
    out_dir: Path,
    on_done: Callable[[FlightResult], None] | None = None,
    gains_paths: Mapping[str, Path] | None = None,
) -> dict[str, Any]:
    """Fly every controller × seed and aggregate; writes ``compare.json`` and the figures into ``out_dir``.

    Args:
        mission_path: the mission file.
        mission_name: its name (for the result).
        controllers: the controllers flown (``plugin.registry.find_controller``).
        seeds: vehicle seeds (wind, turbulence, sensor noise).
        jobs: parallel flights.
        speed: the built-in vehicle's ``--speed`` ("max" = lockstep).
        out_dir: output folder (created); each flight logs into ``runs/<controller name>-s<seed>/``.
        on_done: called after each flight (the progress bar).
        gains_paths: each controller's gains file (``parse_gains_options``); a controller without
            one flies its defaults.

    Returns:
        The ``compare.json`` object (see the module docstring).
    """
    out_dir.mkdir(parents=True, exist_ok=True)
    gains_paths = dict(gains_paths or {})
    flight_jobs = [
        FlightJob(
            mission_path,
            info.name,
            seed,
            out_dir / "runs" / f"{info.name}-s{seed}",
            speed,
            gains_paths.get(info.name),
            controller_ref=info.ref,
        )
        for seed in seeds
        for info in controllers
    ]
    results = run_flight_jobs(flight_jobs, jobs, on_done)
    result = {
        "mission": mission_name,
        "mission_path": str(mission_path),
        "seeds": seeds,
        "speed": speed,
        "gains": {controller: str(path) for controller, path in gains_paths.items()} or None,
        **aggregate(results, controllers),
    }
    return write_compare(result, results, out_dir)


def aggregate(results: list[FlightResult], controllers: list[ControllerInfo]) -> dict[str, Any]:
    """The statistics of compare.json from the flights' results.

    Returns ``controllers`` (per controller: mean ± std over the flights with a summary of each
    metric of ``METRICS``, and the counts ``completed``, ``crashed``, ``runs``), ``labels`` (each
    one's label), ``ratios`` (the mean-error ratios the controllers declare, ``compared_with``,
    None without both), ``paper`` and ``paper_ratios`` (the published results they declare,
    ``paper_results``: the paper's Table 1 for the built-in three), ``runs`` (the summary.json of
    every flight that wrote one) and ``failed_runs`` (each flight that exited non-zero, with its
    error line). The built-in controllers' declarations count whether flown or not.
    """
    per_controller = {info.name: _controller_stats(results, info.name) for info in controllers}
    known = {**BUILTINS, **{info.name: info for info in controllers}}
    ratios = declared_ratios(info.name for info in controllers)
    paper = {name: dict(info.paper_results) for name, info in known.items() if info.paper_results}
    return {
        "controllers": per_controller,
        "labels": {info.name: info.label for info in controllers},
        "ratios": {key: _error_ratio(per_controller, top, bottom) for key, top, bottom in ratios},
        "paper": paper,
        "paper_ratios": {
            key: paper[top]["mean_error_m"] / paper[bottom]["mean_error_m"]
            for key, top, bottom in ratios
            if "mean_error_m" in paper.get(top, {}) and "mean_error_m" in paper.get(bottom, {})
        },
        "runs": [
            str(r.log_dir / "summary.json")
            for r in results
            if r.log_dir is not None and (r.log_dir / "summary.json").is_file()
        ],
        "failed_runs": [
            {"controller": r.job.controller, "seed": r.job.seed, "error": r.error} for r in results if r.error
        ],
    }


def write_compare(result: dict[str, Any], results: list[FlightResult], out_dir: Path) -> dict[str, Any]:
    """Draw the figures of the first seed's flights into ``out_dir/figures``, then write ``result``
    (which names its ``seeds``) with their paths (``figures``) as ``out_dir/compare.json``; returns it."""
    first_seed = result["seeds"][0]
    figure_logs = [r.log_dir for r in results if r.job.seed == first_seed and r.log_dir is not None]
    figures: list[str] = []
    if figure_logs:
        from .report import write_figures  # matplotlib: only when there is something to draw

        figures = [str(path) for path in write_figures(figure_logs, out_dir / "figures")]
    result = {**result, "figures": figures}
    (out_dir / "compare.json").write_text(json.dumps(result, indent=2))
    return result


def _controller_stats(results: list[FlightResult], controller: str) -> dict[str, Any]:
    """One controller's entry of compare.json's ``controllers``."""
    summaries = [r.summary for r in results if r.job.controller == controller and r.summary is not None]
    entry: dict[str, Any] = {
        key: mean_std([v for v in (read(s) for s in summaries) if v is not None]) for key, _, _, read in METRICS
    }
    entry["completed"] = sum(1 for s in summaries if s.get("completed"))
    entry["crashed"] = sum(1 for s in summaries if s.get("crashed"))
    entry["runs"] = sum(1 for r in results if r.job.controller == controller)
    return entry


def _error_ratio(per_controller: dict[str, dict[str, Any]], top: str, bottom: str) -> float | None:
    """Mean error of ``top`` over that of ``bottom``; None when either is missing (or the bottom 0)."""
    if top not in per_controller or bottom not in per_controller:
        return None
    numerator = per_controller[top]["mean_error_m"]["mean"]
    denominator = per_controller[bottom]["mean_error_m"]["mean"]
    return float(numerator / denominator) if numerator is not None and denominator else None


def mean_std(values: list[float]) -> dict[str, Any]:
    """Mean and sample standard deviation (n − 1; 0 for one value) and the count."""
    n = len(values)
    if n == 0:
        return {"mean": None, "std": None, "n": 0}
    mean = sum(values) / n
    std = math.sqrt(sum((v - mean) ** 2 for v in values) / (n - 1)) if n > 1 else 0.0
    return {"mean": mean, "std": std, "n": n}


def _cell(stats: dict[str, Any], runs: int, digits: int = 3) -> str:
    """mean ± std, with the count when some flights gave no value (so unequal means are visible)."""
    if stats["mean"] is None:
        return "-"
    count = f" (n={stats['n']})" if stats["n"] < runs else ""
    return f"{stats['mean']:.{digits}f} ± {stats['std']:.{digits}f}{count}"


def compare_table(result: dict[str, Any]) -> Table:
    """Table 1 as a rich table: ours (mean ± std over seeds) beside the paper's, and the ratios."""
    controllers = list(result["controllers"])
    labels: dict[str, str] = result.get("labels") or {}

    def label_of(name: str) -> str:
        return labels.get(name) or controller_label(name)

    table = Table(title=f"{result['mission']}: {len(result['seeds'])} seeds, mean ± std")
    table.add_column("metric")
    for controller in controllers:
        table.add_column(label_of(controller), justify="right")
        table.add_column("paper", justify="right", style="dim")
    for key, label, unit, _ in METRICS:
        cells = []
        for controller in controllers:
            entry = result["controllers"][controller]
            cells.append(_cell(entry[key], entry["runs"]))
            paper = result["paper"].get(controller, {}).get(key)
            cells.append(f"{paper:.3f}" if paper is not None else "")
        table.add_row(f"{label} ({unit})", *cells)
    completed = []
    for controller in controllers:
        entry = result["controllers"][controller]
        completed += [
            f"{entry['completed']}/{entry['runs']}" + (f", {entry['crashed']} crashed" if entry["crashed"] else ""),
            "",
        ]
    table.add_row("completed", *completed)
    captions = []
    for key, ratio in result["ratios"].items():
        if ratio is None:
            continue
        top, _, bottom = key.partition("_over_")
        paper = result["paper_ratios"].get(key)
        published = f" (paper {paper:.3f})" if paper is not None else ""
        captions.append(f"{label_of(top)} / {label_of(bottom)} mean error: {ratio:.3f}{published}")
    table.caption = "; ".join(captions)
    return table
