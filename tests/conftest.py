"""Shared test helpers: free loopback ports, so no test ever depends on 14540 being free; SIGINT
at its default for the programs the tests start."""

from __future__ import annotations

import signal
import socket

import pytest


def pytest_configure(config: pytest.Config) -> None:
    # A suite started in the background by a shell without job control (or under a tool that
    # ignores SIGINT) inherits SIGINT ignored, and so would every program it starts: the Ctrl-C
    # tests' SIGINT would then be ignored, and annpd would fly on and exit 0. With a handler here,
    # the programs start with SIGINT at its default (exec resets a handled signal).
    if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
        signal.signal(signal.SIGINT, signal.default_int_handler)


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


@pytest.fixture
def udp_ports():
    """A factory fixture: ``udp_ports(n)`` gives n free UDP ports."""
    return free_udp_ports
