"""`beaconnav localize --bag` (ROS 1 and ROS 2 bags written here with rosbags) and `--mcap`."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from beaconnav.cli import main
from beaconnav.ingest.external import read_odometry, read_ranges

FIXTURES = Path(__file__).parent / "fixtures"
DEPLOYMENT = FIXTURES / "external-deployment.yaml"


def _write_bag(path: Path, version: int, frame_prefix: str = "beacon_") -> Path:
    """The external fixture as a bag: Range per row (frame beacon_<id>), Odometry cumulative."""
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS1_NOETIC if version == 1 else Stores.ROS2_HUMBLE)
    types = store.types
    if version == 1:
        from rosbags.rosbag1 import Writer as Writer1

        writer: object = Writer1(path)
    else:
        from rosbags.rosbag2 import Writer as Writer2

        writer = Writer2(path, version=9)
    ranges = read_ranges(FIXTURES / "external-ranges.csv").events
    odometry = read_odometry(FIXTURES / "external-odometry.csv").events

    def header(t_s: float, frame: str) -> object:
        stamp = types["builtin_interfaces/msg/Time"](
            sec=int(t_s), nanosec=round((t_s - int(t_s)) * 1e9)
        )
        if version == 1:
            return types["std_msgs/msg/Header"](seq=0, stamp=stamp, frame_id=frame)
        return types["std_msgs/msg/Header"](stamp=stamp, frame_id=frame)

    serialize = store.serialize_ros1 if version == 1 else store.serialize_cdr
    with writer as bag:  # type: ignore[attr-defined]
        range_type = "sensor_msgs/msg/Range"
        odom_type = "nav_msgs/msg/Odometry"
        range_conn = bag.add_connection("/beacons/range", range_type, typestore=store)
        odom_conn = bag.add_connection("/odom", odom_type, typestore=store)
        messages: list[tuple[float, object, bytes]] = []
        for event in ranges:
            message = types[range_type](
                header=header(event.t_s, f"{frame_prefix}{event.beacon_id}"),
                radiation_type=0,
                field_of_view=0.5,
                min_range=0.0,
                max_range=30.0,
                range=event.range_m,
            )
            messages.append((event.t_s, range_conn, bytes(serialize(message, range_type))))
        # One Range "nothing detected" (REP 117: +inf): no measurement.
        nothing = types[range_type](
            header=header(ranges[3].t_s, f"{frame_prefix}1"),
            radiation_type=0,
            field_of_view=0.5,
            min_range=0.0,
            max_range=30.0,
            range=math.inf,
        )
        messages.append((ranges[3].t_s, range_conn, bytes(serialize(nothing, range_type))))
        x, y, theta = -19.0, -9.0, 0.0
        covariance = np.zeros(36)
        for step in [None, *odometry]:
            t_s = 1000.0 if step is None else step.t_s
            if step is not None:
                x += math.cos(theta) * step.dx_m - math.sin(theta) * step.dy_m
                y += math.sin(theta) * step.dx_m + math.cos(theta) * step.dy_m
                theta += step.dtheta_rad
            pose = types["geometry_msgs/msg/Pose"](
                position=types["geometry_msgs/msg/Point"](x=x, y=y, z=0.0),
                orientation=types["geometry_msgs/msg/Quaternion"](
                    x=0.0, y=0.0, z=math.sin(theta / 2), w=math.cos(theta / 2)
                ),
            )
            twist = types["geometry_msgs/msg/Twist"](
                linear=types["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0),
                angular=types["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0),
            )
            message = types[odom_type](
                header=header(t_s, "odom"),
                child_frame_id="base_link",
                pose=types["geometry_msgs/msg/PoseWithCovariance"](
                    pose=pose, covariance=covariance
                ),
                twist=types["geometry_msgs/msg/TwistWithCovariance"](
                    twist=twist, covariance=covariance
                ),
            )
            messages.append((t_s, odom_conn, bytes(serialize(message, odom_type))))
        for t_s, connection, data in sorted(messages, key=lambda m: m[0]):
            bag.write(connection, round(t_s * 1e9), data)
    return path


@pytest.mark.parametrize("version", [1, 2])
def test_that_a_bag_is_tracked_like_the_files_it_was_made_from(
    tmp_path: Path, version: int, capsys: pytest.CaptureFixture[str]
) -> None:
    bag = _write_bag(tmp_path / ("run.bag" if version == 1 else "run"), version)
    out = tmp_path / "poses.jsonl"
    mcap = tmp_path / "poses.mcap"
    status = main(
        [
            "localize",
            "--deployment",
            str(DEPLOYMENT),
            "--bag",
            str(bag),
            "--range-topic",
            "/beacons/range",
            "--odom-topic",
            "/odom",
            "--initial-pose",
            "-19,-9,0",
            "--particles",
            "2000",
            "--seed",
            "3",
            "--out",
            str(out),
            "--mcap",
            str(mcap),
        ]
    )
    assert status == 0
    assert "1 range messages without a detection" in capsys.readouterr().err
    truth = np.loadtxt(FIXTURES / "external-truth.csv", delimiter=",", skiprows=1)
    poses = [json.loads(line) for line in out.read_text().splitlines()]
    times = np.array([p["t"] for p in poses])
    errors = np.hypot(
        np.array([p["x"] for p in poses]) - np.interp(times, truth[:, 0], truth[:, 1]),
        np.array([p["y"] for p in poses]) - np.interp(times, truth[:, 0], truth[:, 2]),
    )
    assert times[0] >= 1000.0
    assert float(np.sqrt(np.mean(errors * errors))) < 0.06

    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    with mcap.open("rb") as handle:
        reader = make_reader(handle, decoder_factories=[DecoderFactory()])
        decoded = [
            (channel.topic, message) for _s, channel, _m, message in reader.iter_decoded_messages()
        ]
    pose_messages = [m for topic, m in decoded if topic == "/beaconnav/pose"]
    marker_messages = [m for topic, m in decoded if topic == "/beaconnav/beacons"]
    assert len(pose_messages) == len(poses)
    first = pose_messages[0]
    assert first.header.stamp.sec + first.header.stamp.nanosec * 1e-9 == pytest.approx(
        poses[0]["t"], abs=1e-6
    )
    assert first.pose.pose.position.x == pytest.approx(poses[0]["x"], abs=1e-6)
    assert first.pose.covariance[0] == pytest.approx(poses[0]["cov"][0][0], rel=1e-4)
    yaw = 2.0 * math.atan2(first.pose.pose.orientation.z, first.pose.pose.orientation.w)
    assert math.degrees(yaw) == pytest.approx(poses[0]["theta_deg"], abs=1e-3)
    assert len(marker_messages) == 1
    labels = sorted(m.text for m in marker_messages[0].markers if m.text)
    assert labels == ["1", "2", "3", "4"]


def test_that_a_bag_without_the_topic_lists_the_topics_it_has(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bag = _write_bag(tmp_path / "run", 2)
    out = tmp_path / "poses.jsonl"
    status = main(
        [
            "localize",
            "--deployment",
            str(DEPLOYMENT),
            "--bag",
            str(bag),
            "--range-topic",
            "/uwb/range",
            "--out",
            str(out),
        ]
    )
    assert status == 1
    err = capsys.readouterr().err.strip()
    assert "no topic /uwb/range" in err
    assert "/beacons/range (sensor_msgs/msg/Range)" in err
    assert "/odom (nav_msgs/msg/Odometry)" in err
    assert not out.exists()


def test_that_a_range_frame_naming_no_beacon_is_an_error(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bag = _write_bag(tmp_path / "run", 2, frame_prefix="sonar_")
    out = tmp_path / "poses.jsonl"
    status = main(
        [
            "localize",
            "--deployment",
            str(DEPLOYMENT),
            "--bag",
            str(bag),
            "--range-topic",
            "/beacons/range",
            "--out",
            str(out),
        ]
    )
    assert status == 1
    assert "header.frame_id 'sonar_1' names no beacon" in capsys.readouterr().err
    # The pattern is configurable: the same bag reads with the sonar_ frames.
    status = main(
        [
            "localize",
            "--deployment",
            str(DEPLOYMENT),
            "--bag",
            str(bag),
            "--range-topic",
            "/beacons/range",
            "--beacon-frame-pattern",
            r"sonar_(\d+)",
            "--initial-pose=-19,-9,0",
            "--out",
            str(out),
        ]
    )
    assert status == 0
    assert out.exists()
