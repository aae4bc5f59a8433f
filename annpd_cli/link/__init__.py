"""The client side of MAVLink: URLs, transports, one link to one autopilot and its parts.

The link imports pymavlink's MAVLink 2 dialect (``pymavlink.dialects.v20.common``) directly, so it
frames everything it sends as MAVLink 2 whatever the ``MAVLINK20`` environment variable says.
"""

from typing import TYPE_CHECKING

from annpd_cli.lazy_imports import import_on_first_use

from .errors import HeartbeatLost, LinkError, LinkTimeout
from .signing import SigningKeyError, load_signing_key
from .transport import Transport, TransportError, open_transport
from .url import LinkUrl, LinkUrlError, parse_url

if TYPE_CHECKING:
    from .commands import RESULT_TIMEOUT, PendingCommand, result_name
    from .mode_change import ModeChange, change_mode
    from .params import decode_param_value, encode_param_value
    from .system import Link
    from .telemetry import VehicleStatus, landed_state_name

# Name -> the module that defines it, for the names that need pymavlink (about 20 ms to import):
# imported on first use, so that checking a URL, reading a key or catching a link error does not
# wait for it (``annpd fly`` starts the built-in vehicle first).
_ON_FIRST_USE = {
    "RESULT_TIMEOUT": "commands",
    "Link": "system",
    "PendingCommand": "commands",
    "VehicleStatus": "telemetry",
    "decode_param_value": "params",
    "encode_param_value": "params",
    "landed_state_name": "telemetry",
    "result_name": "commands",
    "ModeChange": "mode_change",
    "change_mode": "mode_change",
}

__all__ = [
    "RESULT_TIMEOUT",
    "HeartbeatLost",
    "Link",
    "LinkError",
    "LinkTimeout",
    "LinkUrl",
    "LinkUrlError",
    "ModeChange",
    "PendingCommand",
    "SigningKeyError",
    "Transport",
    "TransportError",
    "VehicleStatus",
    "change_mode",
    "decode_param_value",
    "encode_param_value",
    "landed_state_name",
    "load_signing_key",
    "open_transport",
    "parse_url",
    "result_name",
]

__getattr__ = import_on_first_use(__name__, _ON_FIRST_USE)
