"""Tennis-ball detector on rendered top-down drawer scenes with known ground truth: precision
and recall >= 95 %, 3-D centres from depth, histogram files, and unusable input."""

import numpy as np
import pytest

from online_behavior_selection.vision.ball_detector import (
    BallDetector,
    BallDetectorParams,
    histogram_from_patches,
    load_histogram,
    save_histogram,
)
from online_behavior_selection.vision.errors import VisionDataError, VisionParamError
from online_behavior_selection.vision.synthetic import render_ball_scene

MATCH_FRACTION = 0.5  # a detection matches a ball when its centre is within half a radius
MIN_VISIBLE = 0.5  # balls less than half visible are not required (nor counted as false)


def ball_patches(seeds):
    """Square crops of fully visible balls, as `record_views patches` saves them."""
    patches = []
    for seed in seeds:
        scene = render_ball_scene(np.random.default_rng(seed), occluders=0)
        h, w = scene.image.shape[:2]
        for b in scene.balls:
            r, u, v = int(round(b.radius_px)), int(round(b.u)), int(round(b.v))
            if r <= u <= w - r and r <= v <= h - r:
                patches.append(scene.image[v - r : v + r, u - r : u + r])
    return patches


@pytest.fixture(scope="module")
def detector():
    return BallDetector(histogram_from_patches(ball_patches(range(20))))


def match(balls, truths):
    """(true positives, false positives, false negatives, matched position errors)."""
    used, tp, fp, errors = set(), 0, 0, []
    for d in balls:
        near = [
            i
            for i, t in enumerate(truths)
            if i not in used and np.hypot(t.u - d.u, t.v - d.v) < MATCH_FRACTION * t.radius_px
        ]
        if not near:
            fp += 1
            continue
        used.add(near[0])
        if truths[near[0]].visible_fraction >= MIN_VISIBLE:
            tp += 1
            errors.append(np.linalg.norm(np.array(d.position) - truths[near[0]].position))
    fn = sum(1 for i, t in enumerate(truths) if t.visible_fraction >= MIN_VISIBLE and i not in used)
    return tp, fp, fn, errors


def test_precision_and_recall_at_least_95_percent_on_held_out_scenes(detector):
    tp = fp = fn = 0
    errors = []
    for seed in range(1000, 1120):  # scenes never used for the histogram
        scene = render_ball_scene(np.random.default_rng(seed))
        balls = detector.detect(scene.image, scene.depth_mm, scene.K)
        a, b, c, e = match(balls, scene.balls)
        tp, fp, fn = tp + a, fp + b, fn + c
        errors += e
    precision, recall = tp / (tp + fp), tp / (tp + fn)
    assert tp > 150  # the scenes really hold balls
    assert precision >= 0.95 and recall >= 0.95, (precision, recall, tp, fp, fn)
    assert np.median(errors) < 0.005 and np.percentile(errors, 95) < 0.02


def test_position_is_the_ball_centre_in_the_camera_frame(detector):
    scene = render_ball_scene(np.random.default_rng(7), n_balls=1, occluders=0, camera_height_m=0.4)
    (ball,) = detector.detect(scene.image, scene.depth_mm, scene.K)
    truth = scene.balls[0]
    np.testing.assert_allclose(ball.position, truth.position, atol=0.004)
    assert ball.radius_px == pytest.approx(truth.radius_px, rel=0.1)
    assert 0.0 < ball.score <= 1.0


def test_empty_drawer_gives_no_detections(detector):
    for seed in range(2000, 2020):
        scene = render_ball_scene(np.random.default_rng(seed), n_balls=0)
        assert detector.detect(scene.image, scene.depth_mm, scene.K) == []


def test_without_depth_positions_are_nan_but_pixels_are_found(detector):
    scene = render_ball_scene(np.random.default_rng(8), n_balls=2, occluders=0)
    balls = detector.detect(scene.image, None, scene.K)
    assert len(balls) == 2
    assert all(np.all(np.isnan(b.position)) for b in balls)
    zero_depth = np.zeros_like(scene.depth_mm)
    assert all(np.isnan(b.position[2]) for b in detector.detect(scene.image, zero_depth, scene.K))


