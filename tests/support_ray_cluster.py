"""A two-node Ray cluster on this machine, for tests/test_study_ray_cluster.py: run as a script
inside a private network namespace (loopback only), it starts a head node and a second node, flies
a study on both with ``annpd sweep --ray 127.0.0.1:PORT``, removes the second node once it has
flown a flight, and then runs the study again; it prints one JSON line of what happened.

The second node runs in its own mount namespace (``unshare -m``) where the study's output folder is
mounted read-only: it cannot write there, as a node without the head's file system cannot.

    python tests/support_ray_cluster.py STUDY.toml OUT_DIR RAY_TEMP_DIR
"""

from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

PORT = 6390
RAY = str(Path(sys.executable).with_name("ray"))
ANNPD = [sys.executable, "-m", "annpd_cli"]
TIMEOUT_S = 600.0


def _node_args(temp_dir: str) -> list[str]:
    return ["--num-cpus", "1", "--node-ip-address", "127.0.0.1", "--temp-dir", temp_dir, "--disable-usage-stats"]


def _nodes_in(table: Path) -> set[str]:
    """The Ray node ids (the part of ``host`` after the slash) in a results table so far."""
    if not table.is_file():
        return set()
    with table.open(newline="", encoding="utf-8") as handle:
        return {row["host"].rpartition("/")[2] for row in csv.DictReader(handle)}


def _wait(condition, what: str) -> None:
    deadline = time.monotonic() + TIMEOUT_S
    while not condition():
        if time.monotonic() > deadline:
            raise SystemExit(f"timed out waiting for {what}")
        time.sleep(0.2)


def _start_node(command: list[str], env: dict[str, str]) -> subprocess.Popen:
    """``ray start --block ...`` in its own session: killed by its process group at the end."""
    return subprocess.Popen(
        command,
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env, start_new_session=True,
    )  # fmt: skip


def _stop_node(node: subprocess.Popen) -> None:
    """SIGTERM to the node's process group, SIGKILL to what is left after 20 s."""
    for signal_number, wait_s in ((signal.SIGTERM, 20.0), (signal.SIGKILL, 10.0)):
        try:
            os.killpg(node.pid, signal_number)
        except ProcessLookupError:
            return
        try:
            node.wait(wait_s)
        except subprocess.TimeoutExpired:
            continue


def main(study: str, out: str, temp_dir: str) -> None:
    env = dict(os.environ, RAY_USAGE_STATS_ENABLED="0")
    Path(out).mkdir(parents=True, exist_ok=True)
    node_args = " ".join(_node_args(temp_dir))
    address = f"127.0.0.1:{PORT}"
    head = _start_node(
        [RAY, "start", "--block", "--head", "--port", str(PORT), "--include-dashboard=false", *_node_args(temp_dir)],
        env,
    )
    second = None
    try:
        _wait(lambda: len(_alive_nodes(address, env)) >= 1, "the head node")
        # Its own mount namespace, where the output folder is read-only (and only there).
        mount_read_only = f'mount --bind "$1" "$1" && mount -o remount,bind,ro "$1" && exec "{RAY}" start --block'
        second = _start_node(
            ["unshare", "-m", "sh", "-c", f"{mount_read_only} --address {address} {node_args}", "sh", out], env
        )
        _wait(lambda: len(_alive_nodes(address, env)) >= 2, "the second node")
        (head_id,) = (node_id for node_id, is_head in _alive_nodes(address, env).items() if is_head)
        sweep = [*ANNPD, "sweep", study, "--out", out, "--ray", address, "--jobs", "2", "--json"]
        first = subprocess.Popen(sweep, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
        _wait(lambda: len(_nodes_in(Path(out) / "results.csv")) >= 2 or first.poll() is not None, "both nodes")
        nodes_before_removal = sorted(_nodes_in(Path(out) / "results.csv"))
        _stop_node(second)  # the second node goes, and the flights it was flying with it
        first_out, first_err = first.communicate(timeout=TIMEOUT_S)
        again = subprocess.run(sweep, capture_output=True, text=True, env=env, timeout=TIMEOUT_S)
    finally:
        for node in (second, head):
            if node is not None:
                _stop_node(node)
    print(
        json.dumps(
            {
                "head": head_id[:12],
                "nodes_before_removal": nodes_before_removal,
                "first": {"returncode": first.returncode, "stdout": first_out, "stderr": first_err[-3000:]},
                "again": {"returncode": again.returncode, "stdout": again.stdout, "stderr": again.stderr[-3000:]},
            }
        )
    )


def _alive_nodes(address: str, env: dict[str, str]) -> dict[str, bool]:
    """The cluster's live nodes: {node id: whether it is the head} (empty while it cannot be reached)."""
    nodes = "{n['NodeID']: 'node:__internal_head__' in n['Resources'] for n in ray.nodes() if n['Alive']}"
    probe = subprocess.run(
        [sys.executable, "-c", f"import json, ray; ray.init(address='{address}', logging_level='ERROR'); "
         f"print(json.dumps({nodes}))"],
        capture_output=True, text=True, env=env,
    )  # fmt: skip
    lines = probe.stdout.strip().splitlines()
    return json.loads(lines[-1]) if probe.returncode == 0 and lines and lines[-1].startswith("{") else {}


if __name__ == "__main__":
    main(*sys.argv[1:4])
