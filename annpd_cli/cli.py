"""The ``annpd`` command line: a thin typer shell that parses the options and prints the results.

What a command checks and builds from its options lives in ``annpd_cli.commands`` (one module per
command family), what it does in the packages. A command returns its work instead of doing it:
:func:`main` runs it outside typer, which would turn Ctrl-C into an exit of its own, so that every
error, Ctrl-C included, meets the one table from error class to exit status (``exit_statuses``).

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
from typing import TYPE_CHECKING, Annotated, Any

import typer
from rich.console import Console

if TYPE_CHECKING:  # the commands import what they need when they run: `annpd --help` stays fast
    from .commands.compare import CompareOptions
    from .flight.fly import FlightOutcome, FlyOptions
    from .flight.view import FlightView
    from .study.engine import Engine

EXIT_FAILED = 1
EXIT_BAD_INPUT = 2
EXIT_LINK = 3
EXIT_INTERRUPTED = 130

Work = Callable[[], None]
"""What a command returns: its work, run by ``main``."""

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

# No emoji codes either: a path such as "controller.py:X:" is text, not ":x:".
err_console = Console(stderr=True, highlight=False, soft_wrap=True, emoji=False)
# Tables on stdout: a pipe or a file gets 120 columns, not rich's 80, so Table 1 stays readable.
TABLE_WIDTH_NOT_A_TTY = 120

# The options that several commands share.
MissionFile = Annotated[Path, typer.Argument(help="Mission TOML file.")]
SigningKey = Annotated[
    Path | None,
    typer.Option(
        "--signing-key",
        help="MAVLink 2 signing key file (32 bytes, 64 hex digits, or a passphrase hashed with SHA-256 as "
        "MAVProxy does).",
    ),
]
RequireSigning = Annotated[
    bool,
    typer.Option(
        "--require-signing", help="With --signing-key: refuse a vehicle whose messages are not signed with it."
    ),
]
Ray = Annotated[
    str | None,
    typer.Option("--ray", help="auto: start a local Ray instance; HOST:PORT or ray://HOST:PORT: join that cluster."),
]


def _out(default: str) -> Any:
    """``--out FOLDER``, its help naming the ``default`` folder."""
    return typer.Option("--out", help=f"Output folder (default: {default}).")


def _stdout_console() -> Console:
    console = Console(highlight=False, emoji=False)
    if not console.is_terminal:
        console = Console(highlight=False, width=TABLE_WIDTH_NOT_A_TTY, emoji=False)
    return console


def _warn(text: str) -> None:
    """A warning: one line on stderr, whatever ``--quiet`` says."""
    err_console.print(f"warning: {text}", markup=False)


def _say(quiet: bool) -> Callable[[str], None]:
    """Where progress lines go: stderr, or nowhere with ``--quiet``."""
    if quiet:
        return lambda text: None
    return lambda text: err_console.print(text, markup=False)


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


# annpd fly's own options.
FlyConnect = Annotated[
    str | None,
    typer.Option(
        "--connect",
        help="Autopilot URL (udpin://0.0.0.0:14540, udpout://, tcpout://, serial:///dev/ttyACM0:921600 or "
        "pymavlink style). Without it the built-in vehicle is started.",
    ),
]
FlyController = Annotated[
    str,
    typer.Option(
        "--controller",
        help="annpd (ANN-PD), pid (PID_pos), fcu (PID_FCU: the autopilot's position controller), an installed "
        "controller's name (annpd controllers), MODULE:CLASS or FILE.py:CLASS (docs/writing-a-controller.md).",
    ),
]
FlySpeed = Annotated[
    str, typer.Option("--speed", help="Built-in vehicle only: 1 (real time), a factor N, or max (lockstep).")
]
FlyInstance = Annotated[
    int | None,
    typer.Option(
        "--instance", help="Built-in vehicle only: PX4 SITL instance (ports +N). Default: the first free one."
    ),
]
FlyYes = Annotated[
    bool,
    typer.Option("--yes", help="Arm a real vehicle without asking (needed when standard input is not a terminal)."),
]
FlyGains = Annotated[
    Path | None,
    typer.Option(
        "--gains",
        help="The flown controller's gains file (TOML, docs/gains.md), e.g. a tune's best-gains.toml. "
        "PID_FCU's (PX4 parameters) apply to the built-in vehicle only.",
    ),
]
FlySetParams = Annotated[
    bool,
    typer.Option(
        "--set-params",
        help="Real vehicle: set the mission's \\[autopilot] params that differ for the flight, and restore them after "
        "(the built-in vehicle always gets them).",
    ),
]


@app.command("fly")
def fly_command(
    mission_file: MissionFile,
    connect: FlyConnect = None,
    controller: FlyController = "annpd",
    speed: FlySpeed = "1",
    instance: FlyInstance = None,
    seed: Annotated[int | None, typer.Option("--seed", help="Overrides the mission's \\[vehicle] seed.")] = None,
    log_dir: Annotated[Path, typer.Option("--log-dir", help="Where the flight's log folder goes.")] = Path("logs"),
    json_out: Annotated[bool, typer.Option("--json", help="Print summary.json last on stdout.")] = False,
    quiet: Annotated[bool, typer.Option("--quiet", help="Only the result.")] = False,
    yes: FlyYes = False,
    signing_key: SigningKey = None,
    require_signing: RequireSigning = False,
    gains: FlyGains = None,
    set_params: FlySetParams = False,
) -> Work:
    """Fly a mission on the built-in vehicle or a real PX4."""
    from .commands.fly import fly_options

    def work() -> None:
        options = fly_options(
            mission_file,
            controller=controller,
            connect=connect,
            speed=speed,
            instance=instance,
            signing_key=signing_key,
            require_signing=require_signing,
            gains=gains,
            seed=seed,
            log_dir=log_dir,
            yes=yes,
            set_params=set_params,
        )
        outcome = _fly(options, quiet)
        _print_flight(outcome.summary, outcome.log_dir, json_out)

    return work


def _fly(options: FlyOptions, quiet: bool) -> FlightOutcome:
    """Fly with the live panel on a terminal (plain lines otherwise, nothing with ``--quiet``)."""
    from .commands.fly import fly
    from .flight.view import LiveView, PlainView

    say = _say(quiet)
    view: FlightView | None = None
    display: AbstractContextManager[object] = nullcontext()
    if not quiet and err_console.is_terminal:
        view = display = LiveView(err_console, options.mission.name)
    elif not quiet:
        view = PlainView(say)
    with display:
        return fly(options, say=say, confirm=_confirm, view=view, warn=_warn)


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


def _print_result(table: Any, line: str, result: Any, json_out: bool) -> None:
    """A command's table and one line on stdout, then ``result`` as JSON with ``--json``."""
    console = _stdout_console()
    console.print(table)
    console.print(line)
    if json_out:
        print(json.dumps(result))


