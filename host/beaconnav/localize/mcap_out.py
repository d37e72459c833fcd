"""Poses as MCAP (ROS 2 messages, CDR): Foxglove and ``ros2 bag`` open a run directly.

Two topics:

* ``/beaconnav/pose``: ``geometry_msgs/msg/PoseWithCovarianceStamped`` per estimate (frame
  ``map``; stamp and log time = the estimate's ``t`` in the inputs' clock; the 6x6 covariance
  holds the filter's x, y, yaw block, z/roll/pitch fixed at zero with a large variance);
* ``/beaconnav/beacons``: ``visualization_msgs/msg/MarkerArray``, one cylinder and one text
  label per beacon, written once with the first pose.

Message definitions and CDR serialisation come from ``rosbags`` (its ROS 2 Humble type
store); the container is written with ``mcap``. Times before the epoch (negative ``t``) are
clamped to zero in the log time only (MCAP times are unsigned).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import IO, Any

import numpy as np

from beaconnav.deployment import Deployment
from beaconnav.fileio import atomic_write
from beaconnav.localize.filter import PoseEstimate

POSE_TOPIC = "/beaconnav/pose"
BEACONS_TOPIC = "/beaconnav/beacons"
POSE_TYPE = "geometry_msgs/msg/PoseWithCovarianceStamped"
MARKERS_TYPE = "visualization_msgs/msg/MarkerArray"
#: Variance written for the unobserved z, roll and pitch (ROS's "don't trust this" habit).
UNOBSERVED_VARIANCE = 1e6


class McapPoseWriter:
    def __init__(self, handle: IO[bytes], deployment: Deployment, frame_id: str = "map") -> None:
        from mcap.writer import Writer
        from rosbags.typesys import Stores, get_typestore

        self._store = get_typestore(Stores.ROS2_HUMBLE)
        self._types = self._store.types
        self._frame_id = frame_id
        self._deployment = deployment
        self._writer: Any = Writer(handle)  # its finish() has no annotations
        self._writer.start(profile="ros2", library="beaconnav")
        self._channels: dict[str, int] = {}
        for topic, typename in ((POSE_TOPIC, POSE_TYPE), (BEACONS_TOPIC, MARKERS_TYPE)):
            text, _digest = self._store.generate_msgdef(typename, ros_version=2)
            schema = self._writer.register_schema(
                name=typename, encoding="ros2msg", data=text.encode("utf-8")
            )
            self._channels[topic] = self._writer.register_channel(
                topic=topic, message_encoding="cdr", schema_id=schema
            )
        self._beacons_written = False
        self.count = 0

    def _header(self, t_s: float) -> Any:
        seconds = math.floor(t_s)
        nanoseconds = min(round((t_s - seconds) * 1e9), 999_999_999)
        stamp = self._types["builtin_interfaces/msg/Time"](sec=seconds, nanosec=nanoseconds)
        return self._types["std_msgs/msg/Header"](stamp=stamp, frame_id=self._frame_id)

    def _pose(self, x: float, y: float, yaw: float, z: float = 0.0) -> Any:
        types = self._types
        return types["geometry_msgs/msg/Pose"](
            position=types["geometry_msgs/msg/Point"](x=x, y=y, z=z),
            orientation=types["geometry_msgs/msg/Quaternion"](
                x=0.0, y=0.0, z=math.sin(0.5 * yaw), w=math.cos(0.5 * yaw)
            ),
        )

    def _emit(self, topic: str, typename: str, message: Any, t_s: float) -> None:
        data = bytes(self._store.serialize_cdr(message, typename))
        time_ns = max(0, round(t_s * 1e9))
        self._writer.add_message(
            channel_id=self._channels[topic], log_time=time_ns, data=data, publish_time=time_ns
        )

    def write(self, estimate: PoseEstimate) -> None:
        if not self._beacons_written:
            self._emit(BEACONS_TOPIC, MARKERS_TYPE, self._markers(estimate.t_s), estimate.t_s)
            self._beacons_written = True
        covariance = np.zeros((6, 6))
        index = (0, 1, 5)  # x, y, yaw in ROS's (x, y, z, roll, pitch, yaw) order
        block = np.asarray(estimate.covariance, dtype=np.float64)
        for i, a in enumerate(index):
            for j, b in enumerate(index):
                covariance[a, b] = block[i, j]
        for k in (2, 3, 4):
            covariance[k, k] = UNOBSERVED_VARIANCE
        message = self._types[POSE_TYPE](
            header=self._header(estimate.t_s),
            pose=self._types["geometry_msgs/msg/PoseWithCovariance"](
                pose=self._pose(estimate.x_m, estimate.y_m, estimate.theta_rad),
                covariance=covariance.ravel(),
            ),
        )
        self._emit(POSE_TOPIC, POSE_TYPE, message, estimate.t_s)
        self.count += 1

    def _markers(self, t_s: float) -> Any:
        types = self._types
        # The generated message classes carry their constants as class attributes.
        marker_type: Any = types["visualization_msgs/msg/Marker"]
        markers = []
        for number, beacon in enumerate(self._deployment.beacons):
            height = beacon.height_m if beacon.height_m is not None else 0.0
            for kind, ns, scale, text in (
                (marker_type.CYLINDER, "beacons", (0.15, 0.15, max(height, 0.05)), ""),
                (marker_type.TEXT_VIEW_FACING, "beacon_ids", (0.0, 0.0, 0.3), str(beacon.id)),
            ):
                z = 0.5 * max(height, 0.05) if kind == marker_type.CYLINDER else height + 0.3
                markers.append(
                    marker_type(
                        header=self._header(t_s),
                        ns=ns,
                        id=number,
                        type=kind,
                        action=marker_type.ADD,
                        pose=self._pose(beacon.x, beacon.y, math.radians(beacon.theta_deg), z),
                        scale=types["geometry_msgs/msg/Vector3"](
                            x=scale[0], y=scale[1], z=scale[2]
                        ),
                        color=types["std_msgs/msg/ColorRGBA"](r=0.1, g=0.4, b=0.9, a=1.0),
                        lifetime=types["builtin_interfaces/msg/Duration"](sec=0, nanosec=0),
                        frame_locked=False,
                        points=[],
                        colors=[],
                        texture_resource="",
                        texture=types["sensor_msgs/msg/CompressedImage"](
                            header=self._header(t_s), format="", data=np.zeros(0, np.uint8)
                        ),
                        uv_coordinates=[],
                        text=text,
                        mesh_resource="",
                        mesh_file=types["visualization_msgs/msg/MeshFile"](
                            filename="", data=np.zeros(0, np.uint8)
                        ),
                        mesh_use_embedded_materials=False,
                    )
                )
        return types[MARKERS_TYPE](markers=markers)

    def finish(self) -> None:
        self._writer.finish()


def write_mcap(path: Path, estimates: list[PoseEstimate], deployment: Deployment) -> int:
    """All ``estimates`` to ``path`` (atomically); returns the number of poses written."""
    with atomic_write(path, "wb") as handle:
        writer = McapPoseWriter(handle, deployment)
        for estimate in estimates:
            writer.write(estimate)
        writer.finish()
    return writer.count
