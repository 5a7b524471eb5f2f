"""The vision measurement model: bag-of-SIFT histogram -> RBF SVM (C = 1) with probability
outputs, used by the supervisor as a discriminative likelihood (paper Sec. III-B).

Model file: one pickle file holding two objects in sequence, a header of plain Python types
(format version, library versions, classes, preprocessing, training metadata) and then the
payload (vocabulary array and the scikit-learn SVC). The header is read and checked first, so an
incompatible file is refused with a clear message before any scikit-learn object is unpickled.
Pickle executes code on load: load only model files you trust (your own training output).
"""

from __future__ import annotations

import datetime
import pickle
import platform
from collections.abc import Sequence
from dataclasses import asdict

import cv2
import numpy as np
import sklearn
from sklearn.model_selection import StratifiedKFold, cross_val_predict
from sklearn.svm import SVC

from ..common.atomic_write import atomic_output
from .descriptor import DescriptorParams, SiftExtractor, image_rejection, word_histogram
from .errors import VisionError

MODEL_MAGIC = "online_behavior_selection/vision_model"
MODEL_FORMAT_VERSION = 1
# Vision probabilities are floored so one confidently wrong frame cannot zero a state's belief.
PROBABILITY_FLOOR = 1e-3


class VisionModelError(VisionError):
    """A model file is missing, corrupt or incompatible, or its classes do not match a task."""


def library_versions() -> dict:
    return {
        "sklearn": sklearn.__version__,
        "numpy": np.__version__,
        "cv2": cv2.__version__,
        "python": platform.python_version(),
    }


def _major_minor(version: str) -> tuple[str, ...]:
    return tuple(version.split(".")[:2])


def make_svm(seed: int) -> SVC:
    """The paper's classifier: RBF kernel, C = 1, with Platt-scaled probability outputs."""
    return SVC(kernel="rbf", C=1.0, gamma="scale", probability=True, random_state=seed)


class VisionModel:
    """Vocabulary + SVM + class names + preprocessing; the supervisor's vision likelihood."""

    def __init__(
        self,
        vocabulary: np.ndarray,
        svm: SVC,
        params: DescriptorParams,
        metadata: dict | None = None,
    ):
        self.vocabulary = np.ascontiguousarray(vocabulary, np.float32)
        self.svm = svm
        self.params = params
        self.metadata = dict(metadata or {})
        self.classes: list[str] = [str(c) for c in svm.classes_]
        self.last_rejection: str | None = None
        self._extractor = SiftExtractor(params)

    # --- run time ----------------------------------------------------------------------------
    def histogram(self, image: np.ndarray) -> np.ndarray | None:
        """Word histogram of an image, or None (with last_rejection set) when it is no evidence."""
        reason = image_rejection(image, self.params)
        if reason is not None:
            self.last_rejection = reason
            return None
        descriptors = self._extractor.descriptors(np.ascontiguousarray(image))
        if len(descriptors) < self.params.min_keypoints:
            self.last_rejection = (
                f"{len(descriptors)} SIFT keypoints (need {self.params.min_keypoints})"
            )
            return None
        self.last_rejection = None
        return word_histogram(descriptors, self.vocabulary)

    def predict_log_proba(self, image: np.ndarray) -> np.ndarray | None:
        """Log-probabilities over `classes` for one BGR image, or None when there is no evidence."""
        histogram = self.histogram(image)
        if histogram is None:
            return None
        return self.log_proba_of_histograms(histogram[None, :])[0]

    def log_proba_of_histograms(self, histograms: np.ndarray) -> np.ndarray:
        proba = np.maximum(self.svm.predict_proba(histograms), PROBABILITY_FLOOR)
        proba /= proba.sum(axis=1, keepdims=True)
        return np.log(proba)

    def check_classes(self, expected: Sequence[str], source: str) -> None:
        """Refuse a model whose classes differ from those a task file (`source`) expects."""
        missing = sorted(set(expected) - set(self.classes))
        extra = sorted(set(self.classes) - set(expected))
        if missing or extra:
            raise VisionModelError(
                f"{source}: vision model classes do not match the task"
                f" (missing from model: {missing}, not in task: {extra},"
                f" model file: {self.metadata.get('path', '?')})"
            )

    # --- file --------------------------------------------------------------------------------
    def save(self, path: str) -> None:
        """Write the model atomically (common/atomic_write.py)."""
        header = {
            "magic": MODEL_MAGIC,
            "format_version": MODEL_FORMAT_VERSION,
            "versions": library_versions(),
            "created_utc": self.metadata.get(
                "created_utc", datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds")
            ),
            "classes": list(self.classes),
            "descriptor_params": asdict(self.params),
            "metadata": {k: v for k, v in self.metadata.items() if k != "path"},
        }
        payload = {"vocabulary": self.vocabulary, "svm": self.svm}
        with atomic_output(path) as tmp, open(tmp, "wb") as f:
            pickle.dump(header, f, protocol=pickle.HIGHEST_PROTOCOL)
            pickle.dump(payload, f, protocol=pickle.HIGHEST_PROTOCOL)

    @classmethod
    def load(cls, path: str) -> VisionModel:
        try:
            f = open(path, "rb")
        except OSError as e:
            raise VisionModelError(f"{path}: cannot open vision model: {e.strerror}") from None
        with f:
            header = _load_part(f, path, "header")
            _check_header(header, path)
            payload = _load_part(f, path, "payload")
        if not isinstance(payload, dict) or not {"vocabulary", "svm"} <= set(payload):
            raise VisionModelError(f"{path}: corrupt vision model: payload lacks vocabulary/svm")
        vocabulary, svm = payload["vocabulary"], payload["svm"]
        if not isinstance(svm, SVC) or not hasattr(svm, "classes_"):
            raise VisionModelError(f"{path}: corrupt vision model: svm is not a fitted SVC")
        if not getattr(svm, "probability", False):
            raise VisionModelError(f"{path}: vision model SVM was trained without probabilities")
        try:
            params = DescriptorParams.from_dict(header["descriptor_params"], f"{path}")
        except VisionError as e:
            raise VisionModelError(f"corrupt vision model: {e}") from None
        if (
            not isinstance(vocabulary, np.ndarray)
            or vocabulary.ndim != 2
            or vocabulary.shape[1] != 128
            or vocabulary.shape[0] != params.vocabulary_size
            or svm.n_features_in_ != vocabulary.shape[0]
        ):
            raise VisionModelError(
                f"{path}: corrupt vision model: vocabulary shape "
                f"{getattr(vocabulary, 'shape', None)} does not fit the SVM/parameters"
            )
        if [str(c) for c in svm.classes_] != list(header["classes"]):
            raise VisionModelError(f"{path}: corrupt vision model: header and SVM classes differ")
        metadata = dict(header.get("metadata", {}))
        metadata.update(
            path=path, created_utc=header.get("created_utc"), trained_with=header["versions"]
        )
        return cls(vocabulary, svm, params, metadata)


