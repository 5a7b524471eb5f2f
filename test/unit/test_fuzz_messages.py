"""Fuzzing the message-facing pure cores with hypothesis (fixed budget, derandomised for CI).

Random and malformed sensor_msgs/Image (+ the supervisor's vision model), Image/depth/
camera_info into the ball detector, joint velocity commands into the simulated driver, and
JointState/Wrench/pose streams into the safety monitor: never an exception other than the
documented rejection, never NaN or Inf out, every rejection counted. (Task files and the
wrench/pose stream into the supervisor core: test/unit/supervisor/test_fuzz.py. The C++ core:
test/unit/cpp/test_fuzz_core.cpp. The running nodes: test/rostest/fuzz_nodes.test.)
"""

import math
import pathlib

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from online_behavior_selection.safety.envelope import (
    KINDS,
    SafetyMonitor,
    joint_limits_from_urdf,
    load_envelope,
)
from online_behavior_selection.simulation.driver_rules import DriverRules
from online_behavior_selection.vision.ball_detector import BallDetector, load_histogram

ROOT = pathlib.Path(__file__).resolve().parents[2]
FUZZ = settings(
    max_examples=150,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
floats = st.floats(allow_nan=True, allow_infinity=True, width=64)
ENCODINGS = ["bgr8", "rgb8", "bgra8", "rgba8", "mono8", "16UC1", "32FC1", "yuv422", "", "BGR8"]


class FakeImage:
    """The fields of sensor_msgs/Image the cores read (no ROS needed)."""

    def __init__(self, encoding, width, height, step, data):
        self.encoding, self.width, self.height, self.step, self.data = (
            encoding,
            width,
            height,
            step,
            data,
        )


@st.composite
def images(draw):
    encoding = draw(st.sampled_from(ENCODINGS))
    width = draw(st.integers(0, 48))
    height = draw(st.integers(0, 48))
    channels = {"bgr8": 3, "rgb8": 3, "bgra8": 4, "rgba8": 4, "mono8": 1}.get(encoding, 2)
    step = draw(st.one_of(st.just(width * channels), st.integers(0, 4 * 48 + 8)))
    size = draw(st.one_of(st.just(step * height), st.integers(0, step * height + 16)))
    data = draw(st.binary(min_size=size, max_size=size))
    return FakeImage(encoding, width, height, step, data)


@pytest.fixture(scope="module")
def vision_model():
    from online_behavior_selection.vision.classifier import VisionModel

    return VisionModel.load(str(ROOT / "config" / "vision" / "drawer_opening.pkl"))


@FUZZ
@given(msg=images())
def test_any_image_message_is_converted_or_refused_with_a_reason(msg):
    from online_behavior_selection.supervisor.node import image_to_bgr

    img, problem = image_to_bgr(msg)
    if img is None:
        assert isinstance(problem, str) and problem
    else:
        assert problem is None
        assert img.dtype == np.uint8 and img.shape == (msg.height, msg.width, 3)


@FUZZ
@given(msg=images())
def test_the_shared_image_decoder_converts_any_image_message_or_names_why_not(msg):
    from online_behavior_selection.common.images import ImageError, image_to_bgr

    try:
        img = image_to_bgr(msg)
    except ImageError as e:
        assert str(e) and "\n" not in str(e)
    else:
        assert img.dtype == np.uint8 and img.shape == (msg.height, msg.width, 3)


@settings(max_examples=40, deadline=None, derandomize=True)
@given(
    seed=st.integers(0, 2**31 - 1),
    height=st.integers(1, 120),
    width=st.integers(1, 160),
    pattern=st.sampled_from(["noise", "flat", "stripes"]),
)
def test_vision_evidence_of_any_image_is_a_distribution_or_none(
    vision_model, seed, height, width, pattern
):
    rng = np.random.default_rng(seed)
    if pattern == "noise":
        img = rng.integers(0, 256, size=(height, width, 3), dtype=np.uint8)
    elif pattern == "flat":
        img = np.full((height, width, 3), int(rng.integers(0, 256)), np.uint8)
    else:
        img = np.zeros((height, width, 3), np.uint8)
        img[:, ::4] = 255
    log_proba = vision_model.predict_log_proba(img)
    if log_proba is not None:
        assert np.all(np.isfinite(log_proba))
        assert math.isclose(float(np.exp(log_proba).sum()), 1.0, rel_tol=1e-9)


@pytest.fixture(scope="module")
def ball_detector():
    return BallDetector(load_histogram(str(ROOT / "config" / "vision" / "ball_histogram.npz")))


@FUZZ
@given(
    seed=st.integers(0, 2**31 - 1),
    shape=st.tuples(st.integers(0, 64), st.integers(0, 64)),
    depth_kind=st.sampled_from(["none", "mm", "m", "wrong_shape", "nan"]),
    K=st.lists(floats, min_size=9, max_size=9),
    good_K=st.booleans(),
)
def test_ball_detector_takes_any_image_depth_and_camera_info(
    ball_detector, seed, shape, depth_kind, K, good_K
):
    rng = np.random.default_rng(seed)
    h, w = shape
    image = rng.integers(0, 256, size=(h, w, 3), dtype=np.uint8)
    depth = {
        "none": None,
        "mm": rng.integers(0, 3000, size=(h, w), dtype=np.uint16),
        "m": rng.uniform(0, 3, size=(h, w)).astype(np.float32),
        "wrong_shape": np.zeros((h + 1, w), np.uint16),
        "nan": np.full((h, w), np.nan, np.float32),
    }[depth_kind]
    K = (
        np.array([[300.0, 0, w / 2], [0, 300.0, h / 2], [0, 0, 1]])
        if good_K
        else np.reshape(K, (3, 3))
    )
    balls = ball_detector.detect(image, depth, K)
    if balls is None:
        assert isinstance(ball_detector.last_rejection, str) and ball_detector.last_rejection
        return
    for b in balls:
        assert math.isfinite(b.u) and math.isfinite(b.v) and math.isfinite(b.radius_px)
        assert b.radius_px > 0


@FUZZ
@given(
    commands=st.lists(
        st.tuples(
            st.floats(0.0, 0.01),
            st.lists(floats, min_size=0, max_size=9),
        ),
        min_size=1,
        max_size=60,
    )
)
def test_driver_takes_any_velocity_command_stream(commands):
    rules = DriverRules(7, velocity_limit=1.5, move_speed=0.5, q_initial=np.zeros(7))
    t, q = 0.0, np.zeros(7)
    refused = 0
    for dt, velocities in commands:
        t += dt
        refused += rules.joint_velocity(t, q, velocities) is not None
        q_ref, qd_ref, _free = rules.reference(t, q, 0.002)
        assert np.all(np.isfinite(q_ref)) and np.all(np.isfinite(qd_ref))
        assert np.all(np.abs(qd_ref) <= 1.5)
        q = q_ref
    assert rules.counts["bad_length"] + rules.counts["not_finite"] == refused


JOINTS = [f"wam_j{i}" for i in range(1, 8)]


@FUZZ
@given(
    samples=st.lists(
        st.tuples(
            st.sampled_from(["command", "joints", "pose", "wrench"]),
            st.floats(-1.0, 100.0),
            st.lists(floats, min_size=0, max_size=8),
            st.booleans(),
        ),
        max_size=80,
    )
)
def test_safety_monitor_takes_any_stream(samples):
    m = SafetyMonitor(
        load_envelope(ROOT / "config" / "safety.yaml"),
        joint_limits_from_urdf((ROOT / "urdf" / "wam7_softhand.urdf").read_text(), JOINTS),
    )
    for kind, t, values, shuffled_names in samples:
        if kind == "command":
            m.on_command(t, values)
        elif kind == "joints":
            names = list(reversed(JOINTS)) if shuffled_names else JOINTS[: len(values)]
            m.on_joint_positions(t, names, values)
        elif kind == "pose":
            m.on_tool_position(t, values)
        else:
            m.on_wrench(t, values)
    assert set(m.counts) == set(KINDS)
    assert all(n >= 0 for n in m.counts.values()) and all(n >= 0 for n in m.rejected.values())
    assert not any(math.isnan(v) for v in m.worst.values())
    assert not any(math.isnan(v) for v in m.peak.values())
