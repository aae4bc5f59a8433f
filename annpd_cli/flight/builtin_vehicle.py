"""Start and stop the built-in vehicle (``python -m sim``) as a child process: the embedded default.

``annpd_cli`` never imports ``sim``; it only runs it, the way a user runs PX4 SITL. The vehicle
announces its ports on one stdout line (docs/contracts.md §2), which is read here.

Its start-up (Python, numpy, pymavlink: about 0.25 s) can run before its command line is known:
:func:`preload` starts ``python -m sim --args-on-stdin`` and the next :meth:`BuiltinVehicle.spawn`
in this process hands that process its command line instead of starting a new one. The ``annpd``
entry point preloads when the command flies the built-in vehicle, so that the vehicle loads while
annpd loads and reads the mission.

A process that flies many flights (a study's warm worker) calls :func:`keep_vehicles_warm`: its
vehicle is then ``python -m sim --args-on-stdin --serve``, and :meth:`BuiltinVehicle.stop` hands
it back for the next flight once it says ``sim: ready`` (a vehicle that does not is killed, and the
next flight starts a new one). Each flight still has its own command line, ports and log.
"""

from __future__ import annotations

import atexit
import errno
import json
import os
import re
import signal
import socket
import subprocess
import sys
import tempfile
import time
from contextlib import nullcontext, suppress
from dataclasses import dataclass
from pathlib import Path
from typing import IO

from annpd_cli.flight.processes import LineReader, stop_process

# PX4 SITL's ports for instance N (ROMFS/px4fmu_common/init.d-posix/px4-rc.mavlink); instances
# above 9 would collide with the ground-station port 14550, as in PX4, so we stop at 9.
OFFBOARD_REMOTE_BASE = 14540
OFFBOARD_LOCAL_BASE = 14580
GCS_LOCAL_BASE = 18570
MAX_INSTANCE = 9

SERVED_EXIT_S = 5.0  # from end of input to SIGKILL for a served vehicle let go (idle, it exits at once)
SIM_COMMAND = [sys.executable, "-m", "sim"]  # the built-in vehicle's program; its arguments follow

_LISTENING = re.compile(
    r"offboard udp [\d.]+:(?P<off_local>\d+) -> [\d.]+:(?P<off_remote>\d+), "
    r"gcs udp [\d.]+:(?P<gcs_local>\d+) -> [\d.]+:(?P<gcs_remote>\d+), sysid (?P<sysid>\d+), "
    r"speed \S+, core (?P<core>.+)$"
)


class VehicleStartError(RuntimeError):
    """The built-in vehicle could not be started; the message is one line."""


@dataclass(frozen=True, slots=True)
class VehicleEndpoints:
    """Where a running built-in vehicle talks: the client listens on ``offboard_port``."""

    instance: int | None
    offboard_port: int
    offboard_local_port: int
    gcs_port: int
    gcs_local_port: int
    sysid: int
    core: str  #: which core it runs: "compiled" or "source (<why>)"


def _udp_port_free(port: int) -> bool:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        try:
            s.bind(("127.0.0.1", port))
        except OSError as exc:
            if exc.errno == errno.EADDRINUSE:
                return False
            raise
    return True


def vehicle_ports_free(instance: int) -> bool:
    """True when the two UDP ports the vehicle of instance N binds (14580+N, 18570+N) are free."""
    return _udp_port_free(OFFBOARD_LOCAL_BASE + instance) and _udp_port_free(GCS_LOCAL_BASE + instance)


def candidate_instances(requested: int | None) -> list[int | None]:
    """The instances to try, in order: exactly ``requested``, or 0-9 then ``None`` (OS-chosen ports).

    Raises:
        VehicleStartError: ``requested`` is outside 0-9.
    """
    if requested is None:
        return [*range(MAX_INSTANCE + 1), None]
    if not 0 <= requested <= MAX_INSTANCE:
        raise VehicleStartError(f"--instance {requested} is outside 0-{MAX_INSTANCE}")
    return [requested]


def _vehicle_environment() -> dict[str, str]:
    """The vehicle's environment: ours, with its "listening" line unbuffered."""
    return dict(os.environ, PYTHONUNBUFFERED="1")