def _print_flight(summary: dict[str, Any], log_dir: Path, json_out: bool) -> None:
    """The flight's table and log folder on stdout (then summary.json with ``--json``); exit 1
    unless it completed without a crash."""
    from .report import summary_table

    _print_result(summary_table([summary]), f"log: {log_dir}", summary, json_out)
    if not (summary.get("completed") and not summary.get("crashed")):
        raise typer.Exit(EXIT_FAILED)


@fail_app.command("motor")
def fail_motor_command(
    motor: Annotated[
        int,
        typer.Argument(
            help="Motor number, 1 to the vehicle's motor count (CA_ROTOR_COUNT, else MAV_TYPE); on the built-in Y6 "
            "1-6 in the paper's numbering.",
        ),
    ],
    connect: Annotated[
        str, typer.Option("--connect", help="Vehicle URL (default: the ground-station port).")
    ] = "udpin://0.0.0.0:14550",
    restore: Annotated[bool, typer.Option("--restore", help="Restore the motor instead of stopping it.")] = False,
    sysid: Annotated[
        int | None, typer.Option("--sysid", help="Target system id (default: the first autopilot heard).")
    ] = None,
    timeout_s: Annotated[float, typer.Option("--timeout", help="Seconds to wait for the vehicle's heartbeat.")] = 10.0,
    signing_key: SigningKey = None,
    require_signing: RequireSigning = False,
) -> Work:
    """Stop (or restore) one motor of a running vehicle with MAV_CMD_INJECT_FAILURE."""
    from .commands.vehicle import fail_motor

    def work() -> None:
        print(
            fail_motor(
                connect,
                motor,
                restore=restore,
                sysid=sysid,
                timeout_s=timeout_s,
                warn=_warn,
                signing_key=signing_key,
                require_signing=require_signing,
            )
        )

    return work


