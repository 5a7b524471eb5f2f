"""Reading bags with the package's message types registered (rosbags, no ROS runtime)."""

import pytest
from rosbags.rosbag1 import Writer

from online_behavior_selection.common.bags import (
    BagError,
    messages,
    open_bag,
    package_typestore,
    stamp_seconds,
)

DETECTIONS = "online_behavior_selection/msg/BallDetections"
STRING = "std_msgs/msg/String"


@pytest.fixture
def bag(tmp_path):
    """A bag with a package message nesting another (/ball_detector/balls) and a standard one."""
    store = package_typestore()
    t = store.types
    path = tmp_path / "episode.bag"
    with Writer(path) as writer:
        balls = writer.add_connection("/ball_detector/balls", DETECTIONS, typestore=store)
        phase = writer.add_connection("/phase", STRING, typestore=store)
        for i in range(3):
            stamp = t["builtin_interfaces/msg/Time"](sec=10 + i, nanosec=500_000_000)
            header = t["std_msgs/msg/Header"](seq=i, stamp=stamp, frame_id="camera")
            point = t["geometry_msgs/msg/Point"](x=0.1 * i, y=0.0, z=0.5)
            ball = t["online_behavior_selection/msg/BallDetection"](
                u=1.0, v=2.0, radius_px=3.0, position=point, score=0.9
            )
            msg = t[DETECTIONS](header=header, balls=[ball] * i)
            writer.write(balls, (10 + i) * 10**9, store.serialize_ros1(msg, DETECTIONS))
        msg = t[STRING](data="open")
        writer.write(phase, 11 * 10**9 + 1, store.serialize_ros1(msg, STRING))
    return path


def test_package_messages_deserialise_in_bag_order(bag):
    with open_bag(bag) as reader:
        read = list(messages(reader, ["/ball_detector/balls", "/phase"]))
    assert [(topic, t) for topic, t, _ in read] == [
        ("/ball_detector/balls", 10 * 10**9),
        ("/ball_detector/balls", 11 * 10**9),
        ("/phase", 11 * 10**9 + 1),
        ("/ball_detector/balls", 12 * 10**9),
    ]
    detections = [m for topic, _, m in read if topic == "/ball_detector/balls"]
    assert [len(m.balls) for m in detections] == [0, 1, 2]
    assert detections[2].balls[1].position.x == pytest.approx(0.2)
    assert stamp_seconds(detections[1]) == pytest.approx(11.5)


def test_a_topic_not_asked_for_is_not_read(bag):
    with open_bag(bag) as reader:
        assert [t for t, _, _ in messages(reader, ["/phase"])] == ["/phase"]
        assert list(messages(reader, ["/nothing"])) == []  # not all messages


def test_a_missing_required_topic_names_the_bag_and_the_topic(bag):
    with open_bag(bag) as reader, pytest.raises(BagError) as err:
        list(messages(reader, ["/phase", "/wam/pose"], required=["/wam/pose"]))
    assert str(bag) in str(err.value) and "no topic /wam/pose" in str(err.value)
    assert "/ball_detector/balls" in str(err.value)  # what the bag has instead


def test_missing_and_damaged_bags_are_named(tmp_path):
    with (
        pytest.raises(BagError, match=r"nothing\.bag: bag not found"),
        open_bag(tmp_path / "nothing.bag"),
    ):
        pass
    junk = tmp_path / "junk.bag"
    junk.write_bytes(b"#ROSBAG V2.0\nnot a bag")
    with pytest.raises(BagError, match=r"junk\.bag: cannot read bag"), open_bag(junk):
        pass
