"""Motor failures annpd did not cause, found from what the vehicle says and how it flies.

``monitor.FailureMonitor`` runs the detectors once per state sample (``verdict``: PX4's own;
``outputs``: the motor outputs; ``esc``: the ESC telemetry; ``model_free``: the thrust the
collective command should give); ``findings`` names them and their order of trust.
"""

from .findings import BY_TRUST, MODEL_FREE, Detection
from .monitor import FailureMonitor

__all__ = ["BY_TRUST", "MODEL_FREE", "Detection", "FailureMonitor"]
