"""Training bags: written by the ROS rosbag API and by the recording tool, read with rosbags;
the train_vision CLI end to end, and its one-line errors for bad bags, topics and classes."""

import os
import pathlib

import cv2
import numpy as np
import pytest
import rosbag
import rospy
import yaml
from sensor_msgs.msg import CompressedImage, Image
from std_msgs.msg import String
from vision_synthetic_views import VIEW_SETS

from online_behavior_selection.common.geometry import quaternion_to_matrix
from online_behavior_selection.vision import patches, record, train
from online_behavior_selection.vision.bag_io import ReadReport, read_labelled_images
from online_behavior_selection.vision.classifier import VisionModel
from online_behavior_selection.vision.errors import VisionDataError

TOPIC, LABELS = "/camera/color/image_raw", "/vision/label"


def image_msg(array, encoding):
    msg = Image(height=array.shape[0], width=array.shape[1], encoding=encoding)
    msg.step = array.shape[1] * (array.shape[2] if array.ndim == 3 else 1)
    msg.data = array.tobytes()
    return msg


def test_reads_a_bag_written_by_the_ros_api_with_labels_and_encodings(tmp_path):
    rng = np.random.default_rng(0)
    frames = [rng.integers(0, 256, (48, 64, 3), dtype=np.uint8) for _ in range(6)]
    path = str(tmp_path / "ros.bag")
    with rosbag.Bag(path, "w") as bag:
        t = rospy.Time(100)
        bag.write(TOPIC, image_msg(frames[0], "bgr8"), t)  # before any label: skipped
        bag.write(LABELS, String("pregrasp_view"), t + rospy.Duration(0.1))
        bag.write(TOPIC, image_msg(frames[1], "bgr8"), t + rospy.Duration(0.2))
        rgb = cv2.cvtColor(frames[2], cv2.COLOR_BGR2RGB)
        bag.write(TOPIC, image_msg(rgb, "rgb8"), t + rospy.Duration(0.3))
        bag.write(LABELS, String(""), t + rospy.Duration(0.35))  # pause
        bag.write(TOPIC, image_msg(frames[3], "bgr8"), t + rospy.Duration(0.4))
        bag.write(LABELS, String("drawer_far"), t + rospy.Duration(0.45))
        bag.write(TOPIC, image_msg(frames[4], "32FC1"), t + rospy.Duration(0.5))  # undecodable
    compressed_path = str(tmp_path / "compressed.bag")  # rosbag keeps one type per topic
    with rosbag.Bag(compressed_path, "w") as bag:
        bag.write(LABELS, String("drawer_far"), rospy.Time(200))
        compressed = CompressedImage(format="png")
        compressed.data = cv2.imencode(".png", frames[5])[1].tobytes()
        bag.write(TOPIC, compressed, rospy.Time(201))
    report = ReadReport()
    samples = list(read_labelled_images([path, compressed_path], TOPIC, LABELS, report))
    assert [s.label for s in samples] == ["pregrasp_view", "pregrasp_view", "drawer_far"]
    for sample, frame in zip(samples, [frames[1], frames[2], frames[5]], strict=True):
        np.testing.assert_array_equal(sample.image, frame)
    assert report.images == 6 and report.unlabelled == 2
    assert report.undecodable == {"unsupported encoding '32FC1'": 1}


def test_unreadable_bag_and_missing_topic_are_named(tmp_path):
    garbage = tmp_path / "garbage.bag"
    garbage.write_bytes(b"#ROSBAG V2.0\nthis is not a bag")
    with pytest.raises(VisionDataError, match=r"garbage\.bag: cannot read bag"):
        list(read_labelled_images([str(garbage)]))
    with pytest.raises(VisionDataError, match=r"absent\.bag: bag not found"):
        list(read_labelled_images([str(tmp_path / "absent.bag")]))
    path = str(tmp_path / "nolabels.bag")
    with rosbag.Bag(path, "w") as bag:
        bag.write(TOPIC, image_msg(np.zeros((8, 8, 3), np.uint8), "bgr8"), rospy.Time(1))
    with pytest.raises(VisionDataError, match=r"nolabels\.bag: no topic /vision/label"):
        list(read_labelled_images([path]))


@pytest.fixture(scope="module")
def recorded_bags(tmp_path_factory):
    """Two bags from the renderer-driven recorder (poses and noise from different seeds)."""
    directory = tmp_path_factory.mktemp("bags")
    view_sets = [dict(spec, count=12) for spec in VIEW_SETS]
    render = record.synthetic_drawer_renderer()
    paths = []
    for seed in (1, 2):
        path = str(directory / f"drawer_{seed}.bag")
        counts = record.record_rendered_views(render, view_sets, path, seed=seed)
        assert counts == {spec["label"]: 12 for spec in VIEW_SETS}
        paths.append(path)
    params = directory / "descriptor.yaml"
    params.write_text(yaml.safe_dump({"vocabulary_size": 60, "image_scale": 0.5}))
    return paths, str(params), directory


