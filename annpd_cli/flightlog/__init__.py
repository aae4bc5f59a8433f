"""Flight logs: ``flight.csv``, ``telemetry.tlog``, ``meta.json`` and ``summary.json`` of one flight.

``FlightLog.create`` opens a log directory; the flight loop calls ``write_row`` once per control
step (rows go to disk within 0.1 s of vehicle time), feeds ``log.tlog`` every MAVLink packet, and
ends with ``flush()``, then ``finish(build_summary(log.path, rows=log.rows_written()))`` (the rows
kept as written, which read back the same: ``flightlog/memory.py``).
``read_flight_csv`` and ``build_summary`` read a log back, also one cut short by a kill.

The readers and metrics need numpy, which costs about 0.1 s to import; they are imported on first
use, so that writing a log during a flight does not wait for it.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from annpd_cli.flightlog.columns import FLIGHT_CSV_COLUMNS
from annpd_cli.flightlog.tlog import TlogWriter
from annpd_cli.flightlog.writer import FlightLog
from annpd_cli.lazy_imports import import_on_first_use

if TYPE_CHECKING:
    from annpd_cli.flightlog.metrics import MetricsParams, tracking_metrics
    from annpd_cli.flightlog.reader import FlightRows, read_flight_csv
    from annpd_cli.flightlog.summary import build_summary, read_meta

# Name -> the module that defines it, for the names imported on first use.
_ON_FIRST_USE = {
    "MetricsParams": "metrics",
    "tracking_metrics": "metrics",
    "FlightRows": "reader",
    "read_flight_csv": "reader",
    "build_summary": "summary",
    "read_meta": "summary",
}

__all__ = [
    "FLIGHT_CSV_COLUMNS",
    "FlightLog",
    "FlightRows",
    "MetricsParams",
    "TlogWriter",
    "build_summary",
    "read_flight_csv",
    "read_meta",
    "tracking_metrics",
]

__getattr__ = import_on_first_use(__name__, _ON_FIRST_USE)
