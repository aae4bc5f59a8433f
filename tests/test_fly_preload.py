"""The built-in vehicle started before annpd knows its command line (``annpd_cli/entry.py``,
``preload`` in ``annpd_cli/flight/builtin_vehicle.py``; ``python -m sim --args-on-stdin``)."""

from __future__ import annotations

import pytest
from support_ports import free_udp_ports

from annpd_cli.entry import flies_builtin_vehicle
from annpd_cli.flight import builtin_vehicle
from annpd_cli.flight.builtin_vehicle import BuiltinVehicle, PreloadedVehicle, VehicleStartError, preload


@pytest.fixture(autouse=True)
def _no_preloaded_vehicle_left():
    yield
    builtin_vehicle._discard_preloaded()


@pytest.mark.parametrize(
    ("args", "flies"),
    [
        (["fly", "missions/paper.toml"], True),
        (["fly", "missions/paper.toml", "--speed", "max", "--quiet"], True),
        (["fly", "missions/paper.toml", "--connect", "udpin://0.0.0.0:14540"], False),
        (["fly", "missions/paper.toml", "--connect=udpin://0.0.0.0:14540"], False),
        (["fly", "--help"], False),
        (["compare", "missions/paper.toml"], False),
        (["sim"], False),
        ([], False),
    ],
)
def test_the_entry_point_preloads_the_vehicle_only_for_a_flight_on_it(args, flies):
    assert flies_builtin_vehicle(args) is flies


def test_spawn_hands_the_preloaded_process_its_command_line(tmp_path):
    (client_port,) = free_udp_ports(1)
    log_path = tmp_path / "vehicle.log"
    preload()
    vehicle = BuiltinVehicle(None, client_port, "max", ["--seed", "2"], log_path=log_path)
    vehicle.spawn()
    try:
        assert vehicle.process is not None and "--args-on-stdin" in vehicle.process.args
        endpoints = vehicle.wait_until_listening()
        assert endpoints.sysid == 1 and endpoints.offboard_port == client_port
    finally:
        assert vehicle.stop() == 0
    assert log_path.read_text().splitlines()[-1].startswith("sim: stopped at vehicle t=")


def test_a_preloaded_vehicle_that_refuses_its_parameters_says_why_in_the_start_error(tmp_path):
    (client_port,) = free_udp_ports(1)
    log_path = tmp_path / "vehicle.log"
    preload()
    vehicle = BuiltinVehicle(None, client_port, "max", ["--param", "MPC_THR_HOVER=2"], log_path=log_path)
    vehicle.spawn()
    with pytest.raises(VehicleStartError) as error:
        vehicle.wait_until_listening()
    assert str(error.value) == (
        "the built-in vehicle exited with status 2 at start: "
        "sim: --param MPC_THR_HOVER=2: outside PX4's range 0.1 .. 0.8 for MPC_THR_HOVER "
        f"(see {log_path})"
    )


def test_a_preloaded_process_that_has_died_is_replaced_by_a_fresh_start(tmp_path):
    (client_port,) = free_udp_ports(1)
    preload()
    preloaded = builtin_vehicle._preloaded
    assert preloaded is not None
    preloaded.process.kill()
    preloaded.process.wait()
    vehicle = BuiltinVehicle(None, client_port, "max", ["--seed", "2"], log_path=tmp_path / "vehicle.log")
    vehicle.spawn()
    try:
        assert vehicle.process is not None and "--args-on-stdin" not in vehicle.process.args
        assert vehicle.wait_until_listening().offboard_port == client_port
    finally:
        assert vehicle.stop() == 0


def test_an_unused_preloaded_vehicle_exits_by_itself():
    preloaded = PreloadedVehicle()
    preloaded.discard()
    assert preloaded.process.wait(60.0) == 0