@mission_app.command("check")
def mission_check_command(
    mission_file: MissionFile,
    connect: Annotated[
        str | None,
        typer.Option(
            "--connect",
            help="Also check it against a running vehicle's limits (its PX4 parameters) at this URL, e.g. "
            "udpin://0.0.0.0:14550.",
        ),
    ] = None,
    strict: Annotated[bool, typer.Option("--strict", help="With --connect: exit 1 when there is any warning.")] = False,
    timeout_s: Annotated[
        float, typer.Option("--timeout", help="With --connect: seconds to wait for the heartbeat.")
    ] = 10.0,
    signing_key: SigningKey = None,
    require_signing: RequireSigning = False,
) -> Work:
    """Validate a mission file: one line, exit 0 when it is good, 2 when not.

    With --connect, warnings (stderr) say phase by phase where it asks more than the vehicle
    allows; exit 0 with warnings (1 with --strict), 2 for what the vehicle cannot fly at all.
    """
    from .commands.vehicle import check_on_vehicle, check_strict

    def work() -> None:
        from .commands.errors import BadInput, CommandFailed
        from .mission import load_mission

        check_strict(strict, connect)
        mission = load_mission(mission_file)
        plan = mission.plan((0.0, 0.0, 0.0))
        print(f"{mission_file}: ok: '{mission.name}', {len(plan.phases)} phases, {plan.duration_s:.1f} s")
        if connect is None:
            return
        found = check_on_vehicle(
            mission, connect, timeout_s=timeout_s, signing_key=signing_key, require_signing=require_signing
        )
        print(found.vehicle_line)
        for text in found.warnings:
            _warn(text)
        for text in found.errors[:-1]:
            err_console.print(f"annpd: {text}", markup=False)
        if found.errors:
            raise BadInput(found.errors[-1])
        if strict and found.warnings:
            raise CommandFailed(f"--strict: {len(found.warnings)} warnings against {connect}")

    return work


@mission_app.command("show")
def mission_show_command(mission_file: MissionFile) -> Work:
    """Print a mission's phases, length, duration and peak speed."""

    def work() -> None:
        from .mission import describe, load_mission

        _stdout_console().print(describe(load_mission(mission_file)))

    return work


@app.command("compare")
def compare_command(
    mission_file: MissionFile,
    controllers: Annotated[
        str,
        typer.Option(
            "--controllers", help="Comma-separated: annpd, pid, fcu, installed names, MODULE:CLASS or FILE.py:CLASS."
        ),
    ] = "annpd,pid,fcu",
    seeds: Annotated[str, typer.Option("--seeds", help="Seeds: 1-10, 3, or 1,4,7-9.")] = "1-10",
    jobs: Annotated[
        int, typer.Option("--jobs", help="Flights in parallel (default: the number of cores).")
    ] = os.cpu_count() or 1,
    speed: Annotated[
        str, typer.Option("--speed", help="The built-in vehicle's speed: max (lockstep), N or 1.")
    ] = "max",
    out: Annotated[Path | None, _out("logs/compare-<mission>")] = None,
    json_out: Annotated[bool, typer.Option("--json", help="Print compare.json last on stdout.")] = False,
    gains: Annotated[
        list[str],
        typer.Option(
            "--gains",
            help="CONTROLLER=FILE: that controller's gains file (repeatable), e.g. annpd=tune/best-gains.toml. "
            "A bare FILE is for the controller it names.",
        ),
    ] = [],  # noqa: B006 - typer reads the default, nothing changes it
) -> Work:
    """Fly every controller × seed on the built-in vehicle and print Table 1 beside the paper's."""
    from .commands.compare import compare_options

    def work() -> None:
        from .compare import compare_table

        options = compare_options(
            mission_file, controllers=controllers, seeds=seeds, jobs=jobs, speed=speed, out=out, gains=gains
        )
        result = _run_compare(options)
        _print_result(compare_table(result), f"compare.json and figures: {options.out_dir}", result, json_out)

    return work


