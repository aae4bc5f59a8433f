"""annpd: ANN-assisted PD position control for multirotors over MAVLink offboard."""

__version__ = "0.1.0"
