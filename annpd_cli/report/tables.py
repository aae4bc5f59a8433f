"""``annpd report``: summaries, a Table-1-style rich table and the figures of logged flights."""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from rich.table import Table

from annpd_cli.flightlog import MetricsParams, build_summary, read_meta
from annpd_cli.flightlog.metrics import DEFAULT_METRICS_PARAMS
from annpd_cli.report.flights import flight_label, unique_labels

# (row name, value of a summary) for the table, in the order shown; the metrics are defined in
# annpd_cli.flightlog.metrics and build_summary.
_ROWS: list[tuple[str, Callable[[dict[str, Any]], object]]] = [
    ("completed", lambda s: s["completed"]),
    ("landed", lambda s: s["landed"]),
    ("crashed", lambda s: s["crashed"]),
    # summary.json's ground_contact: outside takeoff and land (the land phase's is an event, not this)
    ("unplanned ground contact at (s)", lambda s: s["ground_contact"] and s["ground_contact"]["t_s"]),
    ("duration (s)", lambda s: s["duration_s"]),
    ("mean Euclidean error (m)", lambda s: s["tracking"]["mean_error_m"]),
    ("MAE north x (m)", lambda s: s["tracking"]["mae_m"]["x"]),
    ("MAE east y (m)", lambda s: s["tracking"]["mae_m"]["y"]),
    ("MAE down z (m)", lambda s: s["tracking"]["mae_m"]["z"]),
    ("RMSE (m)", lambda s: s["tracking"]["rmse_m"]),
    ("max error (m)", lambda s: s["tracking"]["max_error_m"]),
    ("max ground speed (m/s)", lambda s: s["max_speed_mps"]),
    ("max acceleration (m/s²)", lambda s: s["max_accel_mps2"]),
    ("landing error (m)", lambda s: s["landing"]["error_m"]),
    ("landing fallback", lambda s: s["landing"].get("fallback")),
    ("motor failure at (s)", lambda s: s["failure"] and s["failure"]["t_s"]),
    ("altitude drop after failure (m)", lambda s: s["failure"] and s["failure"]["altitude_drop_m"]),
    ("mean error after failure (m)", lambda s: s["failure"] and s["failure"]["mean_error_after_m"]),
    # summary.json's detection: what the failure monitor found (not what annpd commanded, above)
    ("failure detected at (s)", lambda s: s.get("detection") and s["detection"]["t_s"]),
    ("detected by", lambda s: s.get("detection") and s["detection"]["by"]),
    ("detection latency (s)", lambda s: s.get("detection") and s["detection"]["latency_s"]),
    ("response", lambda s: s.get("response") and s["response"]["action"]),
    ("PX4 took over in", lambda s: s.get("takeover") and s["takeover"]["mode"]),
]


def format_value(value: object) -> str:
    """A table cell: booleans as yes/no, numbers to 3 decimals, missing values as a dash."""
    if value is None:
        return "–"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return f"{value:.3f}"
    return str(value)


def summary_table(
    summaries: list[dict[str, Any]], title: str = "Flight metrics", controller_labels: Sequence[str | None] = ()
) -> Table:
    """A rich table with one column per flight (controller and seed) and one row per metric.

    Rows: the verdicts, duration, tracking metrics, speed, acceleration, landing and failure
    metrics of ``build_summary``, then the mean error of every phase flown. ``controller_labels``:
    each flight's controller label as its log records it (else the one annpd knows).
    """
    table = Table(title=title)
    table.add_column("metric", style="bold")
    given = list(controller_labels) or [None] * len(summaries)
    labels = unique_labels(
        [flight_label(s["controller"], s["seed"], label) for s, label in zip(summaries, given, strict=True)]
    )
    for label in labels:
        table.add_column(label, justify="right")
    for name, value in _ROWS:
        table.add_row(name, *(format_value(value(summary)) for summary in summaries))
    phase_names: dict[int, str] = {}
    for summary in summaries:
        for phase in summary["phases"]:
            phase_names.setdefault(phase["index"], phase["type"])
    for index in sorted(phase_names):
        cells = []
        for summary in summaries:
            errors = [p["mean_error_m"] for p in summary["phases"] if p["index"] == index]
            cells.append(format_value(errors[0] if errors else None))
        table.add_row(f"phase {index} {phase_names[index]}: mean error (m)", *cells)
    return table


def default_report_dir(log_dirs: Sequence[Path | str]) -> Path:
    """Where ``report`` puts figures by default: ``report/`` in the logs' deepest common folder
    (inside the log directory itself when there is one log)."""
    return Path(os.path.commonpath([str(Path(d).resolve()) for d in log_dirs])) / "report"


def report(
    log_dirs: Sequence[Path | str],
    out_dir: Path | str | None = None,
    dpi: int = 100,
    params: MetricsParams = DEFAULT_METRICS_PARAMS,
) -> tuple[list[dict[str, Any]], Table]:
    """Metrics and figures of logged flights, for ``annpd report LOGDIR...``.

    Recomputes every summary from flight.csv and meta.json (``build_summary``; works on a log
    without summary.json or cut short by a kill), writes the figures (``write_figures``) into
    ``out_dir`` (default ``default_report_dir``) and returns the summaries with a table whose
    caption names the figure folder. Raises ValueError without log directories.
    """
    if not log_dirs:
        raise ValueError("report needs at least one log directory")
    from annpd_cli.report.figures import write_figures  # matplotlib: only when figures are drawn

    summaries = [build_summary(log_dir, params) for log_dir in log_dirs]
    figure_dir = Path(out_dir) if out_dir is not None else default_report_dir(log_dirs)
    write_figures(log_dirs, figure_dir, dpi=dpi, params=params)
    labels = [read_meta(log_dir).get("controller_label") for log_dir in log_dirs]
    table = summary_table(summaries, title=f"Mission '{summaries[0]['mission']}'", controller_labels=labels)
    table.caption = f"figures: {figure_dir}"
    return summaries, table
