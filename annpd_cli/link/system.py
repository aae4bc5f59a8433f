"""A link to one autopilot: one :class:`~annpd_cli.link.connection.Connection` and its parts.

As MAVSDK splits a ``System`` into plugins, a :class:`Link` is the connection (transport,
signing, receive and dispatch, heartbeats, waiting) with one part per job, each subscribed to the
messages it reads:

- ``telemetry``: what the vehicle says (``messages``, ``status``: :mod:`.telemetry`);
- ``commands``: COMMAND_LONG with ACK and retries (:mod:`.commands`);
- ``params``: reading and setting parameters (:mod:`.params`);
- ``modes``: PX4 modes by name (:mod:`.modes`);
- ``setpoints``: the offboard setpoint stream, and what goes out right before it (:mod:`.setpoints`).
"""

from __future__ import annotations

from typing import Any

from .commands import Commands
from .connection import Connection
from .modes import Modes
from .params import Params
from .setpoints import Outbox, Setpoints
from .telemetry import Telemetry
from .url import LinkUrl


class Link(Connection):
    """A MAVLink 2 link to one autopilot; ``url`` and the keyword ``options`` are :class:`Connection`'s.

    ``status`` and ``messages`` are the telemetry's, for short (read everywhere).
    """

    def __init__(self, url: str | LinkUrl, **options: Any) -> None:
        super().__init__(url, **options)
        outbox = Outbox()
        self.telemetry = Telemetry(self)
        self.status = self.telemetry.status
        self.messages = self.telemetry.messages
        self.commands = Commands(self, outbox)
        self.params = Params(self, outbox)
        self.modes = Modes(self.commands, self.status)
        self.setpoints = Setpoints(self, outbox)
