"""A logged flight loaded once for the figures and tables: its rows, windows and legend label."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from annpd_cli.flightlog import FlightRows, MetricsParams, read_flight_csv, read_meta
from annpd_cli.flightlog.metrics import (
    DEFAULT_METRICS_PARAMS,
    FailureSegment,
    failure_segment,
    mission_mask,
    touchdown_index,
)
from annpd_cli.plugin.registry import controller_label


@dataclass(frozen=True)
class LoadedFlight:
    """One log directory read back.

    ``mission`` is the mission-window mask (t = 0 to touchdown, ``flightlog.metrics``); ``failure``
    the first motor failure or None; ``label`` the legend name, e.g. ``"ANN-PD s1"``.
    """

    log_dir: Path
    meta: dict[str, Any]
    rows: FlightRows
    mission: np.ndarray
    failure: FailureSegment | None
    label: str


def flight_label(controller: str, seed: int, label: str | None = None) -> str:
    """The legend and column name of a flight: its controller's label (``label``, as its log
    records it, else the one annpd knows) and the seed."""
    return f"{label or controller_label(controller)} s{seed}"


def unique_labels(labels: list[str]) -> list[str]:
    """``labels`` with repeats numbered (``"ANN-PD s1"``, ``"ANN-PD s1 #2"``), so legends stay unambiguous."""
    seen: dict[str, int] = {}
    result = []
    for label in labels:
        seen[label] = seen.get(label, 0) + 1
        result.append(label if seen[label] == 1 else f"{label} #{seen[label]}")
    return result


def load_flights(log_dirs: Sequence[Path | str], params: MetricsParams = DEFAULT_METRICS_PARAMS) -> list[LoadedFlight]:
    """Read every log directory (flight.csv and meta.json), in the given order; ``params`` defines
    touchdown, hence the mission window, as in ``build_summary``."""
    loaded = []
    for log_dir in map(Path, log_dirs):
        meta = read_meta(log_dir)
        rows = read_flight_csv(log_dir)
        mission = mission_mask(rows, touchdown_index(rows, params))
        failure = failure_segment(rows, mission) if mission.any() else None
        label = flight_label(meta["controller"], meta["seed"], meta.get("controller_label"))
        loaded.append((log_dir, meta, rows, mission, failure, label))
    labels = unique_labels([item[-1] for item in loaded])
    return [LoadedFlight(*item[:-1], label) for item, label in zip(loaded, labels, strict=True)]
