"""A study's results: ``results.csv`` (one row per flight, appended as flights end) and ``summary.json``.

``results.csv`` has one column per grid key (named by the key as written), then ``controller``,
``seed``, ``completed``, every scalar of the flight's summary.json by its dotted name
(``tracking.mean_error_m``, ``landing.error_m``, ...; lists, objects and nulls left out, and the
summary's own ``controller``, ``seed``, ``completed`` and ``log_dir`` given once, in their
columns), then ``digest`` (of the mission after the grid's overrides and of the controller's gains
file), ``host`` and ``log_dir`` (where the flight's log folder is, on that host). A flight is one
row, in the order flights ended; a rerun of the same study skips every flight whose key (grid
values, controller, seed, digest) is in the table. Rows are appended and flushed one at a time,
so an interrupted study keeps every flight that ended; when a flight brings a new column (a motor
failure's ``failure.altitude_drop_m``) the file is written anew, to a temporary name and renamed.

Cells hold grid values as JSON (``5.0``, ``[100.0, 0.0, 3.0]``; strings as they are), booleans
as ``true``/``false``, numbers as Python's shortest repr, and nothing for a missing value.
"""

from __future__ import annotations

import csv
import io
import json
import os
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

from annpd_cli.compare import mean_std
from annpd_cli.plugin.registry import declared_ratios
from annpd_cli.study.engine import FlownFlight
from annpd_cli.study.files import write_text_atomically

RESULTS_CSV = "results.csv"
SUMMARY_JSON = "summary.json"
KEY_COLUMNS = ("controller", "seed", "completed")
TAIL_COLUMNS = ("digest", "host", "log_dir")
_SUMMARY_KEYS_IN_COLUMNS = {"controller", "seed", "completed", "log_dir"}

METRICS = (
    "tracking.mean_error_m",
    "tracking.mae_m.x",
    "tracking.mae_m.y",
    "tracking.mae_m.z",
    "tracking.rmse_m",
    "tracking.max_error_m",
    "max_speed_mps",
    "max_accel_mps2",
    "landing.error_m",
    "failure.altitude_drop_m",
    "failure.mean_error_after_m",
    "duration_s",
)
"""The summary.json metrics a study's summary gives mean ± std of, by their dotted names."""
ERROR_METRIC = "tracking.mean_error_m"


class ResultsError(ValueError):
    """A results table that is not this study's; the message is one line."""


def cell_text(value: Any) -> str:
    """A grid value as its results.csv cell (strings as they are, anything else as JSON)."""
    return value if isinstance(value, str) else json.dumps(value)


def cell_value(text: str) -> Any:
    """A results.csv cell back as a value: JSON where it parses, else the text."""
    try:
        return json.loads(text)
    except json.JSONDecodeError:
        return text


def summary_scalars(summary: Mapping[str, Any], prefix: str = "") -> dict[str, str]:
    """Every scalar of a summary.json by dotted name, as cell text (see the module docstring)."""
    cells: dict[str, str] = {}
    for key, value in summary.items():
        name = f"{prefix}{key}"
        if isinstance(value, Mapping):
            cells.update(summary_scalars(value, f"{name}."))
        elif value is None or isinstance(value, list) or (not prefix and key in _SUMMARY_KEYS_IN_COLUMNS):
            continue
        elif isinstance(value, bool):
            cells[name] = "true" if value else "false"
        elif isinstance(value, float):
            cells[name] = repr(value)
        else:
            cells[name] = str(value)
    return cells


