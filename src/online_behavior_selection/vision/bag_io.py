"""Labelled training bags, read and written with `rosbags` (no ROS runtime needed).

A training bag holds colour images (sensor_msgs/Image or sensor_msgs/CompressedImage), a label
topic (std_msgs/String: the view class in effect from that message on; an empty string pauses
labelling) and optionally the camera pose (geometry_msgs/PoseStamped, camera optical frame in
wam/base_link). Each image gets the most recent label at or before its time in the bag.
"""

from __future__ import annotations

import os
from collections import Counter
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from rosbags.rosbag1 import Writer
from rosbags.typesys import Stores, get_typestore

from ..common.bags import BagError, open_bag
from ..common.geometry import matrix_to_quaternion
from ..common.images import ImageError, image_to_bgr
from .errors import VisionDataError

IMAGE_TYPES = ("sensor_msgs/msg/Image", "sensor_msgs/msg/CompressedImage")
LABEL_TYPE = "std_msgs/msg/String"
POSE_TYPE = "geometry_msgs/msg/PoseStamped"

DEFAULT_IMAGE_TOPIC = "/camera/color/image_raw"
DEFAULT_LABEL_TOPIC = "/vision/label"
DEFAULT_POSE_TOPIC = "/vision/camera_pose"


@dataclass
class LabelledImage:
    image: np.ndarray  # BGR uint8
    label: str
    bag: str
    time_ns: int


@dataclass
class ReadReport:
    """What reading skipped, so the training report can say why samples are missing."""

    images: int = 0
    unlabelled: int = 0
    undecodable: Counter = field(default_factory=Counter)  # reason -> count


def read_labelled_images(
    bags: Sequence[str],
    image_topic: str = DEFAULT_IMAGE_TOPIC,
    label_topic: str = DEFAULT_LABEL_TOPIC,
    report: ReadReport | None = None,
) -> Iterator[LabelledImage]:
    """Yield every labelled colour image of the bags, in bag-time order per bag.

    Raises VisionDataError naming the bag on an unreadable bag, and the bag and topic when a
    topic is missing or has the wrong type.
    """
    report = report if report is not None else ReadReport()
    for bag in bags:
        try:
            with open_bag(bag) as reader:
                yield from _read_one(reader, bag, image_topic, label_topic, report)
        except BagError as e:  # missing or unopenable; damage found later is caught in _read_one
            raise VisionDataError(str(e)) from None


def _connections(reader, bag, topic, types):
    conns = [c for c in reader.connections if c.topic == topic]
    if not conns:
        topics = sorted({c.topic for c in reader.connections})
        raise VisionDataError(f"{bag}: no topic {topic} (bag has {topics})")
    wrong = [c.msgtype for c in conns if c.msgtype not in types]
    if wrong:
        raise VisionDataError(f"{bag}: topic {topic} has type {wrong[0]}, need one of {types}")
    return conns


def _read_one(reader, bag, image_topic, label_topic, report):
    image_conns = _connections(reader, bag, image_topic, IMAGE_TYPES)
    label_conns = _connections(reader, bag, label_topic, (LABEL_TYPE,))
    label = ""
    try:
        for conn, time_ns, raw in reader.messages(connections=image_conns + label_conns):
            msg = reader.deserialize(raw, conn.msgtype)
            if conn.topic == label_topic:
                label = msg.data.strip()
                continue
            report.images += 1
            if not label:
                report.unlabelled += 1
                continue
            try:
                image = image_to_bgr(msg)
            except ImageError as e:
                report.undecodable[str(e)] += 1
                continue
            yield LabelledImage(image, label, bag, time_ns)
    except VisionDataError:
        raise
    except Exception as e:  # truncated chunk, bad record: the bag is damaged
        raise VisionDataError(f"{bag}: cannot read bag ({type(e).__name__}: {e})") from None