def _run_compare(options: CompareOptions) -> dict[str, Any]:
    """``compare.run_compare`` under a progress bar that prints each failed flight's error line."""
    from .compare import run_compare

    progress, task = _progress(len(options.controllers) * len(options.seeds), f"flying {options.mission.name}")
    failures = 0

    def on_done(run: Any) -> None:
        nonlocal failures
        if run.error:
            failures += 1
            progress.console.print(f"{run.job.controller} seed {run.job.seed}: {run.error}", markup=False)
        progress.update(task, advance=1, failed=failures)

    with progress:
        return run_compare(
            options.mission_path,
            options.mission.name,
            options.controllers,
            options.seeds,
            options.jobs,
            options.speed,
            options.out_dir,
            on_done=on_done,
            gains_paths=options.gains_paths,
        )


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


def _flights_progress(engine: Engine, total: int, description: str) -> tuple[Any, Callable[[Any], None]]:
    """The progress bar of a sweep or a tune and what to call after each flight (a flight without a
    summary prints its tag and error line); says where the flights run."""
    progress, task = _progress(total, description)
    failures = 0

    def on_flight(flown: Any) -> None:
        nonlocal failures
        if flown.summary is None:
            failures += 1
            progress.console.print(f"{flown.flight.tag}: {flown.error or 'no summary'}", markup=False)
        progress.update(task, advance=1, failed=failures)

    _say(False)(engine.where)
    return progress, on_flight


@app.command("sweep")
def sweep_command(
    study_file: Annotated[Path, typer.Argument(help='Study TOML file (missions/README.md, "Studies").')],
    out: Annotated[Path | None, _out("logs/studies/<name>")] = None,
    jobs: Annotated[
        int | None,
        typer.Option("--jobs", help="Flights at once (default: the number of cores; with --ray, the cluster's CPUs)."),
    ] = None,
    ray: Ray = None,
    json_out: Annotated[
        bool, typer.Option("--json", help="Print runs, completed, skipped, failed, out as JSON last.")
    ] = False,
) -> Work:
    """Fly a study: every grid cell × controller × seed, resumable, into results.csv and summary.json."""
    from .commands.study import make_engine, sweep_options

    def work() -> None:
        from .study.sweep import run_sweep, summary_table

        sweep = sweep_options(study_file, out=out, jobs=jobs, ray=ray)
        with make_engine(jobs, ray, sweep.out_dir) as engine:
            progress, on_flight = _flights_progress(
                engine, sweep.todo, f"{sweep.study.name}: {sweep.skipped} done before"
            )
            with progress:
                result = run_sweep(sweep.study, sweep.out_dir, engine, sweep.table, lambda flown, _: on_flight(flown))
        counts = {key: result[key] for key in ("runs", "completed", "skipped", "failed", "out")}
        line = f"results.csv, summary.json and figures: {sweep.out_dir}"
        _print_result(summary_table(result["summary"]), line, counts, json_out)
        if result["failed"]:
            raise typer.Exit(EXIT_FAILED)

    return work


