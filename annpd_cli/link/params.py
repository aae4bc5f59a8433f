"""The parameter protocol: PARAM_REQUEST_READ, PARAM_SET, and the PARAM_VALUE / PARAM_ERROR answers.

PX4 carries an integer parameter bytewise in PARAM_VALUE's float field (its int bits, not its
value as a float) and expects PARAM_SET the same way, with the type it reported: a PARAM_SET of
another type is refused. A PX4 that has no such parameter answers a read with PARAM_ERROR (older
ones say nothing).
"""

from __future__ import annotations

import struct
import time
from collections.abc import Iterable

from pymavlink.dialects.v20 import common as mavlink

from .connection import Connection
from .errors import LinkTimeout
from .setpoints import Outbox

PARAM_RETRY_S = 0.5

_UNSIGNED_MASKS: dict[int, int] = {mavlink.MAV_PARAM_TYPE_UINT8: 0xFF, mavlink.MAV_PARAM_TYPE_UINT16: 0xFFFF}


def encode_param_value(value: float, param_type: int) -> float:
    """The float PARAM_SET carries for ``value`` of a parameter of ``param_type`` (as PARAM_VALUE
    reported it): an integer type bytewise, as PX4 expects (its type must match, or it refuses)."""
    if param_type in (mavlink.MAV_PARAM_TYPE_REAL32, mavlink.MAV_PARAM_TYPE_REAL64):
        return float(value)
    packed: float = struct.unpack("<f", struct.pack("<i", round(value)))[0]
    return packed


def decode_param_value(msg: mavlink.MAVLink_param_value_message) -> float | int:
    """A PARAM_VALUE's value, decoding PX4's bytewise integer encoding (int bits in the float field)."""
    if msg.param_type in (mavlink.MAV_PARAM_TYPE_REAL32, mavlink.MAV_PARAM_TYPE_REAL64):
        return float(msg.param_value)
    raw = struct.pack("<f", msg.param_value)
    if msg.param_type in (mavlink.MAV_PARAM_TYPE_UINT8, mavlink.MAV_PARAM_TYPE_UINT16, mavlink.MAV_PARAM_TYPE_UINT32):
        mask = _UNSIGNED_MASKS.get(msg.param_type, 0xFFFFFFFF)
        return int(struct.unpack("<I", raw)[0]) & mask
    value = int(struct.unpack("<i", raw)[0])
    if msg.param_type == mavlink.MAV_PARAM_TYPE_INT8:
        return (value & 0xFF) - 256 if value & 0x80 else value & 0xFF
    if msg.param_type == mavlink.MAV_PARAM_TYPE_INT16:
        return (value & 0xFFFF) - 65536 if value & 0x8000 else value & 0xFFFF
    return value


class Params:
    """The vehicle's parameters on ``connection``: ``values`` (every PARAM_VALUE heard, decoded),
    ``types`` (each one's MAV_PARAM_TYPE) and ``errors`` (the MAV_PARAM_ERROR of each PARAM_ERROR
    heard, by name); ``before_next_setpoint`` writes go out through ``outbox``."""

    def __init__(self, connection: Connection, outbox: Outbox) -> None:
        self.values: dict[str, float | int] = {}
        self.types: dict[str, int] = {}
        self.errors: dict[str, int] = {}
        self._connection = connection
        self._outbox = outbox
        connection.subscribe("PARAM_VALUE", self._on_value)
        connection.subscribe("PARAM_ERROR", self._on_error)

    def _on_value(self, msg: mavlink.MAVLink_param_value_message) -> None:
        self.values[msg.param_id] = decode_param_value(msg)
        self.types[msg.param_id] = msg.param_type

    def _on_error(self, msg: mavlink.MAVLink_param_error_message) -> None:
        if msg.target_system in (0, self._connection.mav.srcSystem) and msg.param_id:
            self.errors[msg.param_id] = msg.error

    def request(self, name: str) -> None:
        """Ask for one parameter by name (PARAM_REQUEST_READ); its value lands in ``values``
        (or, on a PX4 that has no such parameter, a PARAM_ERROR in ``errors``)."""
        self.values.pop(name, None)
        self.errors.pop(name, None)
        self._send_request(name)

    def _send_request(self, name: str) -> None:
        c = self._connection
        c.mav.param_request_read_send(c.target_system, c.target_component, name.encode(), -1)

    def read(self, names: Iterable[str], timeout_s: float = 3.0) -> dict[str, float | int]:
        """Read parameters by name, waiting (each requested, the missing ones again every 0.5 s);
        returns those that came within ``timeout_s``. A name the vehicle answers with PARAM_ERROR
        (it has no such parameter) is left out at once: see ``errors``."""
        wanted = list(dict.fromkeys(names))
        for name in wanted:
            self.request(name)
        deadline = time.monotonic() + timeout_s

        def missing() -> list[str]:
            return [n for n in wanted if n not in self.values and n not in self.errors]

        while missing():
            remaining = deadline - time.monotonic()
            if remaining <= 0.0:
                break
            try:
                self._connection.wait_until(lambda: not missing(), min(remaining, PARAM_RETRY_S), "parameters")
            except LinkTimeout:
                for name in missing():
                    self._send_request(name)
        return {name: self.values[name] for name in wanted if name in self.values}

    def send_set(self, name: str, value: float, before_next_setpoint: bool = False) -> None:
        """PARAM_SET ``name`` = ``value`` without waiting, typed as the vehicle's last PARAM_VALUE
        for it said (read it first; REAL32 if never read); the answer is a PARAM_VALUE in
        ``values``. With ``before_next_setpoint`` it goes out right before the next setpoint."""
        param_type = self.types.get(name, mavlink.MAV_PARAM_TYPE_REAL32)
        self.values.pop(name, None)
        self.errors.pop(name, None)

        def send() -> None:
            c = self._connection
            c.mav.param_set_send(
                c.target_system, c.target_component, name.encode(), encode_param_value(value, param_type), param_type
            )

        if before_next_setpoint:
            self._outbox.add(send)
        else:
            send()

    def set(self, name: str, value: float, timeout_s: float = 3.0) -> float | int:
        """Set a parameter and wait for the vehicle's PARAM_VALUE (PARAM_SET retried every 0.5 s);
        returns the value it now has (PX4 answers every PARAM_SET of a known name with the value
        it took).

        Raises:
            LinkTimeout: no answer within ``timeout_s`` (or the vehicle has no such parameter).
        """
        deadline = time.monotonic() + timeout_s
        while True:
            self.send_set(name, value)
            try:
                self._connection.wait_until(
                    lambda: name in self.values or name in self.errors,
                    max(0.0, min(PARAM_RETRY_S, deadline - time.monotonic())),
                    name,
                )
            except LinkTimeout:
                if time.monotonic() < deadline:
                    continue
                raise LinkTimeout(f"timed out after {timeout_s:g} s setting parameter {name}") from None
            if name in self.errors:
                raise LinkTimeout(f"the vehicle has no parameter {name}")
            return self.values[name]
