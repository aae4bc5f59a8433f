"""The log directory of one flight, written as the flight goes.

``<root>/<UTC yyyymmddTHHMMSSZ>-<mission>-<controller>-s<seed>/`` holds

- ``meta.json``: what was planned (written at once, before the first row),
- ``flight.csv``: one row per control step (docs/contracts.md §5) on a file opened ``O_APPEND`` and
  never rewritten; rows are written whole, together once they span ROW_BATCH_MS of vehicle time, so
  a ``kill -9`` loses less than the last 0.1 s of the flight (and a row cut short, which
  ``read_flight_csv`` drops, only if the kill lands inside the ``write``),
- ``telemetry.tlog``: raw MAVLink both ways (``TlogWriter``),
- ``summary.json``: the verdict, written atomically by ``finish`` (``build_summary`` makes it).
"""

from __future__ import annotations

import json
import os
import re
import sys
from collections.abc import Sequence
from datetime import UTC, datetime
from pathlib import Path
from typing import TYPE_CHECKING, Any

from annpd_cli import __version__
from annpd_cli.flightlog.columns import FLIGHT_CSV_COLUMNS, format_row, header_line
from annpd_cli.flightlog.memory import RowMemory
from annpd_cli.flightlog.tlog import TlogWriter, write_all

if TYPE_CHECKING:
    from annpd_cli.flightlog.reader import FlightRows

FLIGHT_CSV = "flight.csv"
META_JSON = "meta.json"
SUMMARY_JSON = "summary.json"
#: Buffered rows are written once the newest is this many ms of vehicle time (``time_boot_ms``)
#: after the oldest: one system call for 6 rows at 50 Hz instead of two per row (flight.csv and
#: the tlog), and never more than 0.1 s of flight at risk in a crash.
ROW_BATCH_MS = 100
TELEMETRY_TLOG = "telemetry.tlog"

# The keys FlightLog.create requires in ``meta`` (build_summary reads them back).
REQUIRED_META_KEYS: tuple[str, ...] = ("mission_path", "vehicle", "landing_target_ne_m", "failure_plan", "phases")

_UNSAFE_NAME_CHARS = re.compile(r"[^A-Za-z0-9._+=-]+")


