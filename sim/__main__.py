"""``python -m sim``: run the built-in vehicle in the foreground (docs/contracts.md §2).

Prints one "listening" line to stdout, then only errors; SIGINT or SIGTERM stops it with exit
status 0 and the endpoint's counters on stderr. With ``--exit-with-parent`` it also stops, with
status 0, once the process that started it has gone and the vehicle is disarmed: an orphaned
vehicle flies on (its offboard-loss failsafe lands it) rather than vanishing in the air. With
``--args-on-stdin`` it loads its modules first and then reads the rest of its command line from
standard input, so that a client can start it before it knows the mission. With ``--serve`` as
well it flies one command line after another: once a run is stopped (SIGTERM or SIGINT) it prints
``sim: ready`` on stdout and reads the next line, and each run is built from its arguments alone,
as a fresh process would build it (a study's warm worker keeps its vehicle this way).
"""

from __future__ import annotations

import os

# numpy's OpenBLAS starts a worker thread per core that spins after every call; the vehicle's
# matrices are 3x3 to 6x6, so it only takes CPU from the vehicle and its client (about 50 ms at
# start, the navigation filter's start-up). Set before numpy is first imported; a user's setting wins.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse
import gc
import json
import signal
import stat
import sys
import time
from collections.abc import Sequence
from pathlib import Path

import sim
from sim.autopilot.params import check_boot_value
from sim.clock import Clock, ClockConfig
from sim.failures import OPTION_SYNTAX, ScheduledFailure, parse_failure
from sim.mavlink import streams
from sim.mavlink.endpoint import Endpoint
from sim.mavlink.link import LinkConfig
from sim.mavlink.signing import SigningKeyError, load_key
from sim.mavlink.transport import UdpConfig
from sim.vehicle import Vehicle, VehicleConfig

# PX4 SITL ports for instance N (ROMFS/px4fmu_common/init.d-posix/px4-rc.mavlink).
OFFBOARD_LOCAL_PORT_BASE = 14580
OFFBOARD_REMOTE_PORT_BASE = 14540
OFFBOARD_REMOTE_PORT_LAST = 14549  # PX4 SITL sends instances above 9 to 14549
GCS_LOCAL_PORT_BASE = 18570
GCS_REMOTE_PORT = 14550
GC_THRESHOLDS = (20_000, 20, 20)  # young-generation allocations, then the two older generations' counts


def _speed(text: str) -> float | None:
    if text == "max":
        return None
    try:
        speed = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number or 'max': {text!r}") from None
    if not speed > 0.0:
        raise argparse.ArgumentTypeError(f"speed must be > 0: {text!r}")
    return speed


def _instance(text: str) -> int:
    instance = int(text)
    if instance < 0:
        raise argparse.ArgumentTypeError(f"instance must be >= 0: {text!r}")
    return instance


def _mass_kg(text: str) -> float:
    mass_kg = float(text)
    if not mass_kg > 0.0:
        raise argparse.ArgumentTypeError(f"mass must be > 0 kg: {text!r}")
    return mass_kg


