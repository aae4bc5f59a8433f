"""``annpd tune``: Optuna's TPE searches one controller's gains on a mission over training seeds,
then the best gains are flown on held-out seeds.

- **Score** of a trial: the mean over the training seeds of each flight's score, which is its
  ``tracking.mean_error_m`` when the flight completed (landed in its last phase without a crash,
  summary.json's ``completed``) and ``FAILED_FLIGHT_SCORE_M`` (100 m, far above any flown error)
  when it did not: a crash or a failed landing costs 100 m / (number of seeds) on the mean, more
  than any gain in tracking could win back. Gains the controllers refuse together (α0 above α_max,
  say) score 100 m without flying.
- **Where**: every flight is a study flight (``engine.StudyFlight``) on the same engines as
  ``annpd sweep``; ``ceil(slots / seeds)`` trials run at once, so with ``--jobs`` up to the number
  of training seeds (always with ``--jobs 1``) trials run one after another and the search is
  reproducible trial by trial (TPE seeded, every flight deterministic in lockstep).
- **Resume**: the Optuna study is stored in ``DIR/optuna.db`` (SQLite); a rerun with the same
  controller, mission, space and seeds goes on until ``--trials`` trials are complete. Trials cut
  short by Ctrl-C are marked failed and flown anew; the sampler is seeded with
  ``SAMPLER_SEED`` + the number of trials stored, so a resumed search is reproducible too.
- **Out**: ``DIR/trials/NNNN/`` (each trial's gains.toml and flight logs), ``DIR/best-gains.toml``
  (the controller's gains file: ``fly --gains`` and ``compare --gains`` read it), ``DIR/holdout/``
  (the best gains on the held-out seeds) and ``DIR/tune.json`` (scores with their spread).
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from annpd_cli.compare import mean_std
from annpd_cli.control import GainsError, dump_gains, gains_with
from annpd_cli.mission import Mission
from annpd_cli.plugin.declaration import ControllerInfo
from annpd_cli.study.bundle import MissionBundle
from annpd_cli.study.ctrl_c import POLL_S, CtrlC
from annpd_cli.study.engine import Engine, FlownFlight, StudyFlight
from annpd_cli.study.files import write_text_atomically
from annpd_cli.study.space import Space

FAILED_FLIGHT_SCORE_M = 100.0
"""The score of a flight that did not complete (crash, failed landing, no touchdown), m."""
SAMPLER_SEED = 1
BEST_GAINS = "best-gains.toml"
TUNE_JSON = "tune.json"
OPTUNA_DB = "optuna.db"
STUDY_NAME = "annpd-tune"


class TuneError(ValueError):
    """A tune that cannot go on (every trial failing); one line."""


class TuneFolderError(TuneError):
    """The output folder holds a tune of another controller, mission, space or seeds; one line."""


class TuneInterrupted(KeyboardInterrupt):
    """Ctrl-C during a tune: the flights in progress were cancelled, the study kept."""

    def __init__(self, message: str) -> None:
        super().__init__(message)
        self.message = message


@dataclass(frozen=True, slots=True)
class TuneSetup:
    """What ``annpd tune`` was asked: the controller, its mission (and bundle), the space (a file,
    or the one the controller declares), the number of complete trials wanted, the training and
    held-out seeds and the output folder."""

    controller: ControllerInfo
    mission_path: Path
    mission: Mission
    bundle: MissionBundle
    space: Space
    trials: int
    seeds: tuple[int, ...]
    holdout: tuple[int, ...]
    out_dir: Path


def default_out_dir(controller: str, mission_name: str) -> Path:
    """Where ``annpd tune`` writes without ``--out``: ``logs/tune/<controller>-<mission>``."""
    return Path("logs") / "tune" / f"{controller}-{mission_name}"


def flight_score(summary: Mapping[str, Any] | None) -> float:
    """One flight's score (m): its mean Euclidean error when it completed, else the penalty."""
    if summary is None or not summary.get("completed"):
        return FAILED_FLIGHT_SCORE_M
    error = (summary.get("tracking") or {}).get("mean_error_m")
    return float(error) if isinstance(error, (int, float)) and math.isfinite(error) else FAILED_FLIGHT_SCORE_M