@app.command("tune")
def tune_command(
    controller: Annotated[
        str,
        typer.Argument(help="Whose gains to tune: annpd, pid, fcu, an installed name, MODULE:CLASS or FILE.py:CLASS."),
    ],
    mission_file: Annotated[Path, typer.Argument(help="Mission TOML file the score is flown on.")],
    trials: Annotated[int, typer.Option("--trials", help="Complete trials wanted (a rerun resumes towards it).")],
    seeds: Annotated[str, typer.Option("--seeds", help="Training seeds: 1-10, 3, or 1,4,7-9.")],
    holdout: Annotated[str, typer.Option("--holdout", help="Held-out seeds the best gains are flown on, e.g. 11-20.")],
    params: Annotated[
        Path | None,
        typer.Option(
            "--params",
            help="Space file: the gains and their ranges (default: the controller's own, annpd controllers --space).",
        ),
    ] = None,
    ray: Ray = None,
    out: Annotated[Path | None, _out("logs/tune/<controller>-<mission>")] = None,
    jobs: Annotated[
        int | None,
        typer.Option(
            "--jobs", help="Flights at once (default: the number of cores); --jobs 1 is reproducible trial by trial."
        ),
    ] = None,
    json_out: Annotated[bool, typer.Option("--json", help="Print tune.json last on stdout.")] = False,
) -> Work:
    """Tune one controller's gains with Optuna (TPE) on training seeds; score the best on held-out seeds."""
    from .commands.study import make_engine, tune_setup

    def work() -> None:
        from .study.tune import open_study, run_tune, tune_table

        setup = tune_setup(
            controller,
            mission_file,
            params=params,
            trials=trials,
            seeds=seeds,
            holdout=holdout,
            out=out,
            jobs=jobs,
            ray=ray,
        )
        with make_engine(jobs, ray, setup.out_dir) as engine:
            study = open_study(setup)
            flights = trials * len(setup.seeds) + len(setup.holdout)
            name = setup.controller.name
            progress, on_flight = _flights_progress(engine, flights, f"tune {name} on {setup.mission.name}")
            with progress:
                result = run_tune(setup, study, engine, on_flight)
        line = f"best gains: {result['best_gains']} (annpd fly --gains, annpd compare --gains {name}=...)"
        _print_result(tune_table(result), line, result, json_out)

    return work


@app.command("report")
def report_command(
    log_dirs: Annotated[list[Path], typer.Argument(help="One or more flight log folders, or one study folder.")],
    out: Annotated[
        Path | None, typer.Option("--out", help="Folder for the figures (default: report/ beside the logs).")
    ] = None,
    json_out: Annotated[bool, typer.Option("--json", help="Print the summaries as JSON last on stdout.")] = False,
) -> Work:
    """Table 1 metrics and Figs 6-10 from flights already flown; a study folder (results.csv) gets
    its summary.json and figures redrawn."""
    from .commands.report import redraw_study, report_flights

    def work() -> None:
        from .study.sweep import is_study_folder, summary_table

        if len(log_dirs) == 1 and is_study_folder(log_dirs[0]):
            summary = redraw_study(log_dirs[0])
            _stdout_console().print(summary_table(summary))
            if json_out:
                print(json.dumps(summary))
            return
        summaries, table = report_flights(log_dirs, out)
        _stdout_console().print(table)
        if json_out:
            print(json.dumps(summaries if len(summaries) > 1 else summaries[0]))

    return work


@app.command("controllers")
def controllers_command(
    space: Annotated[
        str | None,
        typer.Option("--space", help="Print this controller's default tuning space as a space file instead."),
    ] = None,
    json_out: Annotated[bool, typer.Option("--json", help="Print the controllers as JSON last on stdout.")] = False,
) -> Work:
    """List the controllers annpd can fly (built-in, installed, loaded) and where each came from;
    exit 1 if an installed one cannot be loaded or two claim one name."""

    def work() -> None:
        from .commands.controllers import listing, space_file

        if space is not None:
            print(space_file(space), end="")
            return
        table, rows, problems = listing()
        _stdout_console().print(table)
        if json_out:
            print(json.dumps(rows))
        for text in problems[:-1]:
            err_console.print(f"annpd: {text}", markup=False)
        if problems:
            from .commands.errors import CommandFailed

            raise CommandFailed(problems[-1])

    return work


@app.command("doctor")
def doctor_command(
    json_out: Annotated[bool, typer.Option("--json", help="Print the findings as JSON last on stdout.")] = False,
) -> Work:
    """What annpd runs on: the client's and the built-in vehicle's core, versions, the vehicle
    program, free vehicle ports, a C compiler, PX4 SITL (PX4_SITL_DIR). Exit 1 if anything is off."""

    def work() -> None:
        from .commands.errors import CommandFailed
        from .doctor import diagnose

        findings = diagnose()
        console = _stdout_console()
        for finding in findings:
            console.print(f"{'ok ' if finding.ok else 'BAD'} {finding.name}: {finding.value}", markup=False)
        if json_out:
            print(json.dumps([{"name": f.name, "value": f.value, "ok": f.ok} for f in findings]))
        if not all(finding.ok for finding in findings):
            raise CommandFailed("something is off: see the lines marked BAD")

    return work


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


