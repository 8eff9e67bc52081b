"""gcs-planner: plan safe 3D UAV paths over terrain and fly them as MAVLink missions."""

__version__ = "0.1.0"
