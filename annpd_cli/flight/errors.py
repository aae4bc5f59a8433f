"""What ends a flight before its end, importable without the flight's modules (the command line catches them)."""

from __future__ import annotations


class FlightAborted(RuntimeError):
    """The flight could not start or had to stop; the message is one line."""


class VehicleMismatch(FlightAborted):
    """The mission cannot fly on this vehicle as written (``file:line: field: message``): a motor
    event beyond its motors, a declared parameter it does not have; found at connect, before
    anything was armed."""


class FlightInterrupted(FlightAborted):
    """Ctrl-C: the vehicle was told to land (or hold) and streaming stopped."""