class LabelledBagWriter:
    """Writes a training bag (ROS 1 format) with rosbags: bgr8 images, labels, camera poses.

    Written to `<path>.partial` and renamed on close, so a bag that exists is complete.
    """

    def __init__(
        self,
        path: str,
        image_topic: str = DEFAULT_IMAGE_TOPIC,
        label_topic: str = DEFAULT_LABEL_TOPIC,
        pose_topic: str = DEFAULT_POSE_TOPIC,
        camera_frame: str = "camera_color_optical_frame",
        base_frame: str = "wam/base_link",
    ):
        self.path = path
        self._partial = path + ".partial"
        if os.path.exists(self._partial):
            os.unlink(self._partial)
        self.typestore = get_typestore(Stores.ROS1_NOETIC)
        self.camera_frame, self.base_frame = camera_frame, base_frame
        self._writer = Writer(Path(self._partial))
        self._writer.open()
        ts = self.typestore
        self._image = self._writer.add_connection(image_topic, IMAGE_TYPES[0], typestore=ts)
        self._label = self._writer.add_connection(label_topic, LABEL_TYPE, typestore=ts)
        self._pose = self._writer.add_connection(pose_topic, POSE_TYPE, typestore=ts)
        self._seq = 0
        self._last_label = None
        self.counts: Counter = Counter()

    def _header(self, time_ns: int, frame_id: str):
        t = self.typestore.types
        stamp = t["builtin_interfaces/msg/Time"](sec=time_ns // 10**9, nanosec=time_ns % 10**9)
        self._seq += 1
        return t["std_msgs/msg/Header"](seq=self._seq, stamp=stamp, frame_id=frame_id)

    def write_label(self, time_ns: int, label: str) -> None:
        msg = self.typestore.types[LABEL_TYPE](data=label)
        self._writer.write(self._label, time_ns, self.typestore.serialize_ros1(msg, LABEL_TYPE))
        self._last_label = label

    def write_view(
        self, time_ns: int, label: str, image_bgr: np.ndarray, T_base_camera: np.ndarray | None
    ):
        """One labelled view; the label message precedes the image by 1 µs when it changes."""
        if label != self._last_label:
            self.write_label(time_ns - 1000, label)
        t = self.typestore.types
        image = np.ascontiguousarray(image_bgr, np.uint8)
        msg = t[IMAGE_TYPES[0]](
            header=self._header(time_ns, self.camera_frame),
            height=image.shape[0],
            width=image.shape[1],
            encoding="bgr8",
            is_bigendian=0,
            step=image.shape[1] * 3,
            data=image.reshape(-1),
        )
        self._writer.write(self._image, time_ns, self.typestore.serialize_ros1(msg, IMAGE_TYPES[0]))
        if T_base_camera is not None:
            pose = pose_stamped(
                self.typestore, self._header(time_ns, self.base_frame), T_base_camera
            )
            self._writer.write(self._pose, time_ns, self.typestore.serialize_ros1(pose, POSE_TYPE))
        self.counts[label] += 1

    def close(self) -> None:
        self._writer.close()
        os.replace(self._partial, self.path)

    def abort(self) -> None:
        self._writer.close()
        if os.path.exists(self._partial):
            os.unlink(self._partial)

    def __enter__(self):
        return self

    def __exit__(self, exc_type, exc, tb):
        if exc_type is None:
            self.close()
        else:
            self.abort()


def pose_stamped(typestore, header, T: np.ndarray):
    t = typestore.types
    qx, qy, qz, qw = matrix_to_quaternion(T[:3, :3])
    return t[POSE_TYPE](
        header=header,
        pose=t["geometry_msgs/msg/Pose"](
            position=t["geometry_msgs/msg/Point"](x=T[0, 3], y=T[1, 3], z=T[2, 3]),
            orientation=t["geometry_msgs/msg/Quaternion"](x=qx, y=qy, z=qz, w=qw),
        ),
    )
