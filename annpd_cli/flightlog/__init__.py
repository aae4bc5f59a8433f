"""Flight logs: ``flight.csv``, ``telemetry.tlog``, ``meta.json`` and ``summary.json`` of one flight.

``FlightLog.create`` opens a log directory; the flight loop calls ``write_row`` once per control
step, feeds ``log.tlog`` every MAVLink packet, and ends with ``finish(build_summary(log.path))``.
``read_flight_csv`` and ``build_summary`` read a log back, also one cut short by a kill.
"""

from annpd_cli.flightlog.columns import FLIGHT_CSV_COLUMNS
from annpd_cli.flightlog.metrics import MetricsParams, tracking_metrics
from annpd_cli.flightlog.reader import FlightRows, read_flight_csv
from annpd_cli.flightlog.summary import build_summary, read_meta
from annpd_cli.flightlog.tlog import TlogWriter
from annpd_cli.flightlog.writer import FlightLog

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