class PreloadedVehicle:
    """A ``python -m sim --args-on-stdin`` process: it loads its modules, then waits for its command
    line on stdin. Its stderr goes to an unlinked temporary file until then; the vehicle copies that
    into its log (``--log-file``) once it has its command line. With ``serve`` it is started with
    ``--serve`` and keeps its stdin open: it flies one command line after another."""

    def __init__(self, serve: bool = False) -> None:
        self.serve = serve
        self.stdout = LineReader()  # the lines it prints: "listening" per run, "ready" after each with serve
        # Held until launch(); closed there or in discard() (not a with-block: it outlives __init__).
        self._stderr: IO[bytes] | None = tempfile.TemporaryFile()  # noqa: SIM115
        # Its own process group, as in BuiltinVehicle.spawn: a Ctrl-C reaches annpd, which lands first.
        self.process: subprocess.Popen[bytes] = subprocess.Popen(
            [*SIM_COMMAND, "--args-on-stdin", *(["--serve"] if serve else [])],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=self._stderr,
            env=_vehicle_environment(),
            start_new_session=True,
        )

    def launch(self, args: list[str]) -> subprocess.Popen[bytes] | None:
        """Hand the process its command line (``python -m sim`` arguments); returns it, or None when it
        has already ended (a broken install: a fresh start then reports why)."""
        stdin = self.process.stdin
        assert stdin is not None  # stdin=PIPE
        try:
            stdin.write(json.dumps(args).encode() + b"\n")
            if self.serve:
                stdin.flush()
            else:
                stdin.close()
        except OSError:  # BrokenPipeError: it exited while loading
            self.discard()
            return None
        self._close_stderr()
        return self.process

    def discard(self) -> None:
        """Unused: end of input makes it exit 0 as soon as it has loaded (nobody waits for that). A
        served one is waited for (killed after ``SERVED_EXIT_S``): it may have flown, and a warm
        worker leaves no vehicle behind."""
        if self.process.stdin is not None and not self.process.stdin.closed:
            with suppress(OSError):
                self.process.stdin.close()
        self._close_stderr()
        if self.serve:
            try:
                self.process.wait(SERVED_EXIT_S)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()

    def _close_stderr(self) -> None:
        if self._stderr is not None:
            self._stderr.close()  # the vehicle keeps its own descriptor
            self._stderr = None


_preloaded: PreloadedVehicle | None = None
_keep_warm = False


def preload() -> None:
    """Start a vehicle process now for the next :meth:`BuiltinVehicle.spawn` in this process to take;
    one that nothing takes exits when this process does."""
    global _preloaded
    if _preloaded is None:
        _preloaded = PreloadedVehicle(serve=_keep_warm)
        atexit.register(_discard_preloaded)


def keep_vehicles_warm() -> None:
    """From now on each vehicle this process starts serves the next flight too (``--serve``), and
    one is loading already: for a process that flies many flights, one after another."""
    global _keep_warm
    _keep_warm = True
    _discard_preloaded()  # one started without --serve
    preload()


def _hand_back(preloaded: PreloadedVehicle) -> None:
    """A served vehicle that said ``sim: ready``: the next spawn in this process takes it."""
    global _preloaded
    if _preloaded is None:
        _preloaded = preloaded
    else:
        preloaded.discard()


def _take_preloaded() -> PreloadedVehicle | None:
    global _preloaded
    preloaded, _preloaded = _preloaded, None
    return preloaded


def _discard_preloaded() -> None:
    preloaded = _take_preloaded()
    if preloaded is not None:
        preloaded.discard()


