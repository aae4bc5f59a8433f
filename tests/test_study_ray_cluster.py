"""``annpd sweep --ray HOST:PORT`` on a two-node Ray cluster on this machine
(tests/support_ray_cluster.py, inside a private network namespace: loopback only): flights on
both nodes, every log folder in the head's output folder although the second node cannot write
there, the second node removed mid-study with no ended flight lost, and a rerun that flies only
the rest.

Opt-in, as it takes a few minutes (two Ray nodes start): ``ANNPD_TEST_RAY_CLUSTER=1``.
"""

from __future__ import annotations

import importlib.util
import json
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest
from support_cli import REPO, private_netns_prefix
from support_files import SHORT_MISSION_TOML, read_csv_rows, write_mission

pytestmark = [
    pytest.mark.skipif(not os.environ.get("ANNPD_TEST_RAY_CLUSTER"), reason="opt-in: ANNPD_TEST_RAY_CLUSTER=1"),
    pytest.mark.skipif(importlib.util.find_spec("ray") is None, reason="Ray is not installed (the cluster extra)"),
    pytest.mark.skipif(not private_netns_prefix(), reason="needs a private network namespace (unshare -n, as root)"),
]

FLIGHTS = 8


@pytest.mark.timeout(1200)
def test_a_study_on_a_two_node_cluster_brings_every_log_home_and_survives_a_lost_node(tmp_path):
    mission = write_mission(tmp_path, SHORT_MISSION_TOML)
    study = tmp_path / "cluster.toml"
    study.write_text(f'name = "cluster"\nmission = "{mission}"\ncontrollers = ["pid"]\nseeds = "1-{FLIGHTS}"\n')
    out = tmp_path / "out"
    leftovers = Path(tempfile.gettempdir()) / "annpd-studies" / "cluster"  # the read-only node's missions
    shutil.rmtree(leftovers, ignore_errors=True)
    with tempfile.TemporaryDirectory(prefix="r") as ray_temp:  # short: Ray's socket paths are limited
        done = subprocess.run(
            [*private_netns_prefix(), sys.executable, REPO / "tests" / "support_ray_cluster.py", study, out, ray_temp],
            capture_output=True, text=True, timeout=1100, cwd=REPO,
        )  # fmt: skip
    assert done.returncode == 0, done.stderr[-3000:]
    report = json.loads(done.stdout.strip().splitlines()[-1])
    assert len(report["nodes_before_removal"]) == 2, report  # both nodes flew before the second went
    first, again = report["first"], report["again"]
    assert first["returncode"] in (0, 1), first["stderr"]  # 1: a flight lost with its node
    assert again["returncode"] == 0, again["stderr"]
    first_summary = json.loads(first["stdout"].strip().splitlines()[-1])
    again_summary = json.loads(again["stdout"].strip().splitlines()[-1])
    # The rerun skips every flight the first run ended and flies only the rest.
    assert again_summary["skipped"] == first_summary["completed"]
    assert again_summary["completed"] == FLIGHTS and again_summary["failed"] == 0
    rows = read_csv_rows(out / "results.csv")
    assert sorted(int(row["seed"]) for row in rows) == list(range(1, FLIGHTS + 1))
    assert {row["host"].rpartition("/")[2] for row in rows} >= set(report["nodes_before_removal"])
    assert any(row["host"].rpartition("/")[2] != report["head"] for row in rows)  # the read-only node flew
    for row in rows:
        log_dir = Path(row["log_dir"])
        assert log_dir.is_relative_to(out / "runs"), row  # on the head, also from the node that could not write
        assert (log_dir / "flight.csv").is_file() and (log_dir / "summary.json").is_file()
        assert json.loads((log_dir / "summary.json").read_text())["seed"] == int(row["seed"])
    # The node that could not write the output folder flew in its temporary folder and sent the logs
    # of every flight that ended on (a flight ends with its summary.json); only the flight in the air
    # when that node was removed may have left a partial log there, with nobody left to remove it.
    assert leftovers.is_dir() and not any(leftovers.glob("runs/*/*/*/summary.json"))
    partial = list(leftovers.glob("runs/*/*/*/flight.csv"))
    assert len(partial) <= 1, partial  # that node has one CPU: one flight at a time
    shutil.rmtree(leftovers, ignore_errors=True)
