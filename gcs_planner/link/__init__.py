"""MAVLink link: one connection per vehicle, mission transfers, simulated vehicle, faults.

Importing this package sets ``MAVLINK20`` before pymavlink is first imported (NOTES 4.1).
"""

from gcs_planner.link.connection import Vehicle, VehicleLink
from gcs_planner.link.control import CancelMachine, ClearMachine, SetCurrentMachine
from gcs_planner.link.download import DownloadMachine, DownloadResult
from gcs_planner.link.faults import FaultConfig, FaultShim
from gcs_planner.link.flight import (
    FlightLog,
    Position,
    arm_when_ready,
    fly_mission,
    request_telemetry,
)
from gcs_planner.link.mav import GCS, Peer
from gcs_planner.link.ops import (
    UploadReport,
    clear_mission,
    download_mission,
    for_vehicle,
    set_current,
    upload_mission,
)
from gcs_planner.link.ports import check_connection, free_udp_port
from gcs_planner.link.transaction import Restore, cancel_upload, download_items, upload_items
from gcs_planner.link.transfer import RttEstimator, Timeouts, TransferError
from gcs_planner.link.upload import UploadMachine, UploadResult

__all__ = [
    "GCS", "CancelMachine", "ClearMachine", "DownloadMachine", "DownloadResult", "FaultConfig",
    "FaultShim", "FlightLog", "Peer", "Position", "Restore", "RttEstimator",
    "SetCurrentMachine", "Timeouts", "TransferError", "UploadMachine", "UploadReport",
    "UploadResult", "Vehicle", "VehicleLink", "arm_when_ready", "cancel_upload",
    "check_connection", "clear_mission", "download_items", "download_mission", "fly_mission",
    "for_vehicle", "free_udp_port", "request_telemetry", "set_current", "upload_items",
    "upload_mission",
]
