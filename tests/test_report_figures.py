"""annpd report: figures written for one and several flights, the table and the summaries."""

from __future__ import annotations

import math

import pytest
from rich.console import Console
from support_flightlog import DT_S, TOUCHDOWN_T_S, write_synthetic_flight

from annpd_cli.report import FIGURE_FILES, default_report_dir, report, write_figures

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def _assert_pngs(paths, names):
    assert sorted(path.name for path in paths) == sorted(names)
    for path in paths:
        data = path.read_bytes()
        assert data.startswith(PNG_SIGNATURE) and len(data) > 10_000, path


def _png_width_px(path) -> int:
    return int.from_bytes(path.read_bytes()[16:20], "big")  # the IHDR chunk's width field


def test_report_overlays_flights_writes_every_figure_and_a_table(tmp_path):
    # A long dash, so the top view adds its zoom panel on what follows it.
    annpd = write_synthetic_flight(tmp_path / "logs", "annpd", 1, dip_m=0.5, dash_extra_m=100.0)
    fcu = write_synthetic_flight(tmp_path / "logs", "fcu", 1, ann=False, error_ned_m=(0.0, 2.0, 0.0))
    summaries, table = report([annpd, fcu], tmp_path / "out", dpi=60)
    _assert_pngs(list((tmp_path / "out").iterdir()), FIGURE_FILES.values())
    assert _png_width_px(tmp_path / "out" / FIGURE_FILES["fig7"]) == 14 * 60  # whole mission + zoom
    # The synthetic flights' answers by construction (support_flightlog.synthetic_rows): ANN-PD
    # 1 m off north, 0.5 m low for 25 rows after the failure; PID_FCU 2 m off east throughout.
    mission_rows = round(TOUCHDOWN_T_S / DT_S) + 1
    annpd_mean_m = (25 * math.hypot(1.0, 0.5) + (mission_rows - 25) * 1.0) / mission_rows
    assert [(s["controller"], s["seed"], s["completed"]) for s in summaries] == [("annpd", 1, True), ("fcu", 1, True)]
    assert summaries[0]["tracking"]["mean_error_m"] == pytest.approx(annpd_mean_m, rel=1e-12)
    assert summaries[0]["failure"]["altitude_drop_m"] == pytest.approx(0.5)
    assert summaries[0]["landing"]["error_m"] == pytest.approx(99.0)  # the dash's 100 m extra, minus the 1 m error
    assert summaries[1]["tracking"]["mean_error_m"] == pytest.approx(2.0, rel=1e-12)
    assert summaries[1]["landing"]["error_m"] == pytest.approx(2.0)
    console = Console(record=True, width=160)
    console.print(table)
    text = console.export_text()
    assert "ANN-PD s1" in text and "PID_FCU s1" in text
    assert table.caption == f"figures: {tmp_path / 'out'}"
    assert "mean Euclidean error (m)" in text and "phase 4 land" in text
    assert f"{annpd_mean_m:.3f}" in text and "2.000" in text and "99.000" in text
    assert default_report_dir([annpd, fcu]) == (tmp_path / "logs" / "report").resolve()


def test_flight_without_ann_skips_fig10_and_alpha(tmp_path):
    fcu = write_synthetic_flight(tmp_path, "fcu", 3, ann=False, failure=False)
    written = write_figures([fcu], tmp_path / "figures", dpi=60)
    _assert_pngs(written, [FIGURE_FILES[key] for key in ("fig6", "fig7", "fig8", "fig9")])
    assert _png_width_px(tmp_path / "figures" / FIGURE_FILES["fig7"]) == 8 * 60  # one top view
