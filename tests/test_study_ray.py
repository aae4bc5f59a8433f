"""``annpd sweep --ray auto``: a small study on a local Ray instance gives the same table as the
process pool.

Ray looks up its own address by probing an outside one, so the Ray run happens inside a private
network namespace with loopback only (``unshare -n``, root), where nothing can leave the machine;
where that is not possible, or Ray is not installed, the test is skipped."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import pytest
from support_cli import REPO, annpd, private_netns_prefix
from support_files import read_csv_rows

HOVER = REPO / "missions" / "hover.toml"
SE3 = f"{REPO / 'examples' / 'se3' / 'annpd_se3' / 'controller.py'}:Se3Controller"

pytestmark = [
    pytest.mark.skipif(importlib.util.find_spec("ray") is None, reason="Ray is not installed (the cluster extra)"),
    pytest.mark.skipif(not private_netns_prefix(), reason="needs a private network namespace (unshare -n, as root)"),
]


def _rows(table: Path) -> dict[tuple[str, str], dict[str, str]]:
    return {(row["controller"], row["seed"]): row for row in read_csv_rows(table)}


def test_a_study_on_local_ray_matches_the_process_pool(tmp_path):
    """ANN-PD and a controller of one's own, loaded from its file by each Ray worker's flight."""
    study = tmp_path / "ray.toml"
    study.write_text(f'name = "ray"\nmission = "{HOVER}"\ncontrollers = ["annpd", "{SE3}"]\nseeds = "1"\n')
    on_ray = annpd("sweep", study, "--out", tmp_path / "ray", "--ray", "auto", "--jobs", "2", "--json", timeout_s=300)
    assert on_ray.returncode == 0, on_ray.stderr[-3000:]
    assert json.loads(on_ray.stdout.strip().splitlines()[-1]) == {
        "runs": 2, "completed": 2, "skipped": 0, "failed": 0, "out": str(tmp_path / "ray"),
    }  # fmt: skip
    assert "Ray started here: 1 node(s), 2 CPU(s), 2 flight(s) at once" in on_ray.stderr
    pooled = annpd("sweep", study, "--out", tmp_path / "pool", "--jobs", "2", timeout_s=300)
    assert pooled.returncode == 0, pooled.stderr[-3000:]
    ray_rows, pool_rows = _rows(tmp_path / "ray" / "results.csv"), _rows(tmp_path / "pool" / "results.csv")
    assert set(ray_rows) == set(pool_rows) == {("annpd", "1"), ("se3", "1")}
    for key, row in ray_rows.items():
        # Lockstep flights are deterministic: the same flight on either engine, bit for bit.
        assert row["tracking.mean_error_m"] == pool_rows[key]["tracking.mean_error_m"]
        assert row["digest"] == pool_rows[key]["digest"]
        host, slash, node = row["host"].partition("/")  # a Ray flight's host names its node too
        assert host == pool_rows[key]["host"] and slash and len(node) == 12
        # The worker could write to the study's folder, so the log folder is there.
        assert Path(row["log_dir"]).is_relative_to(tmp_path / "ray" / "runs")
        assert (Path(row["log_dir"]) / "flight.csv").is_file()