def _failure(text: str) -> ScheduledFailure:
    try:
        return parse_failure(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def _port(text: str) -> int:
    port = int(text)
    if not 0 <= port <= 65535:
        raise argparse.ArgumentTypeError(f"not a UDP port: {text!r}")
    return port


def build_parser() -> argparse.ArgumentParser:
    """The command line of docs/contracts.md §2."""
    parser = argparse.ArgumentParser(
        prog="python -m sim",
        description="The built-in Y6 hexacopter: a PX4-like vehicle speaking MAVLink 2 over UDP on PX4 SITL's ports.",
    )
    parser.add_argument(
        "--speed",
        type=_speed,
        default=1.0,
        metavar="1|N|max",
        help="vehicle seconds per wall second; 'max' = lockstep with the client (contracts §3); default 1",
    )
    parser.add_argument("--seed", type=int, default=1, help="seed of every random process; default 1")
    parser.add_argument(
        "--instance",
        type=_instance,
        default=0,
        metavar="N",
        help="PX4 SITL instance (-i N): shifts the ports by N, MAV_SYS_ID = N + 1; default 0",
    )
    parser.add_argument("--wind-mps", type=float, default=0.0, metavar="V", help="mean wind speed in m/s; default 0")
    parser.add_argument(
        "--wind-from-deg",
        type=float,
        default=0.0,
        metavar="D",
        help="direction the mean wind blows from, degrees clockwise from north; default 0",
    )
    parser.add_argument(
        "--turbulence",
        choices=("none", "light", "moderate", "severe"),
        default="none",
        help="Dryden turbulence intensity (MIL-F-8785C); default none",
    )
    parser.add_argument(
        "--mass-kg",
        type=_mass_kg,
        default=None,
        metavar="M",
        help="real vehicle mass in kg (parameters keep the nominal 2.206 kg); default nominal",
    )
    parser.add_argument(
        "--offboard-port",
        type=_port,
        default=None,
        metavar="P",
        help="UDP port the offboard link sends to (the client listens there); default 14540 + N",
    )
    parser.add_argument(
        "--offboard-local-port",
        type=_port,
        default=None,
        metavar="P",
        help="UDP port the offboard link binds (0: the OS chooses); default 14580 + N",
    )
    parser.add_argument(
        "--gcs-port",
        type=_port,
        default=None,
        metavar="P",
        help="UDP port the ground-station link sends to; default 14550",
    )
    parser.add_argument(
        "--gcs-local-port",
        type=_port,
        default=None,
        metavar="P",
        help="UDP port the ground-station link binds (0: the OS chooses); default 18570 + N",
    )
    parser.add_argument(
        "--no-noise", action="store_true", help="analytic runs: no turbulence, GPS/IMU noise or estimator lag"
    )
    parser.add_argument(
        "--signing-key",
        type=Path,
        default=None,
        metavar="FILE",
        help="MAVLink 2 signing key file (32 bytes, 64 hex digits, or a passphrase "
        "hashed with SHA-256 as MAVProxy does): sign everything sent and drop "
        "what is not signed with it (HEARTBEAT excepted, as PX4)",
    )
    parser.add_argument(
        "--no-esc-telemetry",
        action="store_true",
        help="PWM ESCs: no ESC telemetry (no ESC_STATUS/ESC_INFO, nothing for PX4's failure detector)",
    )
    parser.add_argument(
        "--failure",
        action="append",
        default=[],
        type=_failure,
        metavar=OPTION_SYNTAX,
        help="an unannounced motor failure (repeatable): motor N (1-6) fails as kind stop (stops though "
        "commanded), prop (loses its propeller) or esc (its ESC dies, telemetry stops) S seconds of "
        "vehicle time after arming; nothing on MAVLink announces it, one line on stderr records it",
    )
    parser.add_argument(
        "--param",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="boot with PX4 parameter NAME set to VALUE (repeatable), as PX4 SITL's PX4_PARAM_NAME; "
        "e.g. MPC_THR_HOVER=0.3 makes the vehicle advertise a wrong hover thrust (the physics is unchanged)",
    )
    parser.add_argument(
        "--exit-with-parent",
        action="store_true",
        help="when the process that started the vehicle has gone, fly on until "
        "disarmed (the failsafe lands it), then exit 0",
    )
    parser.add_argument(
        "--version",
        action="store_true",
        help="print which core the vehicle runs (compiled, or its Python source and why) and exit",
    )
    parser.add_argument(
        "--log-file",
        type=Path,
        default=None,
        metavar="FILE",
        help="append standard error to FILE, beginning with what it held so far when it is a regular file",
    )
    parser.add_argument(
        "--args-on-stdin",
        action="store_true",
        help="load, then read the rest of the command line from standard input: one line, a JSON array "
        "of strings (end of input first: exit 0 at once)",
    )
    parser.add_argument(
        "--serve",
        action="store_true",
        help="with --args-on-stdin: after each run is stopped, print 'sim: ready' on stdout and read the "
        "next command line (end of input: exit 0); each run starts from the state a fresh process has",
    )
    return parser


def read_stdin_args(parser: argparse.ArgumentParser) -> list[str] | None:
    """``--args-on-stdin``: the rest of the command line, one JSON line on stdin (None: end of input,
    the client went on without the vehicle). A line that is not a JSON array of strings is a usage
    error (argparse's exit status 2)."""
    line = sys.stdin.readline()
    if not line:
        return None
    try:
        more = json.loads(line)
    except ValueError:
        more = None
    if not isinstance(more, list) or not all(isinstance(arg, str) for arg in more):
        parser.error(f"--args-on-stdin: expected one line with a JSON array of strings, got {line.strip()[:80]!r}")
    return more


def _log_file_in(args: list[str]) -> Path | None:
    """The ``--log-file`` among ``args``, read before the rest so that their errors reach that log."""
    only_log_file = argparse.ArgumentParser(add_help=False)
    only_log_file.add_argument("--log-file", type=Path, default=None)
    log_file: Path | None = only_log_file.parse_known_args(args)[0].log_file
    return log_file


def redirect_stderr(path: Path) -> None:
    """Send standard error (the process's fd 2) to ``path``, appended. What a regular-file stderr
    already holds (a vehicle started with ``--args-on-stdin`` writes its start-up warnings there
    before it knows its log) is copied there first.

    Raises OSError when ``path`` cannot be opened."""
    log_fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_APPEND, 0o644)
    sys.stderr.flush()
    try:
        if stat.S_ISREG(os.fstat(2).st_mode):
            offset = 0
            while chunk := os.pread(2, 1 << 16, offset):
                os.write(log_fd, chunk)
                offset += len(chunk)
    except OSError:
        pass  # not readable (opened write-only): nothing to carry over
    os.dup2(log_fd, 2)
    os.close(log_fd)


