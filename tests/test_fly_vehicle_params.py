"""Boot parameters of the built-in vehicle from the client's side: ``annpd sim --param`` and a
vehicle that refuses its parameters at start (``annpd_cli/flight/builtin_vehicle.py``)."""

from __future__ import annotations

import pytest
from support_cli import annpd
from support_ports import free_udp_ports

from annpd_cli.flight.builtin_vehicle import BuiltinVehicle, VehicleStartError


def test_annpd_sim_passes_boot_parameters_to_the_vehicle_which_checks_them():
    done = annpd("sim", "--param", "MPC_THR_HOVRE=0.3", netns=False, timeout_s=60)
    assert done.returncode == 2 and done.stderr == "sim: --param MPC_THR_HOVRE=0.3: unknown parameter MPC_THR_HOVRE\n"


def test_a_vehicle_that_refuses_its_parameters_says_why_in_the_start_error(tmp_path):
    (client_port,) = free_udp_ports(1)
    log_path = tmp_path / "vehicle.log"
    vehicle = BuiltinVehicle(None, client_port, "max", ["--param", "MPC_THR_HOVER=2"], log_path=log_path)
    vehicle.spawn()
    with pytest.raises(VehicleStartError) as error:
        vehicle.wait_until_listening()
    message = str(error.value)
    assert "\n" not in message
    assert message == (
        "the built-in vehicle exited with status 2 at start: "
        "sim: --param MPC_THR_HOVER=2: outside PX4's range 0.1 .. 0.8 for MPC_THR_HOVER "
        f"(see {log_path})"
    )