@dataclass
class _TrialRun:
    trial: Any  # optuna.Trial
    gains_toml: str
    summaries: dict[int, dict[str, Any] | None] = field(default_factory=dict)
    errors: list[str] = field(default_factory=list)


OnFlight = Callable[[FlownFlight], None]


def open_study(setup: TuneSetup) -> Any:
    """The Optuna study in ``DIR/optuna.db``: created, or loaded and checked to be this tune's.

    Raises:
        TuneFolderError: the folder holds a tune of another controller, mission, space or seeds.
    """
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    attrs = {
        "controller": setup.controller.name,
        "mission_digest": setup.bundle.digest,
        "space_digest": setup.space.digest,
        "seeds": list(setup.seeds),
    }
    setup.out_dir.mkdir(parents=True, exist_ok=True)
    storage = optuna.storages.RDBStorage(f"sqlite:///{(setup.out_dir / OPTUNA_DB).resolve()}")
    names = [summary.study_name for summary in optuna.get_all_study_summaries(storage)]
    if STUDY_NAME in names:
        stored = optuna.load_study(study_name=STUDY_NAME, storage=storage).user_attrs
        for key, value in attrs.items():
            if stored.get(key) != value:
                raise TuneFolderError(
                    f"{setup.out_dir}: holds a tune with another {key.replace('_', ' ')} "
                    f"({stored.get(key)!r}, not {value!r}): give another --out"
                )
    previous = len(optuna.load_study(study_name=STUDY_NAME, storage=storage).trials) if STUDY_NAME in names else 0
    study = optuna.create_study(
        study_name=STUDY_NAME,
        storage=storage,
        direction="minimize",
        load_if_exists=True,
        sampler=optuna.samplers.TPESampler(seed=SAMPLER_SEED + previous),
    )
    for key, value in attrs.items():
        study.set_user_attr(key, value)
    for trial in study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.RUNNING,)):
        study.tell(trial.number, state=optuna.trial.TrialState.FAIL)  # cut short by an interruption
    return study


def _distributions(space: Space) -> dict[str, Any]:
    import optuna

    dists: dict[str, Any] = {}
    for d in space.dimensions:
        if d.integer:
            dists[d.name] = optuna.distributions.IntDistribution(int(d.low), int(d.high), log=d.scale == "log")
        else:
            dists[d.name] = optuna.distributions.FloatDistribution(d.low, d.high, log=d.scale == "log")
    return dists


def _flight(setup: TuneSetup, gains_toml: str, seed: int, tag: str, log_subdir: str) -> StudyFlight:
    return StudyFlight(
        tag=tag,
        mission=setup.bundle,
        controller=setup.controller.name,
        seed=seed,
        gains_toml=gains_toml,
        out_dir=str(setup.out_dir.resolve()),
        log_subdir=log_subdir,
        study_name=f"tune-{setup.controller.name}-{setup.mission.name}",
        controller_ref=setup.controller.ref,
    )


def _scores(summaries: Mapping[int, Mapping[str, Any] | None], seeds: Sequence[int]) -> dict[str, Any]:
    """Mean ± std of the flights' scores over ``seeds``, with the count completed and each score."""
    scores = [flight_score(summaries.get(seed)) for seed in seeds]
    completed = sum(1 for seed in seeds if (summaries.get(seed) or {}).get("completed"))
    return {**mean_std(scores), "completed": completed, "scores": dict(zip(map(str, seeds), scores, strict=True))}