def link_configs(args: argparse.Namespace) -> tuple[LinkConfig, LinkConfig]:
    """The offboard and ground-station links of ``args``: PX4 SITL's ports for ``--instance``,
    each overridden by its port option."""

    def pick(override: int | None, default: int) -> int:
        return default if override is None else override

    offboard = UdpConfig(
        pick(args.offboard_local_port, OFFBOARD_LOCAL_PORT_BASE + args.instance),
        pick(args.offboard_port, min(OFFBOARD_REMOTE_PORT_BASE + args.instance, OFFBOARD_REMOTE_PORT_LAST)),
    )
    gcs = UdpConfig(
        pick(args.gcs_local_port, GCS_LOCAL_PORT_BASE + args.instance),
        pick(args.gcs_port, GCS_REMOTE_PORT),
    )
    return LinkConfig("offboard", offboard, streams.ONBOARD_RATES_HZ), LinkConfig("gcs", gcs, streams.GCS_RATES_HZ)


def _log_line(line: str) -> None:
    """A line of the vehicle's log: stderr (``--log-file``), at once."""
    print(line, file=sys.stderr, flush=True)


class _ParentWatch:
    """Notices that the starting process has gone: ``os.getppid()`` changes when it dies (the
    vehicle is re-parented to init or a subreaper)."""

    def __init__(self, parent_pid: int) -> None:
        self.parent_pid = parent_pid
        self.orphaned = False

    def done(self, vehicle: Vehicle) -> bool:
        """True once the parent has gone and the vehicle is disarmed: time to exit."""
        if not self.orphaned and os.getppid() != self.parent_pid:
            self.orphaned = True
            print(
                "sim: the process that started the vehicle has gone; flying on until disarmed",
                file=sys.stderr,
                flush=True,
            )
        return self.orphaned and not vehicle.telemetry().armed


class _StopFlag:
    """Set by SIGINT/SIGTERM; the loop notices within ``endpoint.MAX_WAIT_S``."""

    def __init__(self) -> None:
        self.stop = False

    def __call__(self, signum: int, frame: object) -> None:
        self.stop = True


def boot_params(assignments: Sequence[str]) -> dict[str, float]:
    """The ``--param NAME=VALUE`` assignments as {NAME: value}, each checked by the parameter
    store (``check_boot_value``); the last of a repeated name wins.

    Raises ValueError with one line naming the bad assignment.
    """
    values: dict[str, float] = {}
    for assignment in assignments:
        name, sep, text = assignment.partition("=")
        if not sep or not name:
            raise ValueError(f"--param {assignment}: expected NAME=VALUE")
        try:
            values[name] = check_boot_value(name, text)
        except ValueError as exc:
            raise ValueError(f"--param {assignment}: {exc}") from None
    return values


def core_text() -> str:
    """Which core the vehicle runs, in words: ``compiled`` or ``source (<why>)``."""
    return "compiled" if not sim.SOURCE_REASON else f"source ({sim.SOURCE_REASON})"


def main(argv: Sequence[str] | None = None) -> int:
    """Run the vehicle until SIGINT/SIGTERM; returns the exit status (0; 2 for bad input)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.version:
        print(f"sim: core {core_text()}")
        return 0
    if not args.args_on_stdin:
        return run(parser, args, [], _StopFlag())
    if not args.serve:
        stdin_args = read_stdin_args(parser)
        return 0 if stdin_args is None else run(parser, args, stdin_args, _StopFlag())
    return serve(parser, argv)


def serve(parser: argparse.ArgumentParser, argv: Sequence[str] | None) -> int:
    """``--serve``: one run per command line on stdin, each from a namespace parsed afresh, until end
    of input (0) or a run that fails (its status). Between runs standard error is /dev/null, so that
    a run's log (``--log-file``) holds only its own lines."""
    devnull = os.open(os.devnull, os.O_WRONLY)
    while True:
        # The stop flag is set before the command line is read: a signal for this run may come as
        # soon as the client has written it. The client signals each run once and waits for "ready".
        stop = _StopFlag()
        stdin_args = read_stdin_args(parser)
        if stdin_args is None:
            return 0
        status = run(parser, parser.parse_args(argv), stdin_args, stop)
        if status != 0:
            return status
        os.dup2(devnull, 2)
        print("sim: ready", flush=True)


