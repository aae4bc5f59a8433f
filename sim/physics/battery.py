"""A simple LiPo battery for BATTERY_STATUS: capacity counting, open-circuit curve, internal resistance."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class BatteryParams:
    """A 4S 5000 mAh pack sized for a 2.2 kg hexacopter (hover ≈ 15 A, ≈ 20 min)."""

    cells: int = 4
    capacity_ah: float = 5.0
    cell_full_v: float = 4.2  # open-circuit voltage per cell at 100 %
    cell_empty_v: float = 3.5  # ... at 0 %
    internal_resistance_ohm: float = 0.015  # whole pack
    current_full_a: float = 60.0  # current with all six motors at full command
    current_idle_a: float = 0.5  # avionics


class Battery:
    """Inputs: ``update(motor_commands, dt_s)``; outputs ``voltage_v``, ``current_a``, ``remaining``."""

    def __init__(self, params: BatteryParams) -> None:
        self.params = params
        self.remaining = 1.0  # state of charge 0..1
        self.current_a = params.current_idle_a
        self.voltage_v = params.cells * params.cell_full_v

    def update(self, motor_commands: list[float], dt_s: float) -> None:
        """Draw the current of the given commands for dt_s seconds."""
        p = self.params
        # Electrical power of a rotor grows as thrust^1.5 (momentum theory), thrust ∝ command.
        load = sum(max(0.0, c) ** 1.5 for c in motor_commands) / len(motor_commands)
        self.current_a = p.current_idle_a + p.current_full_a * load
        self.remaining = max(0.0, self.remaining - self.current_a * dt_s / (3600.0 * p.capacity_ah))
        cell_v = p.cell_empty_v + (p.cell_full_v - p.cell_empty_v) * self.remaining
        self.voltage_v = p.cells * cell_v - self.current_a * p.internal_resistance_ohm