def run_tune(setup: TuneSetup, study: Any, engine: Engine, on_flight: OnFlight | None = None) -> dict[str, Any]:
    """Search (``study`` from ``open_study``), write ``best-gains.toml``, fly it on the held-out
    seeds, write ``tune.json``.

    Returns:
        The tune.json object: the search (``trials`` complete / failed), the best trial's
        ``params``, its ``train`` score and the best gains' ``holdout`` score (each mean ± std over
        the seeds, with the flights completed and each flight's score), and ``best_gains``.

    Raises:
        TuneError: more failed trials than ``trials`` in this run.
        TuneInterrupted: Ctrl-C (the trials complete so far stay in the study).
    """
    import optuna

    complete = optuna.trial.TrialState.COMPLETE
    distributions = _distributions(setup.space)
    parallel = max(1, math.ceil(engine.slots / len(setup.seeds)))
    running: dict[int, _TrialRun] = {}
    failed_here = 0

    def done_count() -> int:
        return len(study.get_trials(deepcopy=False, states=(complete,)))

    with CtrlC() as ctrl_c:
        while (done_count() < setup.trials or running) and not ctrl_c.pressed:
            while len(running) < parallel and done_count() + len(running) < setup.trials:
                _start_trial(setup, study, distributions, engine, running)
            for flown in engine.wait(POLL_S):
                if on_flight is not None:
                    on_flight(flown)
                error = _record_flight(setup, study, running, flown)
                if error is not None:
                    failed_here += 1
                    if failed_here > setup.trials:
                        raise TuneError(f"{failed_here} trials failed to fly; the last: {error}")
        if ctrl_c.pressed:
            engine.cancel()
    if ctrl_c.pressed:  # read again with SIGINT's handler back: one during the last check is not lost
        raise TuneInterrupted(
            f"interrupted: {done_count()} of {setup.trials} trials complete in {setup.out_dir / OPTUNA_DB}; "
            "run it again to resume"
        )
    return _finish(setup, study, engine, on_flight)


def _start_trial(
    setup: TuneSetup, study: Any, distributions: dict[str, Any], engine: Engine, running: dict[int, _TrialRun]
) -> None:
    """Ask ``study`` for a trial: gains the controllers refuse get the failed flight's score at once;
    others are written to the trial's folder and flown on every training seed (``running``)."""
    trial = study.ask(distributions)
    try:
        gains = gains_with(setup.controller, trial.params, str(setup.space.path))
    except GainsError as exc:
        trial.set_user_attr("refused", exc.message)
        study.tell(trial, FAILED_FLIGHT_SCORE_M)
        return
    text = dump_gains(gains, setup.controller.name, comment=f"annpd tune: trial {trial.number}")
    trial_dir = f"trials/{trial.number:04d}"
    write_text_atomically(setup.out_dir / trial_dir / "gains.toml", text)
    running[trial.number] = _TrialRun(trial, text)
    for seed in setup.seeds:
        tag = f"{trial.number}/{seed}"
        engine.submit(_flight(setup, text, seed, tag, f"{trial_dir}/{setup.controller.name}-s{seed}"))


def _record_flight(setup: TuneSetup, study: Any, running: dict[int, _TrialRun], flown: FlownFlight) -> str | None:
    """Record a training flight of a trial in ``running``; with its last seed in, tell ``study`` the
    trial's score, or that it failed. Returns the failed trial's first error, else None."""
    import optuna

    number, _, seed_text = flown.flight.tag.partition("/")
    run = running[int(number)]
    run.summaries[int(seed_text)] = flown.summary
    if flown.summary is None:
        run.errors.append(f"seed {seed_text}: {flown.error}")
    if len(run.summaries) < len(setup.seeds):
        return None
    del running[int(number)]
    if run.errors:
        run.trial.set_user_attr("errors", run.errors)
        study.tell(run.trial, state=optuna.trial.TrialState.FAIL)
        return run.errors[0]
    stats = _scores(run.summaries, setup.seeds)
    run.trial.set_user_attr("train", stats)
    study.tell(run.trial, stats["mean"])
    return None