def _load_part(f, path: str, part: str):
    try:
        return pickle.load(f)
    except Exception as e:  # any unpickling failure means the file is not a usable model
        raise VisionModelError(
            f"{path}: corrupt or foreign vision model ({part}: {type(e).__name__}: {e})"
        ) from None


def _check_header(header, path: str) -> None:
    if not isinstance(header, dict) or header.get("magic") != MODEL_MAGIC:
        raise VisionModelError(f"{path}: not a vision model file (no '{MODEL_MAGIC}' header)")
    version = header.get("format_version")
    if version != MODEL_FORMAT_VERSION:
        raise VisionModelError(
            f"{path}: vision model format version {version!r}, this code reads "
            f"{MODEL_FORMAT_VERSION}: retrain with train_vision"
        )
    for key in ("versions", "classes", "descriptor_params"):
        if key not in header:
            raise VisionModelError(f"{path}: corrupt vision model: header lacks '{key}'")
    trained = str(header["versions"].get("sklearn", "?"))
    if _major_minor(trained) != _major_minor(sklearn.__version__):
        raise VisionModelError(
            f"{path}: vision model made with scikit-learn {trained}, running "
            f"{sklearn.__version__} (major.minor must match): retrain with train_vision"
        )


# --- training ----------------------------------------------------------------------------------
def fit_vision_model(
    histograms: np.ndarray,
    labels: Sequence[str],
    vocabulary: np.ndarray,
    params: DescriptorParams,
    seed: int = 0,
    metadata: dict | None = None,
) -> VisionModel:
    svm = make_svm(seed)
    svm.fit(np.asarray(histograms), np.asarray(labels))
    return VisionModel(vocabulary, svm, params, metadata)


def cross_validated_predictions(
    histograms: np.ndarray, labels: Sequence[str], folds: int, seed: int = 0
) -> np.ndarray:
    """Out-of-fold class predictions (stratified k-fold) of the same SVM, for accuracy reports.

    The vocabulary is shared across folds: k-means sees no labels, so the leak is small.
    """
    splitter = StratifiedKFold(n_splits=folds, shuffle=True, random_state=seed)
    return cross_val_predict(
        make_svm(seed), np.asarray(histograms), np.asarray(labels), cv=splitter
    )