def test_train_vision_cli_end_to_end(recorded_bags, capsys):
    bags, params, directory = recorded_bags
    out = str(directory / "drawer_model.pkl")
    # the shipped task file's vision classes are the synthetic view sets' labels
    task = os.path.join(os.path.dirname(__file__), "../../../config/tasks/drawer_opening.yaml")
    argv = ["--bags", *bags, "--out", out, "--params", params, "--folds", "3"]
    assert train.main([*argv, "--task-file", str(task)]) == 0
    printed = capsys.readouterr().out
    assert "class balance" in printed and "cross-validated accuracy (3 folds)" in printed
    assert "images read: 72, unlabelled: 0" in printed
    model = VisionModel.load(out)
    assert sorted(model.classes) == sorted(s["label"] for s in VIEW_SETS)
    assert model.metadata["bags"] == [os.path.basename(b) for b in bags]
    assert model.metadata["class_counts"] == {s["label"]: 24 for s in VIEW_SETS}
    assert model.metadata["cv_accuracy"] >= 0.9
    png = cv2.imread(str(directory / "drawer_model.confusion.png"))
    assert png is not None and png.shape[0] > 100


def test_train_vision_errors_are_one_line(recorded_bags, capsys, tmp_path):
    bags, params, _ = recorded_bags
    out = str(tmp_path / "m.pkl")
    base = ["--out", out, "--params", params, "--folds", "3"]
    assert train.main(["--bags", bags[0], *base, "--image-topic", "/cam/img"]) == 1
    err = capsys.readouterr().err.strip().splitlines()[-1]  # after the progress bar
    assert err.startswith("train_vision: ") and "drawer_1.bag: no topic /cam/img" in err
    assert train.main(["--bags", bags[0], *base, "--min-samples-per-class", "20"]) == 1
    err = capsys.readouterr().err.strip()
    assert "class 'drawer_far' has 12 usable images, need 20" in err
    task = tmp_path / "task.yaml"
    task.write_text(yaml.safe_dump({"states": ["drawer_far", "pregrasp_view", "handle_grasped"]}))
    assert train.main(["--bags", bags[0], *base, "--task-file", str(task)]) == 1
    err = capsys.readouterr().err.strip()
    assert "task.yaml" in err and "handle_grasped" in err
    bad_params = tmp_path / "bad.yaml"
    bad_params.write_text("image_scale: 3.0\n")
    assert train.main(["--bags", bags[0], "--out", out, "--params", str(bad_params)]) == 1
    assert "bad.yaml: image_scale=3.0" in capsys.readouterr().err
    assert not os.path.exists(out)


def test_histogram_mode_builds_the_detector_file_from_patch_pngs(tmp_path):
    from online_behavior_selection.vision.ball_detector import load_histogram

    patch = np.zeros((60, 60, 3), np.uint8)
    cv2.circle(patch, (30, 30), 28, (51, 242, 204), -1)
    (tmp_path / "patches").mkdir()
    patches.write_png_atomic(str(tmp_path / "patches" / "p1.png"), patch)
    assert (
        record.main(
            ["histogram", "--patches", str(tmp_path / "patches"), "--out", str(tmp_path / "h.npz")]
        )
        == 0
    )
    assert load_histogram(str(tmp_path / "h.npz")).metadata["patches"] == 1
    assert (
        record.main(["histogram", "--patches", str(tmp_path), "--out", str(tmp_path / "x.npz")])
        == 1
    )


def test_renderer_hooks_poses_and_scene_randomisation(tmp_path):
    """The simulator plugs in as render(T) -> image (or a tuple led by it) plus
    randomize_scene(rng) before each top-down view; the bag holds the poses it was given."""
    seen, shuffles = [], []

    def render(T):
        seen.append(T)
        return np.full((48, 64, 3), len(seen) % 256, np.uint8), np.zeros((48, 64), np.uint16)

    view_sets = [
        {"label": "top_down", "kind": "top_down", "count": 3, "centre": [0.8, 0.0, 0.2]}
        | {"height_m": [0.2, 0.3], "half_extent_m": [0.05, 0.05]},
        {"label": "view_front", "kind": "sphere", "count": 2, "eye": [0.3, 0.0, 0.6]}
        | {"target": [0.8, 0.0, 0.3], "radius_m": 0.02},
    ]
    bag = str(tmp_path / "hooks.bag")
    counts = record.record_rendered_views(render, view_sets, bag, 5, shuffles.append)
    assert counts == {"top_down": 3, "view_front": 2}
    assert len(shuffles) == 3  # only before the top-down views
    samples = list(read_labelled_images([bag]))
    assert [s.label for s in samples] == ["top_down"] * 3 + ["view_front"] * 2
    assert [int(s.image[0, 0, 0]) for s in samples] == [1, 2, 3, 4, 5]
    from rosbags.highlevel import AnyReader

    with AnyReader([pathlib.Path(bag)]) as reader:
        conns = [c for c in reader.connections if c.topic == "/vision/camera_pose"]
        poses = [reader.deserialize(raw, c.msgtype).pose for c, _, raw in reader.messages(conns)]
    for pose, T in zip(poses, seen, strict=True):
        np.testing.assert_allclose([pose.position.x, pose.position.y, pose.position.z], T[:3, 3])
        q = pose.orientation
        R = quaternion_to_matrix(q.x, q.y, q.z, q.w)
        np.testing.assert_allclose(R, T[:3, :3], atol=1e-9)
    with pytest.raises(VisionDataError, match="no BGR uint8 image for top_down"):
        record.record_rendered_views(lambda T: None, view_sets, str(tmp_path / "bad.bag"))
    assert not os.path.exists(tmp_path / "bad.bag")
    assert not os.path.exists(tmp_path / "bad.bag.partial")