class FlightLog:
    """An open flight log directory. Make one with ``FlightLog.create``.

    Attributes: ``path`` (the directory), ``tlog`` (the TlogWriter of ``telemetry.tlog``).
    """

    def __init__(self, path: Path, csv_fd: int, tlog: TlogWriter, columns: Sequence[str] = FLIGHT_CSV_COLUMNS) -> None:
        """Wrap already created files; use ``FlightLog.create`` instead."""
        self.path = path
        self.tlog = tlog
        self.columns = tuple(columns)
        self._csv_fd: int | None = csv_fd
        self._rows = bytearray()  # formatted rows not yet written
        self._first_buffered_ms: int | None = None  # time_boot_ms of the oldest of them
        self._memory = RowMemory(self.columns)
        #: What meta.json holds (:meth:`create` fills it).
        self.meta: dict[str, Any] = {}

    @classmethod
    def create(
        cls,
        root_dir: Path | str,
        mission_name: str,
        controller: str,
        seed: int,
        meta: dict[str, Any],
        created_utc: datetime | None = None,
        controller_columns: Sequence[str] = (),
    ) -> FlightLog:
        """Make the log directory under ``root_dir`` and write meta.json and the flight.csv header:
        FLIGHT_CSV_COLUMNS, then ``controller_columns`` (the flown controller's own, if any).

        The directory is ``<UTC yyyymmddTHHMMSSZ>-<mission>-<controller>-s<seed>`` (characters
        unsafe in file names replaced by ``_``), with ``-2``, ``-3``, ... appended when it exists
        (parallel runs started in the same second). ``created_utc`` (default: now) sets the stamp.

        ``meta`` must hold (ValueError names what is missing):

        - ``mission_path``: str, the mission file flown;
        - ``vehicle``: ``"builtin"`` or the connection URL of the real vehicle;
        - ``landing_target_ne_m``: ``[north_m, east_m]`` of the secure landing site (local NED,
          metres from home), or None when the mission does not land at a site;
        - ``failure_plan``: list of planned events, e.g.
          ``[{"type": "motor_failure", "motor": 1, "t_s": 21.0}]`` (stored as given);
        - ``phases``: list of ``{"type": str, "t_start_s": float, "t_end_s": float}``, the planned
          mission phases in order (phase 1 first), mission time in seconds.

        Other keys are stored as given. ``mission``, ``controller``, ``seed``, ``annpd_version``,
        ``created_utc`` and ``command_line`` (``sys.argv`` unless ``meta`` gives one) are added.
        """
        missing = [key for key in REQUIRED_META_KEYS if key not in meta]
        if missing:
            raise ValueError(f"flight log meta is missing {', '.join(missing)}")
        for index, phase in enumerate(meta["phases"], start=1):
            if not isinstance(phase, dict) or "type" not in phase:
                raise ValueError(f"flight log meta phase {index} needs a 'type'")
        stamp = (created_utc or datetime.now(UTC)).astimezone(UTC)
        base_name = "-".join(
            (stamp.strftime("%Y%m%dT%H%M%SZ"), _safe(mission_name), _safe(controller), f"s{int(seed)}")
        )
        path = _make_unique_dir(Path(root_dir), base_name)
        full_meta = {
            "mission": mission_name,
            "controller": controller,
            "seed": int(seed),
            "annpd_version": __version__,
            "created_utc": stamp.strftime("%Y-%m-%dT%H:%M:%SZ"),
            "command_line": list(sys.argv),
            **meta,
        }
        write_json_atomic(path / META_JSON, full_meta)
        csv_fd = os.open(path / FLIGHT_CSV, os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_APPEND, 0o644)
        columns = (*FLIGHT_CSV_COLUMNS, *controller_columns)
        write_all(csv_fd, header_line(columns))
        log = cls(path, csv_fd, TlogWriter(path / TELEMETRY_TLOG), columns)
        log.meta = full_meta
        return log

    def add_meta(self, key: str, value: Any) -> None:
        """Record in meta.json what became known once the log existed (e.g. the built-in vehicle's
        core, reported as it starts); written again atomically."""
        self.meta[key] = value
        write_json_atomic(self.path / META_JSON, self.meta)

    @property
    def csv_path(self) -> Path:
        """The ``flight.csv`` file."""
        return self.path / FLIGHT_CSV

    def write_row(self, values: Sequence[object]) -> None:
        """Append one control step to flight.csv, values in the order of ``columns`` (the first,
        ``time_boot_ms``, an int).

        Formatting: see ``columns.format_field`` (None -> empty, floats repr-exact). The row is
        buffered; the buffer goes out in one ``os.write``, followed by the tlog's, once it spans
        ROW_BATCH_MS of vehicle time (and at :meth:`flush` and :meth:`close`). Raises ValueError on a
        wrong number of values or once the log is closed.
        """
        if self._csv_fd is None:
            raise ValueError(f"{self.path} is closed")
        row_ms = values[0] if values else None
        if not isinstance(row_ms, int):
            raise ValueError(f"a flight.csv row starts with time_boot_ms, an int, not {row_ms!r}")
        self._rows += format_row(values, len(self.columns))
        self._memory.append(values)
        first_ms = self._first_buffered_ms
        if first_ms is None:
            self._first_buffered_ms = first_ms = row_ms
        # A clock that went back (a rebooted vehicle) flushes too, rather than holding rows forever.
        if not 0 <= row_ms - first_ms < ROW_BATCH_MS:
            self.flush()

    def rows_written(self) -> FlightRows | None:
        """Every row written so far, as ``read_flight_csv`` would read them back from flight.csv,
        without reading it (``flightlog.memory``); None when they are not kept (too many rows, or a
        value of a type not kept exactly): then read the file."""
        return self._memory.rows(self.csv_path)

    def flush(self) -> None:
        """Write the buffered rows to flight.csv, then the tlog's buffered packets."""
        if self._csv_fd is not None and self._rows:
            write_all(self._csv_fd, self._rows)
            self._rows.clear()
            self._first_buffered_ms = None
        self.tlog.flush()

    def close(self) -> None:
        """Write what is buffered and close flight.csv and the tlog without a summary (e.g. after an
        error); idempotent."""
        self.flush()
        if self._csv_fd is not None:
            os.close(self._csv_fd)
            self._csv_fd = None
        self.tlog.close()

    def finish(self, summary: dict[str, Any]) -> Path:
        """Close the log and write ``summary`` as summary.json atomically; return its path."""
        self.close()
        summary_path = self.path / SUMMARY_JSON
        write_json_atomic(summary_path, summary)
        return summary_path


def write_json_atomic(path: Path, data: dict[str, Any]) -> None:
    """Write ``data`` as indented JSON to ``path`` via a temporary file and a rename.

    A reader therefore sees either no file or the whole file, never half of it.
    """
    tmp_path = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    with open(tmp_path, "w", encoding="utf-8") as f:
        json.dump(data, f, indent=2, allow_nan=False)
        f.write("\n")
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp_path, path)


def _safe(name: str) -> str:
    """``name`` with runs of characters unsafe in a directory name replaced by ``_``."""
    return _UNSAFE_NAME_CHARS.sub("_", str(name)).strip("_") or "_"


def _make_unique_dir(root: Path, base_name: str) -> Path:
    """Create ``root/base_name`` (or ``base_name-2``, ``-3``, ...) and return it; race-free."""
    root.mkdir(parents=True, exist_ok=True)
    suffix = 1
    while True:
        path = root / (base_name if suffix == 1 else f"{base_name}-{suffix}")
        try:
            path.mkdir()
            return path
        except FileExistsError:
            suffix += 1
