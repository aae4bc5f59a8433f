"""FlightLog and TlogWriter: directory layout, meta.json, rows written whole within 0.1 s, tlog format, kill -9."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from datetime import UTC, datetime

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from support_flightlog import synthetic_meta, synthetic_rows

from annpd_cli import __version__
from annpd_cli.flightlog import FLIGHT_CSV_COLUMNS, FlightLog, TlogWriter, build_summary, memory, read_flight_csv
from annpd_cli.flightlog.columns import format_field

STAMP = datetime(2026, 12, 13, 3, 4, 5, tzinfo=UTC)


def test_directory_name_is_unique_and_meta_is_complete(tmp_path):
    first = FlightLog.create(tmp_path, "paper", "annpd", 7, synthetic_meta(), created_utc=STAMP)
    second = FlightLog.create(tmp_path, "paper", "annpd", 7, synthetic_meta(), created_utc=STAMP)
    assert first.path.name == "20261213T030405Z-paper-annpd-s7"
    assert second.path.name == "20261213T030405Z-paper-annpd-s7-2"
    meta = json.loads((first.path / "meta.json").read_text())
    assert meta["mission"] == "paper" and meta["controller"] == "annpd" and meta["seed"] == 7
    assert meta["annpd_version"] == __version__ and meta["created_utc"] == "2026-12-13T03:04:05Z"
    assert meta["command_line"] == sys.argv
    assert meta["phases"] == synthetic_meta()["phases"] and meta["landing_target_ne_m"] == [10.0, 2.0]
    assert (first.path / "flight.csv").read_text() == ",".join(FLIGHT_CSV_COLUMNS) + "\n"


def test_unsafe_mission_name_and_missing_meta(tmp_path):
    log = FlightLog.create(tmp_path, "my mission/v2", "pid", 1, synthetic_meta(), created_utc=STAMP)
    assert log.path.name == "20261213T030405Z-my_mission_v2-pid-s1"
    meta = synthetic_meta()
    del meta["phases"], meta["vehicle"]
    with pytest.raises(ValueError, match="vehicle, phases"):
        FlightLog.create(tmp_path, "paper", "pid", 1, meta)


def test_rows_go_out_whole_within_0_1_s_of_vehicle_time(tmp_path, monkeypatch):
    log = FlightLog.create(tmp_path, "synthetic", "annpd", 1, synthetic_meta())
    writes = []
    real_write = os.write

    def counting_write(fd, data):
        writes.append(bytes(data))
        return real_write(fd, data)

    monkeypatch.setattr(os, "write", counting_write)
    rows = synthetic_rows()[:60]  # 50 Hz: 1.2 s of vehicle time
    header_lines = 1
    for values in rows:
        log.write_row(values)
        on_disk = log.csv_path.read_bytes()
        assert on_disk.endswith(b"\n")  # never a partial row
        lines_on_disk = on_disk.count(b"\n") - header_lines
        # What is not on disk yet is less than 0.1 s of vehicle time behind the newest row.
        newest_ms = values[0]
        unwritten = rows[lines_on_disk : rows.index(values) + 1]
        assert all(newest_ms - row[0] < 100 for row in unwritten)
    assert len(writes) == 10  # 6 rows (0.1 s at 50 Hz) per write; no packets, so no tlog writes
    assert all(w.endswith(b"\n") and w.count(b"\n") == 6 for w in writes)
    log.close()  # writes what is left
    flight = read_flight_csv(log.csv_path)
    assert flight.n_rows == 60 and not flight.truncated
    expected_t_s = [np.nan if values[1] is None else values[1] for values in rows]
    np.testing.assert_array_equal(flight["t_s"], expected_t_s)  # NaN where the field was empty
    assert flight["armed"].dtype == bool and flight["armed"].all() and flight["phase"].dtype.kind == "i"
    assert flight["failed_motors"][-1] == ""


def test_a_clock_that_goes_back_flushes(tmp_path):
    log = FlightLog.create(tmp_path, "synthetic", "annpd", 1, synthetic_meta())
    first, second = synthetic_rows()[10:12]
    log.write_row(first)
    log.write_row([first[0] - 5000, *second[1:]])  # a rebooted vehicle's time_boot_ms
    assert log.csv_path.read_bytes().count(b"\n") == 3  # header and both rows
    with pytest.raises(ValueError, match="time_boot_ms"):
        log.write_row([None, *second[1:]])
    log.close()


def test_row_formatting(tmp_path):
    assert format_field(None) == "" and format_field(True) == "1" and format_field(False) == "0"
    assert format_field(3) == "3" and format_field(0.1) == "0.1" and format_field(float("nan")) == "nan"
    assert format_field([1, 4]) == "1;4" and format_field(()) == ""
    assert format_field('a,"b"\nc') == '"a,""b"" c"'
    assert format_field(np.float64(2.5)) == "2.5" and format_field(np.float32(0.5)) == "0.5"
    log = FlightLog.create(tmp_path, "synthetic", "annpd", 1, synthetic_meta())
    values = synthetic_rows()[0]
    values[FLIGHT_CSV_COLUMNS.index("fault")] = "motor 1, no rpm"
    log.write_row(values)
    log.flush()
    assert read_flight_csv(log.path)["fault"][0] == "motor 1, no rpm"
    with pytest.raises(ValueError, match="47 values"):
        log.write_row(values[:-1])


def _rows_as_the_flight_loop_writes():
    """The synthetic rows with the failed motors as text ("1;4"), as the flight loop writes them."""
    rows = synthetic_rows()
    motors = FLIGHT_CSV_COLUMNS.index("failed_motors")
    for values in rows:
        values[motors] = ";".join(str(motor) for motor in values[motors])
    return rows


def _assert_same_columns(kept, read):
    assert kept is not None and list(kept) == list(read) and kept.n_rows == read.n_rows > 0
    for name in read:
        assert kept[name].dtype == read[name].dtype, name
        assert np.array_equal(kept[name], read[name], equal_nan=read[name].dtype.kind == "f"), name


def test_rows_kept_in_memory_are_what_flight_csv_reads_back(tmp_path):
    log = FlightLog.create(tmp_path, "synthetic", "annpd", 1, synthetic_meta())
    rows = _rows_as_the_flight_loop_writes()
    rows[3][FLIGHT_CSV_COLUMNS.index("armed")] = True  # bools as well as the loop's 0 and 1
    rows[4][FLIGHT_CSV_COLUMNS.index("armed")] = 2  # written "2": not armed when read back
    rows[5][FLIGHT_CSV_COLUMNS.index("fault")] = "no rpm"
    rows[6][FLIGHT_CSV_COLUMNS.index("est_x_m")] = float("-inf")
    for values in rows:
        log.write_row(values)
    log.flush()
    _assert_same_columns(log.rows_written(), read_flight_csv(log.path))
    assert build_summary(log.path, rows=log.rows_written()) == build_summary(log.path)


@pytest.mark.parametrize(
    ("column", "value"),
    [
        ("fault", "motor 1, no rpm"),  # quoted in the CSV
        ("fault", 'say "hi"'),
        ("event", "a\nb"),  # a space in the CSV
        ("mode", 3),
        ("failed_motors", [1, 4]),  # written "1;4"
        ("est_x_m", 1),
        ("est_x_m", True),
        ("est_x_m", "1.5"),
        ("est_x_m", np.float32(0.5)),
        ("phase", 2.0),
        ("phase", True),
        ("armed", 1.0),
    ],
)
def test_a_value_not_kept_exactly_leaves_the_rows_to_flight_csv(tmp_path, column, value):
    log = FlightLog.create(tmp_path, "synthetic", "annpd", 1, synthetic_meta())
    rows = _rows_as_the_flight_loop_writes()
    rows[1][FLIGHT_CSV_COLUMNS.index(column)] = value
    for values in rows[:3]:
        log.write_row(values)
    assert log.rows_written() is None


def test_too_many_rows_are_left_to_flight_csv(tmp_path, monkeypatch):
    monkeypatch.setattr(memory, "MAX_ROWS", 3)
    log = FlightLog.create(tmp_path, "synthetic", "annpd", 1, synthetic_meta())
    rows = _rows_as_the_flight_loop_writes()
    for values in rows[:3]:
        log.write_row(values)
    assert log.rows_written() is not None
    log.write_row(rows[3])
    assert log.rows_written() is None


@given(st.floats(allow_nan=False))
def test_floats_round_trip_exactly(value):
    assert float(format_field(value)) == value


def test_tlog_reads_back_with_pymavlink(tmp_path, monkeypatch):
    monkeypatch.setenv("MAVLINK20", "1")  # mavutil picks the v2 parser when the connection opens
    from pymavlink import mavutil
    from pymavlink.dialects.v20 import common

    sender = common.MAVLink(None, srcSystem=1, srcComponent=1)
    client = common.MAVLink(None, srcSystem=245, srcComponent=190)
    heartbeat = sender.heartbeat_encode(2, 12, 0, 0, 4).pack(sender)
    setpoint = client.set_attitude_target_encode(1234, 1, 1, 0, [1, 0, 0, 0], 0, 0, 0, 0.5).pack(client)
    tlog = TlogWriter(tmp_path / "t.tlog")
    tlog.write(heartbeat, t_us=1_700_000_000_000_000)
    tlog.write(setpoint)
    tlog.close()
    reader = mavutil.mavlink_connection(str(tmp_path / "t.tlog"), dialect="common")
    first = reader.recv_match(blocking=False)
    second = reader.recv_match(blocking=False)
    assert first.get_type() == "HEARTBEAT" and first._timestamp == pytest.approx(1_700_000_000.0)
    assert second.get_type() == "SET_ATTITUDE_TARGET" and second.time_boot_ms == 1234
    assert abs(second._timestamp - time.time()) < 60.0
    with pytest.raises(ValueError, match="closed"):
        tlog.write(heartbeat)


def test_finish_is_atomic_and_closes(tmp_path):
    log = FlightLog.create(tmp_path, "synthetic", "annpd", 1, synthetic_meta())
    log.tlog.write(b"\xfd\x00", t_us=1)
    log.write_row(synthetic_rows()[0])
    assert (log.path / "telemetry.tlog").stat().st_size == 0  # buffered with the row
    log.flush()
    assert (log.path / "telemetry.tlog").stat().st_size == 10  # flushed with the row
    path = log.finish({"completed": False})
    assert json.loads(path.read_text()) == {"completed": False}
    assert sorted(p.name for p in log.path.iterdir()) == ["flight.csv", "meta.json", "summary.json", "telemetry.tlog"]
    with pytest.raises(ValueError, match="closed"):
        log.write_row(synthetic_rows()[1])


_WRITER_SCRIPT = """
import sys
from annpd_cli.flightlog import FlightLog
sys.path.insert(0, sys.argv[2])
from support_flightlog import synthetic_meta, synthetic_rows
log = FlightLog.create(sys.argv[1], "synthetic", "annpd", 1, synthetic_meta())
print(log.path, flush=True)
rows = synthetic_rows()
while True:
    for values in rows:
        log.write_row(values)
"""


def test_kill_9_leaves_only_complete_rows(tmp_path):
    tests_dir = os.path.dirname(__file__)
    process = subprocess.Popen(
        [sys.executable, "-c", _WRITER_SCRIPT, str(tmp_path), tests_dir], stdout=subprocess.PIPE, text=True
    )
    try:
        csv_path = os.path.join(process.stdout.readline().strip(), "flight.csv")
        deadline = time.monotonic() + 30.0
        while os.path.getsize(csv_path) < 200_000 and time.monotonic() < deadline:
            time.sleep(0.01)
    finally:
        process.send_signal(signal.SIGKILL)
        process.wait(timeout=10)
    flight = read_flight_csv(csv_path)
    assert flight.n_rows > 100
    assert flight["fault"].shape == (flight.n_rows,)
