"""``annpd sweep`` and ``annpd tune``: their options checked and their inputs read (``sweep_options``,
``tune_setup``), and the engine of ``--jobs`` and ``--ray`` (``make_engine``).

The options that need no file are checked first, then the files are read; the engine starts (and
the output folder is made) only after all of that, so that bad input writes nothing.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from annpd_cli.commands import options
from annpd_cli.commands.errors import BadInput

if TYPE_CHECKING:
    from annpd_cli.study.engine import Engine
    from annpd_cli.study.results import ResultsTable
    from annpd_cli.study.spec import Study
    from annpd_cli.study.tune import TuneSetup


@dataclass(frozen=True, slots=True)
class SweepOptions:
    """A study to fly into ``out_dir``: its results ``table`` as found, ``todo`` flights still to fly
    and ``skipped`` ones already in the table (a rerun resumes)."""

    study: Study
    out_dir: Path
    table: ResultsTable
    todo: int
    skipped: int


def check_engine_options(jobs: int | None, ray: str | None) -> None:
    """``--jobs`` (at least 1) and ``--ray`` (``auto`` or a cluster's address), before any file is read.

    Raises:
        BadInput: ``--jobs`` below 1. RayAddressError: ``--ray`` is no address.
    """
    options.at_least_one(jobs, "--jobs")
    if ray is not None and ray != "auto":
        from annpd_cli.study.ray_engine import split_address

        split_address(ray)


def make_engine(jobs: int | None, ray: str | None, out_dir: Path) -> Engine:
    """The engine (``study.engine_choice.make_engine``), then the output folder ``out_dir``: a folder
    that cannot be made closes the engine again (``BadInput``)."""
    from annpd_cli.study.engine_choice import make_engine as make

    engine = make(jobs, ray)
    try:
        options.make_out_dir(out_dir)
    except BadInput:
        engine.close()
        raise
    return engine


def sweep_options(study_file: Path, *, out: Path | None, jobs: int | None, ray: str | None) -> SweepOptions:
    """The study of ``annpd sweep STUDY`` and its results table in ``--out`` (default: the study's).

    Raises:
        BadInput, RayAddressError: as ``check_engine_options``, or a table that cannot be read.
        StudyError, MissionError, GainsError: a bad file (its own one-line error).
        ResultsError: the table holds another study's results.
    """
    from annpd_cli.study.spec import load_study
    from annpd_cli.study.sweep import open_table, plan

    check_engine_options(jobs, ray)
    study = load_study(study_file)
    out_dir = out if out is not None else study.default_out_dir
    try:
        table = open_table(study, out_dir)
    except OSError as exc:
        raise BadInput(str(exc)) from None
    todo, skipped = plan(study, out_dir, table)
    return SweepOptions(study, out_dir, table, len(todo), skipped)


def tune_setup(
    controller: str,
    mission_file: Path,
    *,
    params: Path | None,
    trials: int,
    seeds: str,
    holdout: str,
    out: Path | None,
    jobs: int | None,
    ray: str | None,
) -> TuneSetup:
    """What ``annpd tune CONTROLLER MISSION`` was asked (``annpd tune --help``), each value checked;
    without ``params`` the space is the one the controller declares.

    Raises:
        BadInput, RayAddressError: a bad ``--trials``, or as ``check_engine_options``.
        ControllerError: a controller that cannot be found or loaded.
        CompareError: bad ``--seeds`` or ``--holdout``.
        SpaceError, MissionError: a bad file or declared space (its own one-line error).
    """
    from annpd_cli.compare import parse_seeds
    from annpd_cli.study.bundle import read_bundle
    from annpd_cli.study.space import declared_space, load_space
    from annpd_cli.study.tune import TuneSetup, default_out_dir

    info = options.controller(controller, "controller")
    options.at_least_one(trials, "--trials")
    check_engine_options(jobs, ray)
    train_seeds = parse_seeds(seeds)
    holdout_seeds = parse_seeds(holdout, "--holdout")
    space = load_space(params, info) if params is not None else declared_space(info)
    mission, bundle = read_bundle(mission_file)
    return TuneSetup(
        controller=info,
        mission_path=mission_file,
        mission=mission,
        bundle=bundle,
        space=space,
        trials=trials,
        seeds=tuple(train_seeds),
        holdout=tuple(holdout_seeds),
        out_dir=out if out is not None else default_out_dir(info.name, mission.name),
    )