class ResultsTable:
    """``results.csv`` of one study: its rows in memory, each new one appended to the file."""

    def __init__(self, path: Path, grid_keys: Sequence[str]) -> None:
        """Open the table at ``path`` (read if it exists; nothing is written until ``add``).

        Raises:
            ResultsError: the file is not a results table of a study with these grid keys.
        """
        self.path = path
        self.grid_keys = tuple(grid_keys)
        self.columns = [*self.grid_keys, *KEY_COLUMNS, *TAIL_COLUMNS]
        self.rows: list[dict[str, str]] = []
        if path.is_file():
            self._read()
        elif path.exists():
            raise ResultsError(f"{path}: not a file")

    def _read(self) -> None:
        with self.path.open(newline="", encoding="utf-8") as handle:
            reader = csv.DictReader(handle)
            header = list(reader.fieldnames or [])
            rows = list(reader)
        head = len(self.grid_keys) + len(KEY_COLUMNS)
        if header[:head] != [*self.grid_keys, *KEY_COLUMNS] or tuple(header[-len(TAIL_COLUMNS) :]) != TAIL_COLUMNS:
            written = ", ".join(header[: max(0, header.index("controller"))]) if "controller" in header else "?"
            raise ResultsError(
                f"{self.path}: holds the results of a study with grid keys [{written}], not "
                f"[{', '.join(self.grid_keys)}]: give another --out"
            )
        self.columns = header
        self.rows = [{key: value or "" for key, value in row.items() if key is not None} for row in rows]
        for number, row in enumerate(self.rows, start=2):
            if not row["seed"].isdecimal() or not row["digest"]:
                raise ResultsError(f"{self.path}:{number}: not a row of a study's results (seed {row['seed']!r})")

    @staticmethod
    def key_of(grid_texts: Iterable[str], controller: str, seed: int, digest: str) -> tuple[Any, ...]:
        """The key that says two flights are the same: grid values, controller, seed, digest."""
        return (*grid_texts, controller, str(seed), digest)

    def keys(self) -> set[tuple[Any, ...]]:
        """The key of every row in the table."""
        return {
            self.key_of((row[k] for k in self.grid_keys), row["controller"], int(row["seed"]), row["digest"])
            for row in self.rows
        }

    def add(self, grid_values: Sequence[Any], flown: FlownFlight, digest: str) -> dict[str, str]:
        """Append the row of a flown flight (it must have a summary) and flush it; returns the row."""
        assert flown.summary is not None  # flights without a summary are not results
        summary = flown.summary
        row = {key: cell_text(value) for key, value in zip(self.grid_keys, grid_values, strict=True)}
        row.update(
            controller=flown.flight.controller,
            seed=str(flown.flight.seed),
            completed="true" if summary.get("completed") else "false",
        )
        row.update(summary_scalars(summary))
        row.update(digest=digest, host=flown.host, log_dir=flown.log_dir or "")
        new = [key for key in row if key not in self.columns]
        self.rows.append(row)
        if new:
            tail = len(TAIL_COLUMNS)
            self.columns = [*self.columns[:-tail], *new, *self.columns[-tail:]]
            self._rewrite()
        else:
            self._append(row)
        return row

    def _line(self, row: Mapping[str, str] | None) -> str:
        buffer = io.StringIO()
        writer = csv.DictWriter(buffer, self.columns, lineterminator="\n")
        if row is None:
            writer.writeheader()
        else:
            writer.writerow({key: row.get(key, "") for key in self.columns})
        return buffer.getvalue()

    def _append(self, row: Mapping[str, str]) -> None:
        fresh = not self.path.is_file()
        self.path.parent.mkdir(parents=True, exist_ok=True)
        with self.path.open("a", encoding="utf-8", newline="") as handle:
            handle.write((self._line(None) if fresh else "") + self._line(row))
            handle.flush()
            os.fsync(handle.fileno())

    def _rewrite(self) -> None:
        write_text_atomically(self.path, self._line(None) + "".join(self._line(row) for row in self.rows))


def _number(text: str | None) -> float | None:
    if not text:
        return None
    try:
        return float(text)
    except ValueError:
        return None


def aggregate(
    rows: Sequence[Mapping[str, str]], grid_keys: Sequence[str], controllers: Sequence[str]
) -> list[dict[str, Any]]:
    """summary.json's ``cells``: per grid cell (in the order first seen) and controller, the counts
    ``runs``, ``completed``, ``crashed`` and mean ± std of each of ``METRICS`` over the rows, and
    the mean-error ratios the controllers declare (``ratios``: ANN-PD's over each baseline's, None
    without both; ``plugin.registry.declared_ratios``)."""
    cells: dict[tuple[str, ...], list[Mapping[str, str]]] = {}
    for row in rows:
        cells.setdefault(tuple(row[key] for key in grid_keys), []).append(row)
    result = []
    for texts, cell_rows in cells.items():
        per_controller: dict[str, Any] = {}
        for controller in controllers:
            mine = [row for row in cell_rows if row["controller"] == controller]
            if not mine:
                continue
            entry: dict[str, Any] = {
                "runs": len(mine),
                "completed": sum(row["completed"] == "true" for row in mine),
                "crashed": sum(row.get("crashed") == "true" for row in mine),
            }
            for metric in METRICS:
                entry[metric] = mean_std([v for v in (_number(row.get(metric)) for row in mine) if v is not None])
            per_controller[controller] = entry
        ratios = {}
        for key, top, bottom in declared_ratios(controllers):
            a = per_controller.get(top, {}).get(ERROR_METRIC, {}).get("mean")
            b = per_controller.get(bottom, {}).get(ERROR_METRIC, {}).get("mean")
            ratios[key] = a / b if a is not None and b else None
        grid = {key: cell_value(text) for key, text in zip(grid_keys, texts, strict=True)}
        result.append({"grid": grid, "controllers": per_controller, "ratios": ratios})
    return result


def read_results(path: Path) -> tuple[list[str], list[dict[str, str]]]:
    """The grid keys (the columns before ``controller``) and the rows of a results.csv.

    Raises:
        ResultsError: the file is not a results table.
    """
    with path.open(newline="", encoding="utf-8") as handle:
        reader = csv.DictReader(handle)
        header = list(reader.fieldnames or [])
        rows = [dict(row) for row in reader]
    if "controller" not in header or tuple(header[-len(TAIL_COLUMNS) :]) != TAIL_COLUMNS:
        raise ResultsError(f"{path}: not a study's results table (no controller, digest, host and log_dir columns)")
    grid_keys = header[: header.index("controller")]
    return grid_keys, [{key: value or "" for key, value in row.items() if key is not None} for row in rows]


def write_summary(out_dir: Path, summary: Mapping[str, Any]) -> Path:
    """Write ``summary.json`` into ``out_dir`` (a temporary name, then a rename); returns its path."""
    path = out_dir / SUMMARY_JSON
    write_text_atomically(path, json.dumps(summary, indent=2))
    return path
