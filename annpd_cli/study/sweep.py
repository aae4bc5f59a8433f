"""``annpd sweep``: every grid cell × controller × seed of a study, on an engine, into a results table.

Flights already in ``results.csv`` (same grid values, controller, seed and digest) are skipped;
each one that ends with a summary is appended to the table at once; one that ends without
(it never flew, its worker was lost) is reported and left for the next run. Then ``summary.json``
(per grid cell and controller, ``results.aggregate``) and the figures are written from the
table's rows of this study. Ctrl-C (read between flights, ``ctrl_c``) cancels the flights in
progress (``Engine.cancel``) and keeps every flight that ended, so a rerun flies only the rest.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from rich.table import Table

from annpd_cli.plugin.registry import controller_label
from annpd_cli.study.ctrl_c import POLL_S, CtrlC
from annpd_cli.study.engine import Engine, FlownFlight, StudyFlight
from annpd_cli.study.figures import write_study_figures
from annpd_cli.study.results import (
    ERROR_METRIC,
    RESULTS_CSV,
    SUMMARY_JSON,
    ResultsTable,
    aggregate,
    cell_text,
    read_results,
    write_summary,
)
from annpd_cli.study.spec import Study

OnDone = Callable[[FlownFlight, bool], None]
"""Called after each flight: the flight and whether it went into the table."""


class SweepInterrupted(KeyboardInterrupt):
    """Ctrl-C during a sweep: the flights in progress were cancelled, the table kept."""

    def __init__(self, recorded: int, total: int, table: Path) -> None:
        super().__init__(f"interrupted: {recorded} of {total} flights are in {table}; run it again to resume")
        self.message = str(self.args[0])


@dataclass(frozen=True, slots=True)
class PlannedFlight:
    """A flight of the study still to fly, with its grid values and its digest (the table's key)."""

    flight: StudyFlight
    grid_values: tuple[Any, ...]
    digest: str


def flight_digest(mission_digest: str, gains_toml: str | None) -> str:
    """The digest of a flight's inputs: its mission's, and its gains file's when it has one."""
    if gains_toml is None:
        return mission_digest
    return hashlib.sha256(f"{mission_digest}\0{gains_toml}".encode()).hexdigest()[:16]


def plan(study: Study, out_dir: Path, table: ResultsTable) -> tuple[list[PlannedFlight], int]:
    """The flights of ``study`` not in ``table`` yet (cell by cell, then seed, then controller) and
    how many were skipped because they are."""
    done = table.keys()
    todo: list[PlannedFlight] = []
    skipped = 0
    for cell in study.cells:
        texts = [cell_text(value) for value in cell.values]
        for seed in study.seeds:
            for controller in study.controllers:
                gains = study.gains.get(controller)
                digest = flight_digest(cell.bundle.digest, gains)
                if table.key_of(texts, controller, seed, digest) in done:
                    skipped += 1
                    continue
                flight = StudyFlight(
                    tag=f"{cell.bundle.digest}/{controller}-s{seed}",
                    mission=cell.bundle,
                    controller=controller,
                    seed=seed,
                    gains_toml=gains,
                    out_dir=str(out_dir.resolve()),
                    log_subdir=f"runs/{cell.bundle.digest}/{controller}-s{seed}",
                    study_name=study.name,
                    controller_ref=study.controller_refs[controller],
                )
                todo.append(PlannedFlight(flight, cell.values, digest))
    return todo, skipped


def open_table(study: Study, out_dir: Path) -> ResultsTable:
    """The results table of ``study`` in ``out_dir`` (read when it exists; nothing is written).

    Raises:
        ResultsError: ``out_dir`` holds another study's table.
    """
    return ResultsTable(out_dir / RESULTS_CSV, study.grid_keys)


def run_sweep(
    study: Study, out_dir: Path, engine: Engine, table: ResultsTable, on_done: OnDone | None = None
) -> dict[str, Any]:
    """Fly the flights of ``study`` not yet in ``table`` (``open_table``) on ``engine``, then write
    ``summary.json`` and the figures into ``out_dir``.

    Returns:
        ``{"runs", "completed", "skipped", "failed", "out", "summary"}``: flights in the study,
        flights whose summary says completed (in the table, from this run and earlier ones),
        flights found done, flights of this run that ended without a summary, the output folder,
        and the summary.json object.

    Raises:
        SweepInterrupted: Ctrl-C; the table keeps every flight that ended.
    """
    todo, skipped = plan(study, out_dir, table)
    out_dir.mkdir(parents=True, exist_ok=True)
    by_tag = {planned.flight.tag: planned for planned in todo}
    failed: list[dict[str, Any]] = []

    def keep(flown: FlownFlight) -> None:
        planned = by_tag[flown.flight.tag]
        recorded = flown.summary is not None
        if recorded:
            table.add(planned.grid_values, flown, planned.digest)
        else:
            failed.append(_failure(study, planned, flown))
        if on_done is not None:
            on_done(flown, recorded)

    with CtrlC() as ctrl_c:
        for planned in todo:
            engine.submit(planned.flight)
        while engine.pending and not ctrl_c.pressed:
            for flown in engine.wait(POLL_S):
                keep(flown)
        if ctrl_c.pressed:
            for flown in engine.cancel():
                if flown.summary is not None:  # it ended before it could be stopped: kept too
                    keep(flown)
    if ctrl_c.pressed:  # read again with SIGINT's handler back: one during the last check is not lost
        raise SweepInterrupted(len(_rows_of(study, table)), study.flights, table.path)
    rows = _rows_of(study, table)
    summary = study_summary(study, rows, failed, out_dir)
    return {
        "runs": study.flights,
        "completed": sum(row["completed"] == "true" for row in rows),
        "skipped": skipped,
        "failed": len(failed),
        "out": str(out_dir),
        "summary": summary,
    }


def _failure(study: Study, planned: PlannedFlight, flown: FlownFlight) -> dict[str, Any]:
    grid = dict(zip(study.grid_keys, planned.grid_values, strict=True))
    return {"grid": grid, "controller": flown.flight.controller, "seed": flown.flight.seed, "error": flown.error}


def _rows_of(study: Study, table: ResultsTable) -> list[dict[str, str]]:
    """The table's rows that are flights of ``study`` as it is now (a changed mission's are not)."""
    wanted = set()
    for cell in study.cells:
        texts = [cell_text(value) for value in cell.values]
        for seed in study.seeds:
            for controller in study.controllers:
                digest = flight_digest(cell.bundle.digest, study.gains.get(controller))
                wanted.add(table.key_of(texts, controller, seed, digest))
    rows, seen = [], set()
    for row in table.rows:
        key = table.key_of((row[k] for k in study.grid_keys), row["controller"], int(row["seed"]), row["digest"])
        if key in wanted and key not in seen:
            seen.add(key)
            rows.append(row)
    return rows


def study_summary(
    study: Study, rows: list[dict[str, str]], failed: list[dict[str, Any]], out_dir: Path
) -> dict[str, Any]:
    """Write ``summary.json`` and the figures of ``rows`` into ``out_dir``; returns the summary."""
    figures = write_study_figures(rows, study.grid_keys, study.controllers, out_dir) if rows else []
    summary = {
        "study": study.name,
        "study_path": str(study.path),
        "mission": study.mission.name,
        "mission_path": str(study.mission_path),
        "controllers": list(study.controllers),
        "seeds": list(study.seeds),
        "grid": {key: list(values) for key, values in zip(study.grid_keys, _grid_values(study), strict=True)},
        "gains": {controller: str(path) for controller, path in study.gains_paths.items()} or None,
        "runs": study.flights,
        "in_table": len(rows),
        "cells": aggregate(rows, study.grid_keys, study.controllers),
        "failed_runs": failed,
        "figures": [str(path) for path in figures],
    }
    write_summary(out_dir, summary)
    return summary


def _grid_values(study: Study) -> list[list[Any]]:
    columns: list[list[Any]] = [[] for _ in study.grid_keys]
    for cell in study.cells:
        for column, value in zip(columns, cell.values, strict=True):
            if value not in column:
                column.append(value)
    return columns


def is_study_folder(path: Path) -> bool:
    """True when ``path`` holds a study's ``results.csv``."""
    return (path / RESULTS_CSV).is_file()


def redraw(out_dir: Path) -> dict[str, Any]:
    """``annpd report`` on a study folder: summary.json and the figures anew from results.csv alone
    (every row; the controllers in the order they appear). Keeps what the old summary.json said
    about the study and this folder's failed flights.

    Raises:
        ResultsError: results.csv is not a study's table.
        OSError, ValueError: a file cannot be read.
    """
    grid_keys, rows = read_results(out_dir / RESULTS_CSV)
    controllers = list(dict.fromkeys(row["controller"] for row in rows))
    old: Mapping[str, Any] = {}
    summary_path = out_dir / SUMMARY_JSON
    if summary_path.is_file():
        old = json.loads(summary_path.read_text(encoding="utf-8"))
    figures = write_study_figures(rows, grid_keys, controllers, out_dir) if rows else []
    summary = {
        **old,
        "controllers": controllers,
        "in_table": len(rows),
        "cells": aggregate(rows, grid_keys, controllers),
        "figures": [str(path) for path in figures],
    }
    write_summary(out_dir, summary)
    return summary


def summary_table(summary: Mapping[str, Any]) -> Table:
    """The study's summary as a rich table: one row per grid cell, per controller the mean error ±
    std over its flights (with the count when not every flight gave one) and the flights
    completed, then ANN-PD's mean error over each baseline's."""
    controllers = summary["controllers"]
    cells = summary["cells"]
    keys = list(cells[0]["grid"]) if cells else []
    table = Table(title=f"{summary.get('study', 'study')}: mean error (m), mean ± std over seeds")
    for key in keys:
        table.add_column(key, justify="right")
    for controller in controllers:
        table.add_column(controller_label(controller), justify="right")
    ratio_keys = [
        key for key in (cells[0]["ratios"] if cells else {}) if any(c["ratios"][key] is not None for c in cells)
    ]
    for key in ratio_keys:
        table.add_column(key.replace("_over_", "/"), justify="right")
    for cell in cells:
        row = [json.dumps(value) if not isinstance(value, str) else value for value in cell["grid"].values()]
        for controller in controllers:
            entry = cell["controllers"].get(controller)
            if entry is None:
                row.append("-")
                continue
            stats = entry[ERROR_METRIC]
            text = "-" if stats["mean"] is None else f"{stats['mean']:.3f} ± {stats['std']:.3f}"
            if stats["n"] < entry["runs"]:
                text += f" (n={stats['n']})"
            row.append(f"{text}  {entry['completed']}/{entry['runs']}")
        row += [f"{cell['ratios'][key]:.3f}" if cell["ratios"][key] is not None else "-" for key in ratio_keys]
        table.add_row(*row)
    return table
