import rosbag
import rospy
from std_msgs.msg import Float64, String

from online_behavior_selection.inspection.record_bag import thin_bag


def _write(path):
    with rosbag.Bag(str(path), "w") as bag:
        for i in range(500):  # 5 s at 100 Hz
            t = rospy.Time.from_sec(100.0 + i * 0.01)
            bag.write("/fast", Float64(i), t)
            bag.write("/kept", Float64(i), t)
            if i % 50 == 0:
                bag.write("/dropped", String("x"), t)


def _counts(path):
    with rosbag.Bag(str(path)) as bag:
        info = bag.get_type_and_topic_info().topics
        return {k: v.message_count for k, v in info.items()}, bag.get_compression_info()


def test_thin_drop_and_trim(tmp_path):
    src, dst = tmp_path / "in.bag", tmp_path / "out.bag"
    _write(src)
    thin_bag(src, dst, {"/fast": 10.0}, drop=("/dropped",), until=2.0)
    counts, compression = _counts(dst)
    assert counts == {"/fast": 21, "/kept": 201}  # t = 0 .. 2.0 s inclusive
    assert compression.compression == "bz2"
    assert not (tmp_path / "out.bag.tmp").exists()


def test_without_limits_everything_is_copied(tmp_path):
    src, dst = tmp_path / "in.bag", tmp_path / "out.bag"
    _write(src)
    thin_bag(src, dst, {})
    assert _counts(dst)[0] == {"/fast": 500, "/kept": 500, "/dropped": 10}