class BuiltinVehicle:
    """The built-in vehicle as a child process: ``start()``, then ``stop()`` whatever happened.

    Args:
        instance: PX4-SITL-style instance number (ports shift by N), or ``None`` for OS-chosen local
            ports (sysid 1), used when instances 0-9 are all taken.
        client_port: the UDP port the client already listens on; the vehicle's offboard link sends there.
        speed: "1", "N" or "max" (lockstep).
        vehicle_args: extra ``python -m sim`` arguments (seed, wind, mass) from the mission.
        log_path: where the vehicle's stderr goes.
    """

    START_TIMEOUT_S = 20.0

    def __init__(
        self, instance: int | None, client_port: int, speed: str, vehicle_args: list[str], log_path: Path | None = None
    ) -> None:
        self.instance = instance
        placement = (
            ["--instance", str(instance)]
            if instance is not None
            else ["--offboard-local-port", "0", "--gcs-local-port", "0"]
        )
        # --exit-with-parent: if annpd dies (kill -9), the vehicle's own failsafe lands it and then it exits.
        self.sim_args = [
            *placement,
            "--offboard-port",
            str(client_port),
            "--speed",
            speed,
            "--exit-with-parent",
            *vehicle_args,
        ]
        self.log_path = log_path
        self.process: subprocess.Popen[bytes] | None = None
        self._deadline_s = 0.0  # wall clock (monotonic) by which the spawned vehicle must be listening
        self._stdout = LineReader()
        self._served: PreloadedVehicle | None = None  # a --serve vehicle flying this flight, handed back at stop
        self._terminated = False  # a served vehicle gets one SIGTERM per flight (a second would stop the next)

    def spawn(self) -> None:
        """Start the process (or hand a preloaded one its command line, see :func:`preload`);
        :meth:`wait_until_listening` then waits for it to be ready, so that the caller can get on with
        its own start-up meanwhile (the vehicle's takes a few tenths of a second: Python, numpy,
        pymavlink)."""
        self._deadline_s = time.monotonic() + self.START_TIMEOUT_S
        preloaded = _take_preloaded()
        if preloaded is None and _keep_warm:
            preloaded = PreloadedVehicle(serve=True)
        if preloaded is not None:
            log_args = ["--log-file", os.path.abspath(self.log_path)] if self.log_path else []
            self.process = preloaded.launch(self.sim_args + log_args)
            if self.process is not None:
                self._stdout = preloaded.stdout
                self._served = preloaded if preloaded.serve else None
                return
        # The child keeps its own copy of the log file's descriptor; ours closes once it has started.
        with open(self.log_path, "wb") if self.log_path else nullcontext(subprocess.DEVNULL) as stderr:
            # Its own process group: a Ctrl-C in the terminal reaches annpd, which lands and then stops it.
            self.process = subprocess.Popen(
                [*SIM_COMMAND, *self.sim_args],
                stdout=subprocess.PIPE,
                stderr=stderr,
                stdin=subprocess.DEVNULL,
                env=_vehicle_environment(),
                start_new_session=True,
            )

    def wait_until_listening(self) -> VehicleEndpoints:
        """Wait for the spawned vehicle's "listening" line (within START_TIMEOUT_S of :meth:`spawn`).

        Raises:
            VehicleStartError: it exited or said nothing within the start timeout.
        """
        process = self.process
        assert process is not None, "spawn() first"
        line = self._stdout.read_line(process, self._deadline_s)
        if line is None and process.poll() is None and time.monotonic() >= self._deadline_s:
            self.stop()
            raise VehicleStartError(f"the built-in vehicle did not start within {self.START_TIMEOUT_S:g} s")
        if line is None:
            said = self._last_log_line()
            raise VehicleStartError(
                f"the built-in vehicle exited with status {process.wait()} at start"
                + (f": {said}" if said else "")
                + (f" (see {self.log_path})" if self.log_path else "")
            )
        first_line = line.decode(errors="replace")
        match = _LISTENING.search(first_line)
        if match is None:
            self.stop()
            raise VehicleStartError(f"unexpected first line from the built-in vehicle: {first_line.strip()!r}")
        return VehicleEndpoints(
            instance=self.instance,
            offboard_port=int(match["off_remote"]),
            offboard_local_port=int(match["off_local"]),
            gcs_port=int(match["gcs_remote"]),
            gcs_local_port=int(match["gcs_local"]),
            sysid=int(match["sysid"]),
            core=match["core"],
        )

    def _last_log_line(self) -> str | None:
        """The last line the vehicle wrote to its log (its stderr: the reason it gave), if any."""
        if self.log_path is None:
            return None
        try:
            lines = self.log_path.read_text(encoding="utf-8", errors="replace").strip().splitlines()
        except OSError:
            return None
        return lines[-1].strip() if lines else None

    def terminate(self) -> None:
        """SIGTERM without waiting: the vehicle stops cleanly while the caller gets on (``stop`` then
        waits for it)."""
        if self.process is not None and self.process.poll() is None and not self._terminated:
            self.process.send_signal(signal.SIGTERM)
            self._terminated = self._served is not None

    def stop(self, timeout_s: float = 5.0) -> int | None:
        """SIGTERM, then SIGKILL after ``timeout_s``; returns the exit status (None if never spawned).
        A served vehicle (:func:`keep_vehicles_warm`) that says ``sim: ready`` within ``timeout_s``
        instead goes back for the next flight, still running: 0."""
        if self.process is None:
            return None
        served, self._served = self._served, None
        if served is not None:
            self.terminate()
            deadline_s = time.monotonic() + timeout_s
            while (line := self._stdout.read_line(self.process, deadline_s)) is not None:
                if line == b"sim: ready":
                    _hand_back(served)
                    return 0
            served.discard()
        return stop_process(self.process, signal.SIGTERM, timeout_s)
