"""A log that cannot be read back is one FlightLogError naming meta.json or flight.csv, the line and
the key or column: each case here was a traceback (KeyError, TypeError, OverflowError, ...) until
fuzzing the readers (tests/test_fuzz_flightlog.py) found it."""

from __future__ import annotations

import json
import math

import pytest
from support_cli import annpd
from support_flightlog import write_synthetic_flight

from annpd_cli.flightlog import FLIGHT_CSV_COLUMNS, build_summary, read_flight_csv
from annpd_cli.flightlog.errors import FlightLogError, MissingColumnError
from annpd_cli.report import load_flights


@pytest.fixture
def log(tmp_path):
    return write_synthetic_flight(tmp_path)


def _edit_meta(log, edit):
    meta = json.loads((log / "meta.json").read_text())
    edit(meta)
    (log / "meta.json").write_text(json.dumps(meta, indent=2))


def _edit_cell(log, row: int, column: str, value: str) -> int:
    """Set ``column`` of data row ``row`` (0-based) of flight.csv; returns that row's line."""
    lines = (log / "flight.csv").read_text().split("\n")
    cells = lines[row + 1].split(",")
    cells[FLIGHT_CSV_COLUMNS.index(column)] = value
    lines[row + 1] = ",".join(cells)
    (log / "flight.csv").write_text("\n".join(lines))
    return row + 2


def _error(read, log) -> FlightLogError:
    with pytest.raises(FlightLogError) as caught:
        read(log)
    return caught.value


META_CASES = {
    "a missing key (was KeyError)": (lambda meta: meta.pop("seed"), "seed", "missing"),
    "phases not an array (was TypeError)": (lambda meta: meta.update(phases=True), "phases", "expected an array"),
    "a phase not an object (was AttributeError)": (
        lambda meta: meta["phases"].__setitem__(1, 2.5),
        "phases[2]",
        "expected an object, got float 2.5",
    ),
    "a phase time that is not a number (was TypeError)": (
        lambda meta: meta["phases"][0].update(t_end_s=[1.0]),
        "phases[1].t_end_s",
        "expected a finite number",
    ),
    "a NaN landing target (made summary.json invalid JSON)": (
        lambda meta: meta.update(landing_target_ne_m=[math.nan, 0.0]),
        "landing_target_ne_m",
        "expected null or [north_m, east_m]",
    ),
    "a controller that is not a string (was TypeError: unhashable)": (
        lambda meta: meta.update(controller={"a": 1}),
        "controller",
        "expected a string, got an object",
    ),
}


@pytest.mark.parametrize("edit, field, message", META_CASES.values(), ids=META_CASES.keys())
def test_bad_meta_json_names_the_key(log, edit, field, message):
    _edit_meta(log, edit)
    for read in (build_summary, lambda path: load_flights([path])):
        error = _error(read, log)
        assert (error.path, error.line, error.field) == (str(log / "meta.json"), None, field)
        assert message in error.message


def test_meta_json_that_is_no_json_names_the_line(log):
    text = (log / "meta.json").read_text().split("\n")
    text[3] += " ,,"
    (log / "meta.json").write_text("\n".join(text))
    error = _error(build_summary, log)
    assert (error.line, error.field) == (4, "json")
    (log / "meta.json").write_bytes(b'{"a":\n"\xff"}')
    assert (_error(build_summary, log).line, _error(build_summary, log).message) == (2, "not UTF-8 text")
    (log / "meta.json").write_text("[" * 100_000 + "]" * 100_000)  # was RecursionError
    assert _error(build_summary, log).field == "json"
    (log / "meta.json").unlink()
    assert _error(build_summary, log).message == "No such file or directory"


def test_flight_csv_fields_of_the_wrong_type_name_line_and_column(log):
    line = _edit_cell(log, 30, "time_boot_ms", "9" * 30)  # was OverflowError
    error = _error(read_flight_csv, log)
    assert (error.path, error.line, error.field) == (str(log / "flight.csv"), line, "time_boot_ms")
    assert error.message == f"not an integer (int64): {'9' * 30!r}"
    _edit_cell(log, 30, "time_boot_ms", "20000")
    line = _edit_cell(log, 40, "est_z_m", "0x10")
    error = _error(read_flight_csv, log)
    assert (error.line, error.field, error.message) == (line, "est_z_m", "not a number: '0x10'")


def test_a_column_missing_from_the_header_is_named(log):
    text = (log / "flight.csv").read_text().replace("est_z_m", "est_q_m", 1)
    (log / "flight.csv").write_text(text)
    with pytest.raises(MissingColumnError) as caught:  # was a bare KeyError: 'est_z_m'
        build_summary(log)
    assert str(caught.value) == f"{log / 'flight.csv'}:1: est_z_m: no such column in the header"
    assert isinstance(caught.value, KeyError)  # FlightRows is still a Mapping


def test_a_malformed_motor_event_names_its_line(log):
    rows = read_flight_csv(log)
    row = int(next(i for i, token in enumerate(rows["event"]) if token.startswith("motor_failure")))
    line = _edit_cell(log, row, "event", "motor_failure:x")  # was ValueError: invalid literal for int()
    error = _error(build_summary, log)
    assert (error.path, error.line, error.field) == (str(log / "flight.csv"), line, "event")
    assert "expected motor_failure:<motor number>" in error.message


def test_non_finite_numbers_in_flight_csv_come_out_as_null(log):
    """An infinite mission time once made summary.json fail to write (allow_nan=False) at the end
    of a flight, and ``annpd report --json`` print Infinity."""
    touchdown = read_flight_csv(log)["event"].tolist().index("touchdown")
    _edit_cell(log, touchdown, "t_s", "inf")
    _edit_cell(log, touchdown, "est_x_m", "nan")
    summary = build_summary(log)
    json.dumps(summary, allow_nan=False)
    assert summary["landing"]["position"][0] is None


def test_annpd_report_prints_the_logs_own_error(log):
    _edit_meta(log, lambda meta: meta.pop("phases"))
    done = annpd("report", log, "--out", log.parent / "figures", netns=False, timeout_s=60)
    assert done.returncode == 2 and "Traceback" not in done.stderr
    assert done.stderr.strip() == f"annpd: {log / 'meta.json'}: phases: missing"
    assert not (log.parent / "figures").exists()