def test_metres_depth_gives_the_same_positions(detector):
    scene = render_ball_scene(np.random.default_rng(9), n_balls=2, occluders=0)
    mm = detector.detect(scene.image, scene.depth_mm, scene.K)
    m = detector.detect(scene.image, scene.depth_mm.astype(np.float32) / 1000.0, scene.K)
    np.testing.assert_allclose([b.position for b in mm], [b.position for b in m], atol=1e-6)


@pytest.mark.parametrize(
    "image, depth, K, reason",
    [
        (np.zeros((0, 0, 3), np.uint8), None, np.eye(3), "shape"),
        (np.zeros((480, 640), np.uint8), None, np.eye(3), "shape"),
        (np.zeros((480, 640, 3), np.float64), None, np.eye(3), "uint8"),
        (np.zeros((480, 640, 3), np.uint8), np.zeros((240, 320), np.uint16), np.eye(3), "aligned"),
        (np.zeros((480, 640, 3), np.uint8), np.zeros((480, 640), np.int32), np.eye(3), "depth"),
        (np.zeros((480, 640, 3), np.uint8), None, np.zeros((3, 3)), "K"),
        (np.zeros((480, 640, 3), np.uint8), None, None, "K"),
    ],
)
def test_unusable_input_is_rejected_with_a_reason(detector, image, depth, K, reason):
    assert detector.detect(image, depth, K) is None
    assert reason in detector.last_rejection


def test_histogram_file_round_trip_and_refusals(tmp_path):
    hist = histogram_from_patches(ball_patches(range(3)), metadata={"source": "test"})
    path = str(tmp_path / "ball.npz")
    save_histogram(path, hist)
    loaded = load_histogram(path)
    np.testing.assert_array_equal(loaded.histogram, hist.histogram)
    assert loaded.metadata["source"] == "test" and loaded.metadata["patches"] > 0
    (tmp_path / "junk.npz").write_bytes(b"junk")
    with pytest.raises(VisionDataError, match=r"junk\.npz: not a ball histogram"):
        load_histogram(str(tmp_path / "junk.npz"))
    np.savez(tmp_path / "nohist.npz", other=np.zeros(3))
    with pytest.raises(VisionDataError, match=r"nohist\.npz: ball histogram lacks key"):
        load_histogram(str(tmp_path / "nohist.npz"))
    with pytest.raises(VisionDataError, match="not found"):
        load_histogram(str(tmp_path / "absent.npz"))
    with pytest.raises(VisionDataError, match="no saturated pixels"):
        histogram_from_patches([np.full((40, 40, 3), 128, np.uint8)])


def test_bad_parameters_name_the_source_key_and_value():
    with pytest.raises(VisionParamError, match=r"^ball.yaml: key 'min_fill' = 2\.0: must be in"):
        BallDetectorParams.from_dict({"min_fill": 2.0}, "ball.yaml")
    with pytest.raises(VisionParamError, match=r"^ball.yaml: key 'colour' = 1: unknown key"):
        BallDetectorParams.from_dict({"colour": 1}, "ball.yaml")
    with pytest.raises(
        VisionParamError, match=r"key 'seed_threshold' = 10: must be in \[90, 254\]"
    ):
        BallDetectorParams.from_dict({"seed_threshold": 10}, "ball.yaml")


def test_touching_balls_are_separated(detector):
    tp = fp = fn = touching = 0
    for seed in range(3000, 3040):  # low camera, four balls, centres >= 2 radii apart
        scene = render_ball_scene(
            np.random.default_rng(seed),
            n_balls=4,
            camera_height_m=0.25,
            min_separation=2.0,
            occluders=0,
        )
        b = scene.balls
        touching += sum(
            np.hypot(b[i].u - b[j].u, b[i].v - b[j].v) < 2.15 * b[i].radius_px
            for i in range(len(b))
            for j in range(i + 1, len(b))
        )
        a, f, n, _ = match(detector.detect(scene.image, scene.depth_mm, scene.K), b)
        tp, fp, fn = tp + a, fp + f, fn + n
    assert touching >= 8  # the scenes really have touching balls
    assert tp / (tp + fp) >= 0.95 and tp / (tp + fn) >= 0.95, (tp, fp, fn)
