"""Flight logs read back under fuzzing: meta.json, flight.csv, summary.json (harness:
tests/support_fuzz.py).

A log written by ``FlightLog`` itself (tests/support_flightlog.py's synthetic flight, with the meta
keys ``annpd fly`` adds) is mutated; what ``annpd report`` runs on it in process (``build_summary``,
``load_flights``, the table, the summary as strict JSON) succeeds, or raises a FlightLogError naming
meta.json or flight.csv, the line where there is one and the key or column. summary.json is never
read back (the report recomputes it), so a broken one changes nothing. A seeded sample goes through
``annpd report``. About 25 s.
"""

from __future__ import annotations

import dataclasses
import functools
import json
import sys
import tempfile
from pathlib import Path

from hypothesis import given
from hypothesis import strategies as st
from support_cli import REPO
from support_flightlog import write_synthetic_flight
from support_fuzz import (
    CSV_CELLS,
    accepted_or_own_error,
    fresh_folder,
    fuzz_settings,
    mutated_json,
    mutated_lines,
    no_file_written,
    run_program,
)

from annpd_cli.control import AnnPdGains
from annpd_cli.flightlog import FLIGHT_CSV_COLUMNS, build_summary
from annpd_cli.flightlog.errors import FlightLogError
from annpd_cli.report import load_flights, summary_table


@functools.cache
def skeleton() -> tuple[dict, str, bytes]:
    """meta.json (as an object), flight.csv and summary.json of a synthetic flight, with the meta
    keys ``annpd fly`` writes besides the required ones."""
    with tempfile.TemporaryDirectory() as root:
        log = write_synthetic_flight(Path(root))
        meta = json.loads((log / "meta.json").read_text())
        meta |= {"speed": "max", "rate_hz": 50.0, "duration_s": 10.0}
        meta["controller_gains"] = dataclasses.asdict(AnnPdGains())
        return meta, (log / "flight.csv").read_text(), (log / "summary.json").read_bytes()


def _csv_skeletons() -> list[str]:
    lines = skeleton()[1].split("\n")
    return ["\n".join(lines), "\n".join(lines[:60] + lines[480:])]  # the whole flight, and one cut short


CSV_LINES = ("", ",".join(FLIGHT_CSV_COLUMNS[:10]), ",".join(["1"] * len(FLIGHT_CSV_COLUMNS)), '"a\nb",1', "#")


def _write_log(folder: Path, meta: bytes | None = None, csv: bytes | None = None, summary: bytes | None = None):
    meta_object, csv_text, summary_json = skeleton()
    (folder / "meta.json").write_bytes(meta if meta is not None else json.dumps(meta_object, indent=2).encode())
    (folder / "flight.csv").write_bytes(csv if csv is not None else csv_text.encode())
    (folder / "summary.json").write_bytes(summary if summary is not None else summary_json)


def _report_in_process(folder: Path) -> dict:
    summary = build_summary(folder)
    load_flights([folder])
    summary_table([summary])
    json.dumps(summary, allow_nan=False)  # summary.json and --json are strict JSON
    return summary


def _check_log(folder: Path) -> None:
    with no_file_written(folder):
        accepted_or_own_error(
            lambda: _report_in_process(folder), FlightLogError, [folder / "meta.json", folder / "flight.csv"]
        )


@fuzz_settings(150)
@given(st.builds(lambda: skeleton()[0]).flatmap(mutated_json))
def test_mutated_meta_json_reads_or_fails_naming_the_key(document):
    with fresh_folder() as folder:
        _write_log(folder, meta=document)
        _check_log(folder)


@fuzz_settings(150)
@given(st.builds(_csv_skeletons).flatmap(lambda skeletons: mutated_lines(skeletons, values=CSV_CELLS, lines=CSV_LINES)))
def test_mutated_flight_csv_reads_or_fails_naming_line_and_column(document):
    with fresh_folder() as folder:
        _write_log(folder, csv=document)
        _check_log(folder)


@fuzz_settings(10)
@given(st.builds(lambda: json.loads(skeleton()[2])).flatmap(mutated_json))
def test_summary_json_is_never_read_back(document):
    with fresh_folder() as folder:
        _write_log(folder)
        expected = _report_in_process(folder)
        (folder / "summary.json").write_bytes(document)
        assert _report_in_process(folder) == expected


@st.composite
def _mutated_logs(draw):
    """(meta.json, flight.csv, summary.json) with one of them mutated (summary.json: always)."""
    which = draw(st.sampled_from(("meta", "csv")))
    meta = draw(mutated_json(skeleton()[0])) if which == "meta" else None
    csv = draw(mutated_lines(_csv_skeletons(), values=CSV_CELLS, lines=CSV_LINES)) if which == "csv" else None
    return meta, csv, draw(mutated_json(json.loads(skeleton()[2])))


@fuzz_settings(4)
@given(_mutated_logs())
def test_mutated_logs_through_annpd_report(files):
    with fresh_folder() as root:
        log, out = root / "log", root / "figures"
        log.mkdir()
        _write_log(log, *files)
        with no_file_written(log):
            done = run_program(
                [sys.executable, "-m", "annpd_cli", "report", log, "--out", out, "--json"],
                statuses=(0, 2),
                names=[str(log)],
                cwd=REPO,
            )
        if done.returncode == 0:
            json.loads(done.stdout.splitlines()[-1])  # strict JSON: no NaN, no Infinity
        assert out.exists() == (done.returncode == 0), "figures written although the log was refused"
