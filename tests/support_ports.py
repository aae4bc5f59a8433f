"""Free loopback ports, so that no test ever depends on 14540 (or any fixed port) being free."""

from __future__ import annotations

import socket


def free_udp_ports(count: int) -> list[int]:
    """Return ``count`` distinct UDP ports on 127.0.0.1 that were free a moment ago.

    The sockets are held open until all ports are chosen, so the ports are distinct; the race with
    other processes between closing and reuse is accepted (tests retry nothing on it).
    """
    sockets = []
    try:
        for _ in range(count):
            s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            s.bind(("127.0.0.1", 0))
            sockets.append(s)
        return [s.getsockname()[1] for s in sockets]
    finally:
        for s in sockets:
            s.close()
