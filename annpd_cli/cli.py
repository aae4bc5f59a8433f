"""The ``annpd`` command line: a thin typer shell over the packages of ``annpd_cli``.

Exit status: 0 done; 1 the flight or command did not succeed; 2 bad input (file, option, URL);
3 the link to the vehicle was lost or never came up; 130 interrupted (Ctrl-C).
Every error is one line on stderr, never a traceback.
"""

from __future__ import annotations

import json
import os
import sys
from collections.abc import Callable
from contextlib import AbstractContextManager, nullcontext
from pathlib import Path
from typing import TYPE_CHECKING, Any

import typer
from rich.console import Console
from typer.exceptions import TyperException

if TYPE_CHECKING:  # the commands import what they need when they run: `annpd --help` stays fast
    from .control import ControllerGains
    from .flight.fly import FlightOutcome, FlyOptions
    from .flight.view import FlightView
    from .mission import Mission

EXIT_FAILED = 1
EXIT_BAD_INPUT = 2
EXIT_LINK = 3
EXIT_INTERRUPTED = 130

app = typer.Typer(
    name="annpd",
    help="ANN-assisted PD position control for multirotors over MAVLink offboard.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)
mission_app = typer.Typer(help="Check and describe mission files.", no_args_is_help=True)
fail_app = typer.Typer(help="Inject failures into a running vehicle.", no_args_is_help=True)
app.add_typer(mission_app, name="mission")
app.add_typer(fail_app, name="fail")

err_console = Console(stderr=True, highlight=False, soft_wrap=True)
# Tables on stdout: a pipe or a file gets 120 columns, not rich's 80, so Table 1 stays readable.
TABLE_WIDTH_NOT_A_TTY = 120


def _stdout_console() -> Console:
    console = Console(highlight=False)
    if not console.is_terminal:
        console = Console(highlight=False, width=TABLE_WIDTH_NOT_A_TTY)
    return console


class CliError(Exception):
    """A one-line error and the exit status that goes with it."""

    def __init__(self, message: str, status: int) -> None:
        super().__init__(message)
        self.status = status


def _print_version(value: bool) -> None:
    if not value:
        return
    from . import __version__
    from .core import client_core

    print(f"annpd {__version__}, core {client_core()}")
    raise typer.Exit()


@app.callback()
def _root(
    version: bool = typer.Option(
        False,
        "--version",
        callback=_print_version,
        is_eager=True,
        help="Print annpd's version and which core runs (compiled, or its Python source and why), then exit.",
    ),
) -> None:
    """ANN-assisted PD position control for multirotors over MAVLink offboard."""


def _load_mission(path: Path) -> Mission:
    from .mission import MissionError, load_mission

    try:
        return load_mission(path)
    except MissionError as exc:
        raise CliError(str(exc), EXIT_BAD_INPUT) from None


def _warn(text: str) -> None:
    """A warning: one line on stderr, whatever ``--quiet`` says."""
    err_console.print(f"warning: {text}", markup=False)


def _load_gains(path: Path | None, controller: str) -> ControllerGains | None:
    """``controller``'s gains from ``--gains FILE`` (None without one)."""
    if path is None:
        return None
    from .control import GainsError, load_gains

    try:
        return load_gains(path, controller)
    except GainsError as exc:
        raise CliError(str(exc), EXIT_BAD_INPUT) from None


def _load_key(path: Path | None, require_signing: bool) -> bytes | None:
    from .link import SigningKeyError, load_signing_key

    if path is None:
        if require_signing:
            raise CliError("--require-signing needs --signing-key FILE", EXIT_BAD_INPUT)
        return None
    try:
        return load_signing_key(path)
    except SigningKeyError as exc:
        raise CliError(str(exc), EXIT_BAD_INPUT) from None


def _parse_speed(speed: str) -> str:
    if speed == "max":
        return speed
    try:
        value = float(speed)
    except ValueError:
        raise CliError(f"--speed {speed!r}: use 1, a factor such as 10, or max", EXIT_BAD_INPUT) from None
    if not value > 0:
        raise CliError(f"--speed {speed!r}: the factor must be positive", EXIT_BAD_INPUT)
    return speed


@app.command("fly")
def fly_command(
    mission_file: Path = typer.Argument(..., help="Mission TOML file."),
    connect: str | None = typer.Option(
        None,
        "--connect",
        help="Autopilot URL (udpin://0.0.0.0:14540, udpout://, tcpout://, serial:///dev/ttyACM0:921600 or "
        "pymavlink style). Without it the built-in vehicle is started.",
    ),
    controller: str = typer.Option(
        "annpd",
        "--controller",
        help="annpd (ANN-PD), pid (PID_pos) or fcu (PID_FCU: the autopilot's position controller).",
    ),
    speed: str = typer.Option(
        "1", "--speed", help="Built-in vehicle only: 1 (real time), a factor N, or max (lockstep)."
    ),
    instance: int | None = typer.Option(
        None, "--instance", help="Built-in vehicle only: PX4 SITL instance (ports +N). Default: the first free one."
    ),
    seed: int | None = typer.Option(None, "--seed", help="Overrides the mission's \\[vehicle] seed."),
    log_dir: Path = typer.Option(Path("logs"), "--log-dir", help="Where the flight's log folder goes."),
    json_out: bool = typer.Option(False, "--json", help="Print summary.json last on stdout."),
    quiet: bool = typer.Option(False, "--quiet", help="Only the result."),
    yes: bool = typer.Option(
        False, "--yes", help="Arm a real vehicle without asking (needed when standard input is not a terminal)."
    ),
    signing_key: Path | None = typer.Option(
        None,
        "--signing-key",
        help="MAVLink 2 signing key file (32 bytes, 64 hex digits, or a passphrase hashed with SHA-256 as "
        "MAVProxy does).",
    ),
    require_signing: bool = typer.Option(
        False, "--require-signing", help="With --signing-key: refuse a vehicle whose messages are not signed with it."
    ),
    gains: Path | None = typer.Option(
        None,
        "--gains",
        help="The flown controller's gains file (TOML, docs/gains.md), e.g. a tune's best-gains.toml. "
        "PID_FCU's (PX4 parameters) apply to the built-in vehicle only.",
    ),
    set_params: bool = typer.Option(
        False,
        "--set-params",
        help="Real vehicle: set the mission's [autopilot] params that differ for the flight, and restore them after "
        "(the built-in vehicle always gets them).",
    ),
) -> None:
    """Fly a mission on the built-in vehicle or a real PX4."""
    speed = _check_fly_arguments(controller, speed, instance, connect)
    options = _fly_options(
        mission_file, controller, connect, speed, instance, seed, log_dir, yes, signing_key, require_signing, gains
    )
    options.set_params = set_params
    outcome = _fly(options, quiet)
    _print_flight(outcome.summary, outcome.log_dir, json_out)


def _check_fly_arguments(controller: str, speed: str, instance: int | None, connect: str | None) -> str:
    """The options ``annpd fly`` can check without reading a file; returns the checked ``--speed``."""
    from .control import CONTROLLER_IDS
    from .link import LinkUrlError, parse_url

    if controller not in CONTROLLER_IDS:
        raise CliError(f"--controller {controller!r}: choose one of {', '.join(CONTROLLER_IDS)}", EXIT_BAD_INPUT)
    speed = _parse_speed(speed)
    if instance is not None and not 0 <= instance <= 9:
        raise CliError(f"--instance {instance}: PX4 SITL instances are 0-9", EXIT_BAD_INPUT)
    if connect is not None:
        if speed != "1" or instance is not None:
            raise CliError(
                "--speed and --instance apply to the built-in vehicle only, not with --connect", EXIT_BAD_INPUT
            )
        try:
            parse_url(connect)
        except LinkUrlError as exc:
            raise CliError(f"--connect: {exc}", EXIT_BAD_INPUT) from None
    return speed


def _fly_options(
    mission_file: Path,
    controller: str,
    connect: str | None,
    speed: str,
    instance: int | None,
    seed: int | None,
    log_dir: Path,
    yes: bool,
    signing_key: Path | None,
    require_signing: bool,
    gains: Path | None,
) -> FlyOptions:
    """Read the key, the gains and the mission (in that order: the first bad file is the error)."""
    from .control import FcuGains
    from .flight.fly import FlyOptions

    key = _load_key(signing_key, require_signing)
    controller_gains = _load_gains(gains, controller)
    if connect is not None and isinstance(controller_gains, FcuGains) and controller_gains.px4_params():
        raise CliError(
            f"--gains {gains}: PID_FCU's gains are PX4 parameters set on the built-in vehicle; "
            "on a real autopilot set them there",
            EXIT_BAD_INPUT,
        )
    return FlyOptions(
        mission=_load_mission(mission_file),
        mission_path=mission_file,
        controller=controller,
        connect=connect,
        speed=speed,
        instance=instance,
        seed=seed,
        log_dir=log_dir,
        yes=yes,
        signing_key=key,
        require_signing=require_signing,
        gains=controller_gains,
    )


def _fly(options: FlyOptions, quiet: bool) -> FlightOutcome:
    """Fly with the live panel on a terminal (plain lines otherwise, nothing with ``--quiet``);
    every way a flight can fail becomes a one-line ``CliError`` with its exit status."""
    from .flight.builtin_vehicle import VehicleStartError
    from .flight.fly import FlightAborted, FlightInterrupted, VehicleMismatch, fly
    from .flight.view import LiveView, PlainView
    from .link import HeartbeatLost, LinkError, LinkTimeout, TransportError

    say = _say(quiet)
    view: FlightView | None = None
    display: AbstractContextManager[object] = nullcontext()
    if not quiet and err_console.is_terminal:
        view = display = LiveView(err_console, options.mission.name)
    elif not quiet:
        view = PlainView(say)
    try:
        with display:
            return fly(options, say=say, confirm=_confirm, view=view, warn=_warn)
    except FlightInterrupted as exc:
        raise CliError(str(exc), EXIT_INTERRUPTED) from None
    except VehicleMismatch as exc:  # the mission does not fit the vehicle: nothing was armed
        raise CliError(str(exc), EXIT_BAD_INPUT) from None
    except KeyboardInterrupt:
        raise CliError("interrupted before the flight began", EXIT_INTERRUPTED) from None
    except (HeartbeatLost, LinkTimeout) as exc:
        raise CliError(f"{exc}; the vehicle is left to its own failsafe", EXIT_LINK) from None
    except (TransportError, VehicleStartError) as exc:
        raise CliError(str(exc), EXIT_LINK if options.connect else EXIT_FAILED) from None
    except (FlightAborted, LinkError) as exc:
        raise CliError(str(exc), EXIT_FAILED) from None


def _say(quiet: bool) -> Callable[[str], None]:
    """Where ``annpd fly`` prints its progress lines: stderr, or nowhere with ``--quiet``."""
    if quiet:
        return lambda text: None
    return lambda text: err_console.print(text, markup=False)


def _confirm(question: str) -> bool:
    """Ask on the terminal before arming a real vehicle (no is the default).

    Without a terminal on standard input (a script, a service: closed, /dev/null, a pipe) nobody is
    there to answer: that is a "no" (FlightAborted, exit 1) that says so, not an interruption.
    """
    if sys.stdin is None or sys.stdin.closed or not sys.stdin.isatty():
        from .flight.fly import FlightAborted

        raise FlightAborted(
            "no answer on standard input (it is not a terminal): nothing was armed; use --yes to skip the question"
        )
    return bool(typer.confirm(question, default=False, err=True))


def _print_flight(summary: dict[str, Any], log_dir: Path, json_out: bool) -> None:
    """The flight's table and log folder on stdout (then summary.json with ``--json``); exit 1
    unless it completed without a crash."""
    from .report import summary_table

    out = _stdout_console()
    out.print(summary_table([summary]))
    out.print(f"log: {log_dir}")
    if json_out:
        print(json.dumps(summary))
    if not (summary.get("completed") and not summary.get("crashed")):
        raise typer.Exit(EXIT_FAILED)


@fail_app.command("motor")
def fail_motor_command(
    motor: int = typer.Argument(
        ...,
        help="Motor number, 1 to the vehicle's motor count (CA_ROTOR_COUNT, else MAV_TYPE); on the built-in Y6 "
        "1-6 in the paper's numbering.",
    ),
    connect: str = typer.Option(
        "udpin://0.0.0.0:14550", "--connect", help="Vehicle URL (default: the ground-station port)."
    ),
    restore: bool = typer.Option(False, "--restore", help="Restore the motor instead of stopping it."),
    sysid: int | None = typer.Option(None, "--sysid", help="Target system id (default: the first autopilot heard)."),
    timeout_s: float = typer.Option(10.0, "--timeout", help="Seconds to wait for the vehicle's heartbeat."),
    signing_key: Path | None = typer.Option(None, "--signing-key", help="MAVLink 2 signing key file (as annpd fly)."),
    require_signing: bool = typer.Option(
        False, "--require-signing", help="With --signing-key: refuse an unsigned vehicle."
    ),
) -> None:
    """Stop (or restore) one motor of a running vehicle with MAV_CMD_INJECT_FAILURE."""
    from .failure import FailureRefused, MotorNotOnVehicle, inject_motor_failure
    from .link import HeartbeatLost, LinkError, LinkTimeout, LinkUrlError, TransportError

    if motor < 1:
        raise CliError(f"motor {motor}: motors are numbered from 1", EXIT_BAD_INPUT)
    key = _load_key(signing_key, require_signing)
    try:
        message = inject_motor_failure(
            connect,
            motor,
            restore=restore,
            target_system=sysid,
            timeout_s=timeout_s,
            warn=_warn,
            signing_key=key,
            require_signing=require_signing,
        )
    except LinkUrlError as exc:
        raise CliError(f"--connect: {exc}", EXIT_BAD_INPUT) from None
    except MotorNotOnVehicle as exc:
        raise CliError(str(exc), EXIT_BAD_INPUT) from None
    except FailureRefused as exc:
        raise CliError(str(exc), EXIT_FAILED) from None
    except (TransportError, HeartbeatLost, LinkTimeout) as exc:
        raise CliError(str(exc), EXIT_LINK) from None
    except LinkError as exc:
        raise CliError(str(exc), EXIT_FAILED) from None
    print(message)


@mission_app.command("check")
def mission_check_command(
    mission_file: Path = typer.Argument(..., help="Mission TOML file."),
    connect: str | None = typer.Option(
        None,
        "--connect",
        help="Also check it against a running vehicle's limits (its PX4 parameters) at this URL, e.g. "
        "udpin://0.0.0.0:14550.",
    ),
    strict: bool = typer.Option(False, "--strict", help="With --connect: exit 1 when there is any warning."),
    timeout_s: float = typer.Option(10.0, "--timeout", help="With --connect: seconds to wait for the heartbeat."),
    signing_key: Path | None = typer.Option(None, "--signing-key", help="MAVLink 2 signing key file (as annpd fly)."),
    require_signing: bool = typer.Option(
        False, "--require-signing", help="With --signing-key: refuse an unsigned vehicle."
    ),
) -> None:
    """Validate a mission file: one line, exit 0 when it is good, 2 when not.

    With --connect, warnings (stderr) say phase by phase where it asks more than the vehicle
    allows; exit 0 with warnings (1 with --strict), 2 for what the vehicle cannot fly at all.
    """
    mission = _load_mission(mission_file)
    plan = mission.plan((0.0, 0.0, 0.0))
    print(f"{mission_file}: ok: '{mission.name}', {len(plan.phases)} phases, {plan.duration_s:.1f} s")
    if connect is None:
        if strict:
            raise CliError("--strict applies with --connect", EXIT_BAD_INPUT)
        return
    from .flight.vehicle_check import check_on_vehicle
    from .link import HeartbeatLost, LinkError, LinkTimeout, LinkUrlError, TransportError

    key = _load_key(signing_key, require_signing)
    try:
        found = check_on_vehicle(
            mission, connect, timeout_s=timeout_s, signing_key=key, require_signing=require_signing
        )
    except LinkUrlError as exc:
        raise CliError(f"--connect: {exc}", EXIT_BAD_INPUT) from None
    except (TransportError, HeartbeatLost, LinkTimeout) as exc:
        raise CliError(str(exc), EXIT_LINK) from None
    except LinkError as exc:
        raise CliError(str(exc), EXIT_FAILED) from None
    print(found.vehicle_line)
    for text in found.warnings:
        _warn(text)
    if found.errors:
        for text in found.errors[:-1]:
            err_console.print(f"annpd: {text}", markup=False)
        raise CliError(found.errors[-1], EXIT_BAD_INPUT)
    if strict and found.warnings:
        raise CliError(f"--strict: {len(found.warnings)} warnings against {connect}", EXIT_FAILED)


@mission_app.command("show")
def mission_show_command(mission_file: Path = typer.Argument(..., help="Mission TOML file.")) -> None:
    """Print a mission's phases, length, duration and peak speed."""
    from .mission import describe

    _stdout_console().print(describe(_load_mission(mission_file)))


@app.command("compare")
def compare_command(
    mission_file: Path = typer.Argument(..., help="Mission TOML file."),
    controllers: str = typer.Option("annpd,pid,fcu", "--controllers", help="Comma-separated: annpd, pid, fcu."),
    seeds: str = typer.Option("1-10", "--seeds", help="Seeds: 1-10, 3, or 1,4,7-9."),
    jobs: int = typer.Option(os.cpu_count() or 1, "--jobs", help="Flights in parallel (default: the number of cores)."),
    speed: str = typer.Option("max", "--speed", help="The built-in vehicle's speed: max (lockstep), N or 1."),
    out: Path | None = typer.Option(None, "--out", help="Output folder (default: logs/compare-<mission>)."),
    json_out: bool = typer.Option(False, "--json", help="Print compare.json last on stdout."),
    gains: list[str] = typer.Option(
        [],
        "--gains",
        help="CONTROLLER=FILE: that controller's gains file (repeatable), e.g. annpd=tune/best-gains.toml. "
        "A bare FILE is for the controller it names.",
    ),
) -> None:
    """Fly every controller × seed on the built-in vehicle and print Table 1 beside the paper's."""
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    from .compare import CompareError, compare_table, parse_gains_options, parse_seeds, run_compare
    from .control import CONTROLLER_IDS, GainsError
    from .flight.job import FlightResult

    chosen = [c.strip() for c in controllers.split(",") if c.strip()]
    unknown = [c for c in chosen if c not in CONTROLLER_IDS]
    if unknown or not chosen:
        raise CliError(f"--controllers {controllers!r}: choose from {', '.join(CONTROLLER_IDS)}", EXIT_BAD_INPUT)
    if jobs < 1:
        raise CliError(f"--jobs {jobs}: must be at least 1", EXIT_BAD_INPUT)
    try:
        seed_list = parse_seeds(seeds)
    except CompareError as exc:
        raise CliError(str(exc), EXIT_BAD_INPUT) from None
    speed = _parse_speed(speed)
    try:  # each file checked once here, so that a bad file is one error, not one per flight
        gains_paths = parse_gains_options(gains, chosen)
    except (CompareError, GainsError) as exc:
        raise CliError(str(exc), EXIT_BAD_INPUT) from None
    mission = _load_mission(mission_file)
    out_dir = out if out is not None else Path("logs") / f"compare-{mission.name}"
    total = len(chosen) * len(seed_list)
    with Progress(
        TextColumn("{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        console=err_console,
        transient=True,
    ) as progress:
        task = progress.add_task(f"flying {mission.name}", total=total)

        def on_done(run: FlightResult) -> None:
            progress.advance(task)
            if run.error:
                progress.console.print(f"{run.job.controller} seed {run.job.seed}: {run.error}", markup=False)

        result = run_compare(
            mission_file,
            mission.name,
            chosen,
            seed_list,
            jobs,
            speed,
            out_dir,
            on_done=on_done,
            gains_paths=gains_paths,
        )
    console = _stdout_console()
    console.print(compare_table(result))
    console.print(f"compare.json and figures: {out_dir}")
    if json_out:
        print(json.dumps(result))


def _progress(total: int, description: str) -> Any:
    """A rich progress bar on stderr: flights done / total, failures and the time left."""
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    progress = Progress(
        TextColumn("{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn("{task.fields[failed]} failed"),
        TimeElapsedColumn(),
        TextColumn("left"),
        TimeRemainingColumn(),
        console=err_console,
        transient=True,
    )
    return progress, progress.add_task(description, total=total, failed=0)


def _make_out_dir(path: Path, engine: Any) -> None:
    """Create the output folder once the input is checked and ``engine`` is up (nothing is written
    before), or close the engine and give a one-line error."""
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        engine.close()
        raise CliError(f"--out {path}: cannot make the folder ({exc.strerror or exc})", EXIT_BAD_INPUT) from None


def _engine(jobs: int | None, ray: str | None) -> Any:
    """The engine of ``--jobs`` / ``--ray``, or a one-line error."""
    from .study.engine import EngineError
    from .study.engine_choice import make_engine

    if jobs is not None and jobs < 1:
        raise CliError(f"--jobs {jobs}: must be at least 1", EXIT_BAD_INPUT)
    try:
        return make_engine(jobs, ray)
    except EngineError as exc:
        raise CliError(str(exc), EXIT_LINK if ray not in (None, "auto") else EXIT_FAILED) from None


@app.command("sweep")
def sweep_command(
    study_file: Path = typer.Argument(..., help='Study TOML file (missions/README.md, "Studies").'),
    out: Path | None = typer.Option(None, "--out", help="Output folder (default: logs/studies/<name>)."),
    jobs: int | None = typer.Option(
        None, "--jobs", help="Flights at once (default: the number of cores; with --ray, the cluster's CPUs)."
    ),
    ray: str | None = typer.Option(
        None, "--ray", help="auto: start a local Ray instance; HOST:PORT or ray://HOST:PORT: join that cluster."
    ),
    json_out: bool = typer.Option(False, "--json", help="Print runs, completed, skipped, failed, out as JSON last."),
) -> None:
    """Fly a study: every grid cell × controller × seed, resumable, into results.csv and summary.json."""
    from .mission.errors import FileFieldError
    from .study.results import ResultsError
    from .study.spec import load_study
    from .study.sweep import SweepInterrupted, open_table, plan, run_sweep, summary_table

    if jobs is not None and jobs < 1:
        raise CliError(f"--jobs {jobs}: must be at least 1", EXIT_BAD_INPUT)
    try:
        study = load_study(study_file)
    except FileFieldError as exc:
        raise CliError(str(exc), EXIT_BAD_INPUT) from None
    out_dir = out if out is not None else Path("logs") / "studies" / study.name
    try:
        table = open_table(study, out_dir)
    except (ResultsError, OSError) as exc:
        raise CliError(str(exc), EXIT_BAD_INPUT) from None
    todo, skipped = plan(study, out_dir, table)
    engine = _engine(jobs, ray)
    _make_out_dir(out_dir, engine)
    progress, task = _progress(len(todo), f"{study.name}: {skipped} done before")
    failures = 0

    def on_done(flown: Any, recorded: bool) -> None:
        nonlocal failures
        if not recorded:
            failures += 1
            flight = flown.flight
            progress.console.print(f"{flight.tag}: {flown.error or 'no summary'}", markup=False)
        progress.update(task, advance=1, failed=failures)

    try:
        with engine, progress:
            _say(False)(engine.where)
            result = run_sweep(study, out_dir, engine, table, on_done)
    except SweepInterrupted as exc:
        raise CliError(exc.message, EXIT_INTERRUPTED) from None
    console = _stdout_console()
    console.print(summary_table(result["summary"]))
    console.print(f"results.csv, summary.json and figures: {out_dir}")
    if json_out:
        print(json.dumps({key: result[key] for key in ("runs", "completed", "skipped", "failed", "out")}))
    if result["failed"]:
        raise typer.Exit(EXIT_FAILED)


@app.command("tune")
def tune_command(
    controller: str = typer.Argument(..., help="annpd, pid or fcu: whose gains to tune."),
    mission_file: Path = typer.Argument(..., help="Mission TOML file the score is flown on."),
    params: Path = typer.Option(..., "--params", help="Space file: the gains and their ranges (missions/tune/)."),
    trials: int = typer.Option(..., "--trials", help="Complete trials wanted (a rerun resumes towards it)."),
    seeds: str = typer.Option(..., "--seeds", help="Training seeds: 1-10, 3, or 1,4,7-9."),
    holdout: str = typer.Option(..., "--holdout", help="Held-out seeds the best gains are flown on, e.g. 11-20."),
    ray: str | None = typer.Option(
        None, "--ray", help="auto: start a local Ray instance; HOST:PORT or ray://HOST:PORT: join that cluster."
    ),
    out: Path | None = typer.Option(None, "--out", help="Output folder (default: logs/tune/<controller>-<mission>)."),
    jobs: int | None = typer.Option(
        None, "--jobs", help="Flights at once (default: the number of cores); --jobs 1 is reproducible trial by trial."
    ),
    json_out: bool = typer.Option(False, "--json", help="Print tune.json last on stdout."),
) -> None:
    """Tune one controller's gains with Optuna (TPE) on training seeds; score the best on held-out seeds."""
    from .compare import CompareError, parse_seeds
    from .control import CONTROLLER_IDS
    from .mission.errors import FileFieldError
    from .study.bundle import read_bundle
    from .study.space import load_space
    from .study.tune import TuneError, TuneInterrupted, TuneSetup, open_study, run_tune, tune_table

    if controller not in CONTROLLER_IDS:
        raise CliError(f"controller {controller!r}: choose one of {', '.join(CONTROLLER_IDS)}", EXIT_BAD_INPUT)
    if trials < 1:
        raise CliError(f"--trials {trials}: must be at least 1", EXIT_BAD_INPUT)
    if jobs is not None and jobs < 1:
        raise CliError(f"--jobs {jobs}: must be at least 1", EXIT_BAD_INPUT)
    try:
        train_seeds = parse_seeds(seeds)
    except CompareError as exc:
        raise CliError(str(exc), EXIT_BAD_INPUT) from None
    try:
        holdout_seeds = parse_seeds(holdout, "--holdout")
    except CompareError as exc:
        raise CliError(str(exc), EXIT_BAD_INPUT) from None
    try:
        space = load_space(params, controller)
        mission, bundle = read_bundle(mission_file)
    except FileFieldError as exc:
        raise CliError(str(exc), EXIT_BAD_INPUT) from None
    setup = TuneSetup(
        controller=controller,
        mission_path=mission_file,
        mission=mission,
        bundle=bundle,
        space=space,
        trials=trials,
        seeds=tuple(train_seeds),
        holdout=tuple(holdout_seeds),
        out_dir=out if out is not None else Path("logs") / "tune" / f"{controller}-{mission.name}",
    )
    engine = _engine(jobs, ray)
    _make_out_dir(setup.out_dir, engine)
    try:
        study = open_study(setup)
    except TuneError as exc:
        engine.close()
        raise CliError(str(exc), EXIT_BAD_INPUT) from None
    flights = trials * len(train_seeds) + len(holdout_seeds)
    progress, task = _progress(flights, f"tune {controller} on {mission.name}")
    failures = 0

    def on_flight(flown: Any) -> None:
        nonlocal failures
        if flown.summary is None:
            failures += 1
            progress.console.print(f"{flown.flight.tag}: {flown.error or 'no summary'}", markup=False)
        progress.update(task, advance=1, failed=failures)

    try:
        with engine, progress:
            _say(False)(engine.where)
            result = run_tune(setup, study, engine, on_flight)
    except TuneInterrupted as exc:
        raise CliError(exc.message, EXIT_INTERRUPTED) from None
    except TuneError as exc:
        raise CliError(str(exc), EXIT_FAILED) from None
    console = _stdout_console()
    console.print(tune_table(result))
    console.print(f"best gains: {result['best_gains']} (annpd fly --gains, annpd compare --gains {controller}=...)")
    if json_out:
        print(json.dumps(result))


@app.command("report")
def report_command(
    log_dirs: list[Path] = typer.Argument(..., help="One or more flight log folders, or one study folder."),
    out: Path | None = typer.Option(None, "--out", help="Folder for the figures (default: report/ beside the logs)."),
    json_out: bool = typer.Option(False, "--json", help="Print the summaries as JSON last on stdout."),
) -> None:
    """Table 1 metrics and Figs 6-10 from flights already flown; a study folder (results.csv) gets
    its summary.json and figures redrawn."""
    from .flightlog.errors import FlightLogError
    from .report import report
    from .study.sweep import is_study_folder

    if len(log_dirs) == 1 and is_study_folder(log_dirs[0]):
        _report_study(log_dirs[0], json_out)
        return
    for path in log_dirs:
        if not (path / "flight.csv").is_file():
            raise CliError(f"{path}: not a flight log folder (no flight.csv)", EXIT_BAD_INPUT)
    try:
        summaries, table = report(log_dirs, out_dir=out)
    except FlightLogError as exc:  # names the file, the line and the column or key
        raise CliError(str(exc), EXIT_BAD_INPUT) from None
    except (OSError, ValueError) as exc:
        raise CliError(f"report: {exc}", EXIT_BAD_INPUT) from None
    _stdout_console().print(table)
    if json_out:
        print(json.dumps(summaries if len(summaries) > 1 else summaries[0]))


def _report_study(out_dir: Path, json_out: bool) -> None:
    """``annpd report`` on a study folder: summary.json and the figures anew from results.csv."""
    from .study.results import ResultsError
    from .study.sweep import redraw, summary_table

    try:
        summary = redraw(out_dir)
    except (OSError, ValueError, ResultsError) as exc:
        raise CliError(f"report: {exc}", EXIT_BAD_INPUT) from None
    _stdout_console().print(summary_table(summary))
    if json_out:
        print(json.dumps(summary))


@app.command("doctor")
def doctor_command(
    json_out: bool = typer.Option(False, "--json", help="Print the findings as JSON last on stdout."),
) -> None:
    """What annpd runs on: the client's and the built-in vehicle's core, versions, the vehicle
    program, free vehicle ports, a C compiler, PX4 SITL (PX4_SITL_DIR). Exit 1 if anything is off."""
    from .doctor import diagnose

    findings = diagnose()
    console = _stdout_console()
    for finding in findings:
        console.print(f"{'ok ' if finding.ok else 'BAD'} {finding.name}: {finding.value}", markup=False)
    if json_out:
        print(json.dumps([{"name": f.name, "value": f.value, "ok": f.ok} for f in findings]))
    if not all(finding.ok for finding in findings):
        raise CliError("something is off: see the lines marked BAD", EXIT_FAILED)


@app.command(
    "sim",
    context_settings={"allow_extra_args": True, "ignore_unknown_options": True, "help_option_names": []},
    add_help_option=False,
)
def sim_command(ctx: typer.Context) -> None:
    """Run the built-in Y6 vehicle in the foreground (all options: annpd sim --help).

    The vehicle is a separate program (``python -m sim``); this command replaces the current
    process with it, so that annpd_cli never imports ``sim``.
    """
    os.execv(sys.executable, [sys.executable, "-m", "sim", *ctx.args])


def main() -> None:
    """Console-script entry point: one-line errors and the documented exit statuses."""
    # numpy's OpenBLAS starts a worker thread per core that spins after every call. annpd's matrices
    # are tiny and its parallelism is flights in processes (and the vehicle in its own), so one
    # thread each: set before numpy is first imported, inherited by those processes; a user's setting wins.
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    try:
        status = app(standalone_mode=False)
    except CliError as exc:
        err_console.print(f"annpd: {exc}", markup=False)
        sys.exit(exc.status)
    except typer.Exit as exc:
        sys.exit(exc.exit_code)
    except TyperException as exc:  # usage errors: bad option, missing argument, wrong type
        message = exc.format_message()
        if message:  # empty: the group's help was shown for a bare `annpd`
            err_console.print(f"annpd: {message}", markup=False)
        sys.exit(EXIT_BAD_INPUT)
    except (typer.Abort, KeyboardInterrupt):
        err_console.print("annpd: interrupted", markup=False)
        sys.exit(EXIT_INTERRUPTED)
    sys.exit(status if isinstance(status, int) else 0)


if __name__ == "__main__":
    main()
