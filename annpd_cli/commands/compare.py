"""``annpd compare``: its options checked and read into ``CompareOptions`` (``compare_options``)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from annpd_cli.commands import options

if TYPE_CHECKING:
    from annpd_cli.mission import Mission
    from annpd_cli.plugin.declaration import ControllerInfo


@dataclass(frozen=True, slots=True)
class CompareOptions:
    """What ``annpd compare`` flies (``compare.run_compare``'s arguments but the progress callback)."""

    mission_path: Path
    mission: Mission
    controllers: list[ControllerInfo]
    seeds: list[int]
    jobs: int
    speed: str
    out_dir: Path
    gains_paths: dict[str, Path]


def compare_options(
    mission_file: Path,
    *,
    controllers: str,
    seeds: str,
    jobs: int,
    speed: str,
    out: Path | None,
    gains: Sequence[str],
) -> CompareOptions:
    """``CompareOptions`` from ``annpd compare``'s values (``annpd compare --help``), each checked;
    every gains file is read here once, so that a bad file is one error, not one per flight.

    Raises:
        BadInput: a bad controller list, ``--jobs`` or ``--speed``.
        ControllerError: a controller that cannot be found or loaded.
        CompareError: bad ``--seeds``, or ``--gains`` for a controller not flown or given twice.
        GainsError, MissionError: a bad file (its own one-line error).
    """
    from annpd_cli.compare import default_out_dir, parse_gains_options, parse_seeds
    from annpd_cli.mission import load_mission

    chosen = options.controller_list(controllers)
    options.at_least_one(jobs, "--jobs")
    seed_list = parse_seeds(seeds)
    checked_speed = options.speed(speed)
    gains_paths = parse_gains_options(gains, chosen)
    mission = load_mission(mission_file)
    return CompareOptions(
        mission_path=mission_file,
        mission=mission,
        controllers=chosen,
        seeds=seed_list,
        jobs=jobs,
        speed=checked_speed,
        out_dir=out if out is not None else default_out_dir(mission.name),
        gains_paths=gains_paths,
    )
