"""``annpd report``: flight log folders, or one study folder, checked and reported."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from annpd_cli.commands.errors import BadInput


def report_flights(log_dirs: Sequence[Path], out: Path | None) -> tuple[list[dict[str, Any]], Any]:
    """``report.report`` of flight log folders: their summaries and Table 1 (a rich table).

    Raises:
        BadInput: a folder without flight.csv, or one the report cannot use.
        FlightLogError: a log file that cannot be read (names the file, the line and the column or key).
    """
    from annpd_cli.flightlog.errors import FlightLogError
    from annpd_cli.report import report

    for path in log_dirs:
        if not (path / "flight.csv").is_file():
            raise BadInput(f"{path}: not a flight log folder (no flight.csv)")
    try:
        return report(log_dirs, out_dir=out)
    except FlightLogError:
        raise
    except (OSError, ValueError) as exc:
        raise BadInput(f"report: {exc}") from None


def redraw_study(out_dir: Path) -> dict[str, Any]:
    """A study folder's summary.json and figures drawn anew from its results.csv (``study.sweep.redraw``).

    Raises:
        BadInput: a table or a file the report cannot use.
    """
    from annpd_cli.study.sweep import redraw

    try:
        return redraw(out_dir)
    except (OSError, ValueError) as exc:  # ResultsError is a ValueError
        raise BadInput(f"report: {exc}") from None