def run(parser: argparse.ArgumentParser, args: argparse.Namespace, more: list[str], stop: _StopFlag) -> int:
    """One run of the vehicle on ``args`` and the ``more`` arguments read from stdin, until ``stop``."""
    log_file = _log_file_in(more) or args.log_file
    if log_file is not None:
        try:
            redirect_stderr(log_file)
        except OSError as exc:
            print(f"sim: --log-file {log_file}: {exc.strerror}", file=sys.stderr)
            return 2
    if more:
        args = parser.parse_args(more, namespace=args)  # after the redirection: its errors reach the log
    try:
        params = boot_params(args.param)
        signing_key = None if args.signing_key is None else load_key(args.signing_key)
    except (ValueError, SigningKeyError) as exc:
        print(f"sim: {exc}", file=sys.stderr)
        return 2
    parent_watch = _ParentWatch(os.getppid()) if args.exit_with_parent else None
    signal.signal(signal.SIGINT, stop)
    signal.signal(signal.SIGTERM, stop)
    vehicle = Vehicle(
        VehicleConfig(
            seed=args.seed,
            mass_kg=args.mass_kg,
            wind_speed_mps=args.wind_mps,
            wind_from_deg=args.wind_from_deg,
            turbulence=args.turbulence,
            noise=not args.no_noise,
            params=params,
            esc_telemetry=not args.no_esc_telemetry,
            failures=tuple(args.failure),
        )
    )
    # PX4 SITL: MAV_SYS_ID = instance + 1, unless a boot parameter says otherwise.
    sysid = int(params.get("MAV_SYS_ID", args.instance + 1))
    vehicle.params.set("MAV_SYS_ID", sysid)
    offboard, gcs = link_configs(args)
    clock = Clock(ClockConfig(speed=args.speed, step_s=vehicle.PHYSICS_DT_S), time.monotonic())
    try:
        endpoint = Endpoint(vehicle, (offboard, gcs), clock, sysid, signing_key, log=_log_line)
    except OSError as exc:
        print(f"sim: cannot bind: {exc}", file=sys.stderr)
        return 1
    speed_text = "max" if args.speed is None else f"{args.speed:g}"
    links = ", ".join(f"{link.name} {link.transport.describe()}" for link in endpoint.links)
    print(f"sim: listening {links}, sysid {sysid}, speed {speed_text}, core {core_text()}", flush=True)
    # Everything built so far lives as long as the run: keep it out of the cyclic collector,
    # and collect the young generation less often (the loop makes no cycles, only short-lived
    # tuples and messages that reference counting frees).
    gc.freeze()
    gc.set_threshold(*GC_THRESHOLDS)
    wall_start_s = time.monotonic()
    endpoint.publish()  # the t = 0 state
    try:
        endpoint.run(lambda: stop.stop or (parent_watch is not None and parent_watch.done(vehicle)))
    finally:
        endpoint.close()
    _print_stopped(vehicle, endpoint, clock, time.monotonic() - wall_start_s)
    return 0


def _print_stopped(vehicle: Vehicle, endpoint: Endpoint, clock: Clock, wall_s: float) -> None:
    """The run's last line on stderr: vehicle and wall time, speed, CPU and the endpoint's counters."""
    vehicle_s = vehicle.time_us / 1e6
    if endpoint.last_handler_error is not None:
        print(f"sim: last handler error: {endpoint.last_handler_error}", file=sys.stderr, flush=True)
    print(
        f"sim: stopped at vehicle t={vehicle_s:.3f} s after {wall_s:.3f} s wall "
        f"({vehicle_s / wall_s if wall_s > 0 else 0.0:.1f}x, {time.process_time():.3f} s cpu), "
        f"lockstep fallbacks {clock.fallbacks}, "
        f"re-engagements {clock.reengagements}; "
        f"{endpoint.counters.summary()}",
        file=sys.stderr,
        flush=True,
    )


if __name__ == "__main__":
    sys.exit(main())
