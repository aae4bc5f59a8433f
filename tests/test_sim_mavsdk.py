"""MAVSDK (the native 4.x package, nothing of ours on the client side) flies ``python -m sim``.

The flow a MAVSDK user follows: connect on the offboard port, health, read MPC_THR_HOVER, arm,
attitude offboard climb and hold, stop motor 1 and see its output read zero, land and disarm.
Real time (``--speed 1``); about 20 s.
"""

from __future__ import annotations

import asyncio
import time

from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
from mavsdk.asyncio.plugins.action import ActionAsync
from mavsdk.asyncio.plugins.failure import FailureAsync, FailureType, FailureUnit
from mavsdk.asyncio.plugins.offboard import Attitude, OffboardAsync
from mavsdk.asyncio.plugins.param import ParamAsync
from mavsdk.asyncio.plugins.telemetry import LandedState, TelemetryAsync
from support_vehicle import start_vehicle

FLIGHT_TIMEOUT_S = 40.0
CLIMB_THRUST_MARGIN = 0.1  # above hover: climbs at about 0.1/hover·g ≈ 2 m/s²


async def eventually(predicate, timeout_s: float, period_s: float = 0.05):
    """Await ``predicate()`` until it returns a truthy value; that value, or None on timeout."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        value = await predicate()
        if value:
            return value
        await asyncio.sleep(period_s)
    return None


async def fly(port: int) -> dict:
    report: dict = {}
    config = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
    async with Mavsdk(config) as mavsdk:
        await mavsdk.add_any_connection(f"udpin://127.0.0.1:{port}")
        system = await mavsdk.first_autopilot(timeout_s=10.0)
        assert system is not None, "no autopilot discovered"
        report["connected"] = await system.is_connected()
        telemetry, action = TelemetryAsync(system), ActionAsync(system)
        offboard, param, failure = OffboardAsync(system), ParamAsync(system), FailureAsync(system)
        try:
            report["health_all_ok"] = bool(await eventually(telemetry.health_all_ok, 10.0))
            hover = await param.get_param_float("MPC_THR_HOVER")
            report["hover"] = hover
            await action.arm()
            report["armed"] = bool(await eventually(telemetry.armed, 2.0))

            await offboard.set_attitude(Attitude(0.0, 0.0, 0.0, hover + CLIMB_THRUST_MARGIN))
            await offboard.start()

            async def above_2m():
                return (await telemetry.position_velocity_ned()).position.down_m < -2.0

            report["climbed"] = bool(await eventually(above_2m, 8.0))
            await offboard.set_attitude(Attitude(0.0, 0.0, 0.0, hover))
            await asyncio.sleep(1.0)
            pv = await telemetry.position_velocity_ned()
            report["hold_down_m"], report["hold_vz_mps"] = pv.position.down_m, pv.velocity.down_m_s
            report["in_air_hold"] = await telemetry.in_air()

            await telemetry.set_rate_actuator_output_status(20.0)
            await failure.inject(FailureUnit.SYSTEM_MOTOR, FailureType.OFF, 1)
            report["injected"] = True

            async def rotor1_zero():
                status = await telemetry.actuator_output_status()
                return status.actuator[:6] if len(status.actuator) >= 6 and status.actuator[0] == 0.0 else None

            report["outputs_after_failure"] = await eventually(rotor1_zero, 3.0)

            await action.land()

            async def landed_and_disarmed():
                return await telemetry.landed_state() == LandedState.ON_GROUND and not await telemetry.armed()

            report["landed_disarmed"] = bool(await eventually(landed_and_disarmed, 20.0, 0.1))
        finally:
            for plugin in (telemetry, action, offboard, param, failure):
                plugin.destroy()
    return report


def test_mavsdk_flies_the_vehicle():
    with start_vehicle("--seed", "2", speed="1") as vehicle:
        report = asyncio.run(asyncio.wait_for(fly(vehicle.offboard_port), FLIGHT_TIMEOUT_S))
    print(report)
    assert report["connected"] and report["health_all_ok"] and report["armed"]
    assert 0.1 < report["hover"] < 0.8
    assert report["climbed"]
    assert report["in_air_hold"] and report["hold_down_m"] < -2.0
    assert report["injected"]
    outputs = report["outputs_after_failure"]
    assert outputs is not None and outputs[0] == 0.0 and all(u > 0.0 for u in outputs[1:])
    assert report["landed_disarmed"]
    assert vehicle.returncode == 0