def exit_statuses() -> dict[type[BaseException], int]:
    """Every error class a command can end with, and its exit status; an error takes the status of
    its most specific class here. Imported when an error comes: a command that succeeds loads none
    of these modules."""
    from .commands.errors import BadInput, CommandFailed, LinkDown
    from .compare import CompareError
    from .failure import FailureRefused, MotorNotOnVehicle
    from .flight.builtin_vehicle import VehicleStartError
    from .flight.errors import FlightAborted, FlightInterrupted, VehicleMismatch
    from .link import HeartbeatLost, LinkError, LinkTimeout, LinkUrlError, SigningKeyError, TransportError
    from .mission.errors import FileFieldError
    from .plugin.declaration import ControllerError
    from .study.engine import EngineError
    from .study.ray_engine import ClusterUnreachable, RayAddressError
    from .study.results import ResultsError
    from .study.tune import TuneError, TuneFolderError

    failed = (CommandFailed, FlightAborted, FailureRefused, LinkError, VehicleStartError, EngineError, TuneError)
    bad_input = (
        *(BadInput, typer.TyperException, FileFieldError, SigningKeyError, LinkUrlError, VehicleMismatch),
        *(MotorNotOnVehicle, CompareError, ResultsError, RayAddressError, TuneFolderError, ControllerError),
    )
    link = (LinkDown, HeartbeatLost, LinkTimeout, TransportError, ClusterUnreachable)
    interrupted = (FlightInterrupted, KeyboardInterrupt, EOFError, typer.Abort)
    statuses = ((failed, EXIT_FAILED), (bad_input, EXIT_BAD_INPUT), (link, EXIT_LINK), (interrupted, EXIT_INTERRUPTED))
    return {kind: status for kinds, status in statuses for kind in kinds}


def exit_status(error: BaseException) -> int | None:
    """The exit status of ``error``: that of its most specific class in ``exit_statuses``, None
    when it has none there."""
    statuses = exit_statuses()
    return next((statuses[kind] for kind in type(error).__mro__ if kind in statuses), None)


def _exit_status(error: BaseException) -> int:
    """Print ``error`` as one line and return its exit status; an error of no class in
    ``exit_statuses`` is a bug in annpd, raised again for its traceback."""
    if isinstance(error, typer.Exit):
        return error.exit_code
    if isinstance(error, BrokenPipeError):  # stdout closed early (``annpd report ... | head``), as typer does
        sys.stdout = open(os.devnull, "w")  # noqa: SIM115 - no flush at exit into the closed pipe
        return EXIT_FAILED
    status = exit_status(error)
    if status is None:
        raise error
    if isinstance(error, typer.TyperException):  # usage: a bad option, a missing argument, a wrong type
        message = error.format_message()  # empty: the group's help was shown for a bare `annpd`
    else:
        message = str(error) or ("interrupted" if status == EXIT_INTERRUPTED else type(error).__name__)
    if message:
        err_console.print(f"annpd: {message}", markup=False)
    return status


def main() -> None:
    """Console-script entry point: parse, run the command's work, one-line errors and the
    documented exit statuses."""
    # numpy's OpenBLAS starts a worker thread per core that spins after every call. annpd's matrices
    # are tiny and its parallelism is flights in processes (and the vehicle in its own), so one
    # thread each: set before numpy is first imported, inherited by those processes; a user's setting wins.
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    sys.exit(run_command(sys.argv[1:]))


def run_command(args: list[str]) -> int:
    """Run the ``annpd`` command line ``args`` (without the program's name) in this process and
    return its exit status: what ``main`` does, short of exiting (a study's warm worker flies
    ``annpd fly`` command lines this way). A bug's exception propagates."""
    try:
        work = app(args=args, prog_name="annpd", standalone_mode=False)
        status = work() if callable(work) else work
    except BaseException as error:  # noqa: BLE001 - every error is one line (or a bug's traceback)
        status = _exit_status(error)
    return status if isinstance(status, int) else 0


if __name__ == "__main__":
    main()