def _finish(setup: TuneSetup, study: Any, engine: Engine, on_flight: OnFlight | None) -> dict[str, Any]:
    """Best gains to best-gains.toml, then on the held-out seeds; tune.json."""
    import optuna

    best = study.best_trial
    gains = gains_with(setup.controller, best.params, str(setup.space.path))
    train = best.user_attrs.get("train") or {"mean": best.value, "std": None, "n": 0, "completed": 0, "scores": {}}
    name = setup.controller.name
    params = "" if setup.space.declared else f" --params {setup.space.path}"
    header = (
        f"annpd tune {setup.controller.ref} {setup.mission_path}{params}: trial {best.number}, "
        f"train score {train['mean']:.4f} m (seeds {_seed_text(setup.seeds)})"
    )
    best_path = setup.out_dir / BEST_GAINS
    write_text_atomically(best_path, dump_gains(gains, name, comment=header))
    summaries: dict[int, dict[str, Any] | None] = {}
    holdout_text = dump_gains(gains, name)
    with CtrlC() as ctrl_c:
        for seed in setup.holdout:
            flight = _flight(setup, holdout_text, seed, str(seed), f"holdout/{name}-s{seed}")
            engine.submit(flight)
        while engine.pending and not ctrl_c.pressed:
            for flown in engine.wait(POLL_S):
                if on_flight is not None:
                    on_flight(flown)
                summaries[int(flown.flight.tag)] = flown.summary
        if ctrl_c.pressed:
            engine.cancel()
    if ctrl_c.pressed:
        raise TuneInterrupted(f"interrupted while flying the held-out seeds; {best_path} is written")
    holdout = _scores(summaries, setup.holdout) if setup.holdout else None
    if holdout is not None:
        header += f"; held out {holdout['mean']:.4f} ± {holdout['std']:.4f} m (seeds {_seed_text(setup.holdout)})"
        write_text_atomically(best_path, dump_gains(gains, name, comment=header))
    states = [trial.state for trial in study.get_trials(deepcopy=False)]
    result = {
        "controller": name,
        "mission": setup.mission.name,
        "mission_path": str(setup.mission_path),
        "space_path": str(setup.space.path),
        "space_declared": setup.space.declared,
        "seeds": list(setup.seeds),
        "holdout_seeds": list(setup.holdout),
        "failed_flight_score_m": FAILED_FLIGHT_SCORE_M,
        "trials": {
            "complete": states.count(optuna.trial.TrialState.COMPLETE),
            "failed": states.count(optuna.trial.TrialState.FAIL),
        },
        "best": {"trial": best.number, "params": best.params, "train": train, "holdout": holdout},
        "best_gains": str(best_path),
    }
    write_text_atomically(setup.out_dir / TUNE_JSON, json.dumps(result, indent=2))
    return result


def _seed_text(seeds: Sequence[int]) -> str:
    return (
        f"{seeds[0]}-{seeds[-1]}" if list(seeds) == list(range(seeds[0], seeds[-1] + 1)) else ",".join(map(str, seeds))
    )


def tune_table(result: Mapping[str, Any]) -> Any:
    """tune.json as a rich table: each tuned gain's best value, then the train and held-out scores."""
    from rich.table import Table

    best = result["best"]
    table = Table(
        title=f"{result['controller']} on {result['mission']}: trial {best['trial']} of {result['trials']['complete']}"
    )
    table.add_column("")
    table.add_column("value", justify="right")
    for name, value in best["params"].items():
        table.add_row(name, f"{value:.6g}")
    for label, stats, seeds in (
        ("train score (m)", best["train"], result["seeds"]),
        ("held-out score (m)", best["holdout"], result["holdout_seeds"]),
    ):
        if stats is None or stats["mean"] is None:
            continue
        spread = f" ± {stats['std']:.4f}" if stats.get("std") is not None else ""
        table.add_row(
            f"{label}, seeds {_seed_text(seeds)}",
            f"{stats['mean']:.4f}{spread}  ({stats['completed']}/{len(seeds)} completed)",
        )
    return table
