"""Vision measurement model: held-out accuracy per class, model file round trip, refusals, and
no evidence from unusable images."""

import pickle

import cv2
import numpy as np
import pytest
import sklearn
from vision_synthetic_views import CLASSES, labelled_views

from online_behavior_selection.vision import classifier
from online_behavior_selection.vision.classifier import VisionModel, VisionModelError
from online_behavior_selection.vision.descriptor import DescriptorParams
from online_behavior_selection.vision.train import train_from_images

PARAMS = DescriptorParams(vocabulary_size=120, expected_width=640, expected_height=480)


@pytest.fixture(scope="module")
def trained():
    model, report = train_from_images(labelled_views(seed=1, per_class=30), PARAMS, folds=5)
    return model, report


@pytest.fixture(scope="module")
def held_out():
    return labelled_views(seed=2, per_class=20)  # other poses, lighting and noise than training


def test_held_out_accuracy_per_class_at_least_95_percent(trained, held_out):
    model, _ = trained
    hits = {c: [] for c in CLASSES}
    for image, label in held_out:
        log_p = model.predict_log_proba(image)
        assert log_p is not None, model.last_rejection
        hits[label].append(model.classes[int(np.argmax(log_p))] == label)
    accuracy = {c: float(np.mean(h)) for c, h in hits.items()}
    assert all(a >= 0.95 for a in accuracy.values()), accuracy


def test_log_probabilities_are_normalised_and_finite(trained, held_out):
    model, _ = trained
    log_p = model.predict_log_proba(held_out[0][0])
    assert log_p.shape == (len(model.classes),)
    assert np.all(np.isfinite(log_p))
    assert np.exp(log_p).sum() == pytest.approx(1.0, abs=1e-9)
    assert np.exp(log_p).min() >= classifier.PROBABILITY_FLOOR * 0.99


def test_training_report_counts_and_cross_validation(trained):
    model, report = trained
    assert report.class_counts == {c: 30 for c in CLASSES}
    assert report.cv_accuracy >= 0.95
    assert model.classes == CLASSES
    assert model.metadata["class_counts"] == {c: 30 for c in CLASSES}


def test_model_file_round_trip(trained, held_out, tmp_path):
    model, _ = trained
    path = str(tmp_path / "model.pkl")
    model.save(path)
    loaded = VisionModel.load(path)
    assert loaded.classes == model.classes
    assert loaded.params == model.params
    assert loaded.metadata["trained_with"]["sklearn"] == sklearn.__version__
    assert loaded.metadata["class_counts"] == model.metadata["class_counts"]
    for image, _ in held_out[::10]:
        np.testing.assert_allclose(loaded.predict_log_proba(image), model.predict_log_proba(image))
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no temp file left


def _rewrite_header(src, dst, **changes):
    with open(src, "rb") as f:
        header, payload = pickle.load(f), pickle.load(f)
    for key, value in changes.items():
        if key == "sklearn":
            header["versions"]["sklearn"] = value
        else:
            header[key] = value
    with open(dst, "wb") as f:
        pickle.dump(header, f)
        pickle.dump(payload, f)


def test_refuses_incompatible_sklearn_version(trained, tmp_path):
    model, _ = trained
    model.save(str(tmp_path / "m.pkl"))
    _rewrite_header(tmp_path / "m.pkl", tmp_path / "old.pkl", sklearn="0.24.2")
    with pytest.raises(VisionModelError, match=r"old\.pkl.*scikit-learn 0\.24\.2.*running"):
        VisionModel.load(str(tmp_path / "old.pkl"))


def test_refuses_other_format_version(trained, tmp_path):
    model, _ = trained
    model.save(str(tmp_path / "m.pkl"))
    _rewrite_header(tmp_path / "m.pkl", tmp_path / "v9.pkl", format_version=9)
    with pytest.raises(VisionModelError, match=r"v9\.pkl: vision model format version 9"):
        VisionModel.load(str(tmp_path / "v9.pkl"))


def test_refuses_corrupt_truncated_foreign_and_missing_files(trained, tmp_path):
    model, _ = trained
    path = tmp_path / "m.pkl"
    model.save(str(path))
    data = path.read_bytes()
    (tmp_path / "truncated.pkl").write_bytes(data[: len(data) // 2])
    (tmp_path / "garbage.pkl").write_bytes(b"\x00not a model at all" * 10)
    with open(tmp_path / "foreign.pkl", "wb") as f:
        pickle.dump({"some": "dict"}, f)
    with pytest.raises(VisionModelError, match=r"truncated\.pkl: corrupt"):
        VisionModel.load(str(tmp_path / "truncated.pkl"))
    with pytest.raises(VisionModelError, match=r"garbage\.pkl: corrupt or foreign"):
        VisionModel.load(str(tmp_path / "garbage.pkl"))
    with pytest.raises(VisionModelError, match=r"foreign\.pkl: not a vision model file"):
        VisionModel.load(str(tmp_path / "foreign.pkl"))
    with pytest.raises(VisionModelError, match=r"missing\.pkl: cannot open"):
        VisionModel.load(str(tmp_path / "missing.pkl"))


def test_refuses_payload_inconsistent_with_header(trained, tmp_path):
    model, _ = trained
    model.save(str(tmp_path / "m.pkl"))
    _rewrite_header(tmp_path / "m.pkl", tmp_path / "cls.pkl", classes=["a", "b", "c"])
    with pytest.raises(VisionModelError, match="header and SVM classes differ"):
        VisionModel.load(str(tmp_path / "cls.pkl"))


def test_check_classes_names_missing_extra_and_task_file(trained):
    model, _ = trained
    model.check_classes(list(reversed(CLASSES)), "drawer.yaml")  # order does not matter
    with pytest.raises(VisionModelError) as error:
        model.check_classes(["drawer_far", "pregrasp_view", "handle_grasped"], "tasks/drawer.yaml")
    message = str(error.value)
    assert "tasks/drawer.yaml" in message
    assert "missing from model: ['handle_grasped']" in message
    assert "not in task: ['front_plate_view']" in message


@pytest.mark.parametrize(
    "image, reason",
    [
        (np.zeros((0, 0, 3), np.uint8), "empty"),
        (np.zeros((480, 640), np.uint8), "shape"),
        (np.zeros((480, 640, 3), np.float32), "dtype"),
        (np.zeros((240, 320, 3), np.uint8), "wrong size"),
        (None, "not an image"),
    ],
)
def test_unusable_images_give_no_evidence_with_a_reason(trained, image, reason):
    model, _ = trained
    assert model.predict_log_proba(image) is None
    assert reason in model.last_rejection


def test_image_without_keypoints_gives_no_evidence_not_a_class(trained, held_out):
    model, _ = trained
    flat = np.full((480, 640, 3), 128, np.uint8)
    assert model.predict_log_proba(flat) is None
    assert "SIFT keypoints" in model.last_rejection
    blurred = cv2.GaussianBlur(held_out[0][0], (0, 0), 40)  # defocused: no structure left
    assert model.predict_log_proba(blurred) is None
    assert model.predict_log_proba(held_out[0][0]) is not None
    assert model.last_rejection is None
