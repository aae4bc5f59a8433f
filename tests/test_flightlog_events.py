"""flight.csv's event tokens: docs/contracts.md §5 lists exactly the tokens the code writes, and the
summary reads only those (the document once listed `failsafe` and `interrupted`, never
written, and lacked `ground_contact` and `geofence`)."""

from __future__ import annotations

import ast
import io
import re
from pathlib import Path

from rich.console import Console
from support_flightlog import write_synthetic_flight

from annpd_cli.flightlog import build_summary
from annpd_cli.flightlog.metrics import (
    ABORT_EVENTS,
    LANDING_FALLBACK_EVENT,
    MOTOR_FAILURE_EVENT,
    MOTOR_RESTORE_EVENT,
    TOUCHDOWN_EVENT,
)
from annpd_cli.report import summary_table

REPO = Path(__file__).resolve().parent.parent


def written_tokens() -> set[str]:
    """The event tokens the flight code appends to a control step's ``tokens`` (the name before
    ``:`` of an f-string such as ``f"motor_failure:{motor}"``)."""
    found = set()
    for path in (REPO / "annpd_cli").rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if not (
                isinstance(node, ast.Call)
                and isinstance(node.func, ast.Attribute)
                and node.func.attr == "append"
                and isinstance(node.func.value, ast.Name)
                and node.func.value.id == "tokens"
            ):
                continue
            (argument,) = node.args
            head = argument.values[0] if isinstance(argument, ast.JoinedStr) else argument
            assert isinstance(head, ast.Constant) and isinstance(head.value, str), ast.dump(argument)
            found.add(head.value.partition(":")[0])
    return found


def documented_tokens() -> set[str]:
    """The tokens of the ``event`` bullet of docs/contracts.md §5 (one sub-bullet each)."""
    text = (REPO / "docs" / "contracts.md").read_text()
    section = text[text.index("## 5. `flight.csv`") : text.index("## 6.")]
    bullet = section[section.index("- `event` is empty") :]
    bullet = bullet[: bullet.find("\n- ", 1)]
    return set(re.findall(r"^  - `([a-z][a-z0-9_]*)(?::<[a-z]+>)?`:", bullet, flags=re.MULTILINE))


def test_contracts_lists_exactly_the_event_tokens_written():
    written = written_tokens()
    assert {"motor_failure", "motor_restore", "touchdown"} <= written, written  # the scan found the writer
    assert documented_tokens() == written


def test_the_summary_reads_only_tokens_that_are_written():
    read = {MOTOR_FAILURE_EVENT, MOTOR_RESTORE_EVENT, TOUCHDOWN_EVENT, LANDING_FALLBACK_EVENT, *ABORT_EVENTS}
    assert read <= written_tokens()


def test_the_table_names_the_unplanned_ground_contact(tmp_path):
    """The row is summary.json's ground_contact: a contact outside takeoff and land, not the land
    phase's ``ground_contact`` event (the table showed "ground contact at (s) –" beside one)."""
    clean = build_summary(write_synthetic_flight(tmp_path / "clean"))
    dipped = build_summary(write_synthetic_flight(tmp_path / "dip", dip_m=2.95, dip_rows=20, dip_descent_mps=0.5))
    assert clean["ground_contact"] is None and dipped["ground_contact"]["phase_type"] == "hover"
    console = Console(width=200, file=io.StringIO(), record=True)
    console.print(summary_table([clean, dipped]))
    row = next(line for line in console.export_text().splitlines() if "ground contact" in line)
    assert row.split("│")[1].strip() == "unplanned ground contact at (s)"
    assert [cell.strip() for cell in row.split("│")[2:4]] == ["–", f"{dipped['ground_contact']['t_s']:.3f}"]
