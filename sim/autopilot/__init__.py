"""PX4-like autopilot of the built-in vehicle: commander, position/attitude/rate control, allocation.

Pure and deterministic: no I/O, no clocks; the vehicle facade feeds it time and state.
"""
