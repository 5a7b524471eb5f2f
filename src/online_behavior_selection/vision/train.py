"""`train_vision`: train the vision measurement model from labelled bags (no ROS runtime).

    train_vision --bags views_*.bag --out config/vision/drawer_model.pkl \
        [--task-file config/tasks/drawer.yaml] [--params config/vision/descriptor.yaml]

Reads the bags with rosbags, extracts SIFT descriptors (progress bar), builds the vocabulary,
reports the class balance and the cross-validated accuracy, writes the model and a confusion
matrix PNG next to it (atomic writes).
"""

from __future__ import annotations

import argparse
import datetime
import os
import sys
from collections import Counter
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np
import yaml
from tqdm import tqdm

from ..common.atomic_write import atomic_output
from .bag_io import DEFAULT_IMAGE_TOPIC, DEFAULT_LABEL_TOPIC, ReadReport, read_labelled_images
from .classifier import VisionModel, cross_validated_predictions, fit_vision_model
from .descriptor import (
    DescriptorParams,
    SiftExtractor,
    build_vocabulary,
    image_rejection,
    word_histogram,
)
from .errors import VisionDataError, VisionError

MAX_VOCABULARY_DESCRIPTORS = 100_000  # k-means on a random subset keeps training in seconds


@dataclass
class TrainingReport:
    class_counts: dict
    rejected: Counter  # reason -> images without evidence (not used for training)
    cv_accuracy: float
    cv_per_class: dict
    confusion: np.ndarray  # rows: true class, columns: predicted, in `classes` order
    classes: list


def train_from_images(
    samples: Iterable[tuple[np.ndarray, str]],
    params: DescriptorParams,
    seed: int = 0,
    folds: int = 5,
    min_samples_per_class: int = 10,
    metadata: dict | None = None,
    progress: bool = False,
) -> tuple[VisionModel, TrainingReport]:
    """Fit the model to (BGR image, label) samples and cross-validate it."""
    extractor = SiftExtractor(params)
    descriptor_sets, labels, rejected = [], [], Counter()
    for image, label in tqdm(samples, desc="SIFT", unit="img", disable=not progress):
        reason = image_rejection(image, params)
        descriptors = extractor.descriptors(image) if reason is None else None
        if descriptors is not None and len(descriptors) < params.min_keypoints:
            reason = f"fewer than {params.min_keypoints} SIFT keypoints"
        if reason is not None:
            rejected[reason] += 1
            continue
        descriptor_sets.append(descriptors)
        labels.append(label)
    counts = Counter(labels)
    if len(counts) < 2:
        raise VisionDataError(f"training data: need at least 2 classes, got {dict(counts)}")
    for label, count in sorted(counts.items()):
        if count < max(min_samples_per_class, folds):
            raise VisionDataError(
                f"training data: class {label!r} has {count} usable images, need "
                f"{max(min_samples_per_class, folds)}"
            )
    rng = np.random.default_rng(seed)
    pool = np.concatenate(descriptor_sets)
    if len(pool) > MAX_VOCABULARY_DESCRIPTORS:
        pool = pool[rng.choice(len(pool), MAX_VOCABULARY_DESCRIPTORS, replace=False)]
    vocabulary = build_vocabulary(pool, params.vocabulary_size, seed)
    histograms = np.array([word_histogram(d, vocabulary) for d in descriptor_sets])
    predicted = cross_validated_predictions(histograms, labels, folds, seed)
    classes = sorted(counts)
    index = {c: i for i, c in enumerate(classes)}
    confusion = np.zeros((len(classes), len(classes)), int)
    for truth, guess in zip(labels, predicted, strict=True):
        confusion[index[truth], index[guess]] += 1
    per_class = {c: float(confusion[i, i] / confusion[i].sum()) for c, i in index.items()}
    accuracy = float(np.trace(confusion) / confusion.sum())
    meta = dict(metadata or {})
    meta.update(
        class_counts=dict(sorted(counts.items())),
        cv_accuracy=accuracy,
        cv_per_class=per_class,
        cv_folds=folds,
        seed=seed,
        created_utc=datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
    )
    model = fit_vision_model(histograms, labels, vocabulary, params, seed, meta)
    report = TrainingReport(dict(counts), rejected, accuracy, per_class, confusion, classes)
    return model, report


def write_confusion_png(path: str, report: TrainingReport, title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from sklearn.metrics import ConfusionMatrixDisplay

    fig, ax = plt.subplots(figsize=(1.2 * len(report.classes) + 3, 1.0 * len(report.classes) + 3))
    ConfusionMatrixDisplay(report.confusion, display_labels=report.classes).plot(
        ax=ax, colorbar=False, xticks_rotation=30
    )
    ax.set_title(f"{title}\ncross-validated accuracy {report.cv_accuracy:.3f}")
    fig.tight_layout()
    try:
        # make_parents: --confusion out/models/x.png on a fresh checkout; savefig picks the
        # format by the ending
        with atomic_output(path, suffix=".png", make_parents=True) as tmp:
            fig.savefig(tmp, dpi=100)
    finally:
        plt.close(fig)


def load_descriptor_params(path: str | None) -> DescriptorParams:
    if path is None:
        return DescriptorParams()
    try:
        with open(path) as f:
            values = yaml.safe_load(f) or {}
    except OSError as e:
        raise VisionDataError(f"{path}: cannot read parameters: {e.strerror}") from None
    except yaml.YAMLError as e:
        raise VisionDataError(f"{path}: not YAML: {str(e).splitlines()[0]}") from None
    if not isinstance(values, dict):
        raise VisionDataError(f"{path}: need a mapping of descriptor parameters")
    return DescriptorParams.from_dict(values, path)


def task_vision_classes(path: str) -> list[str]:
    """Vision classes a task file expects: `vision.classes` (as the supervisor reads them), else
    each state's `vision_class` (default: the state's name)."""
    try:
        with open(path) as f:
            task = yaml.safe_load(f)
    except (OSError, yaml.YAMLError) as e:
        raise VisionDataError(f"{path}: cannot read task file: {e}") from None
    vision = task.get("vision") if isinstance(task, dict) else None
    if isinstance(vision, dict) and isinstance(vision.get("classes"), list):
        return [str(c) for c in vision["classes"]]
    states = task.get("states") if isinstance(task, dict) else None
    if not isinstance(states, list) or not states:
        raise VisionDataError(f"{path}: task file has neither vision.classes nor a states list")
    classes = []
    for state in states:
        name = state.get("vision_class", state.get("name")) if isinstance(state, dict) else state
        if str(name) not in classes:
            classes.append(str(name))
    return classes


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="train_vision", description=__doc__.split("\n")[0])
    parser.add_argument("--bags", nargs="+", required=True, help="labelled training bags")
    parser.add_argument("--out", required=True, help="model file to write (.pkl)")
    parser.add_argument("--confusion", help="confusion-matrix PNG (default: <out>.confusion.png)")
    parser.add_argument("--params", help="descriptor parameters YAML (config/vision/*.yaml)")
    parser.add_argument("--image-topic", default=DEFAULT_IMAGE_TOPIC)
    parser.add_argument("--label-topic", default=DEFAULT_LABEL_TOPIC)
    parser.add_argument("--task-file", help="check the classes against this task file")
    parser.add_argument("--folds", type=int, default=5)
    parser.add_argument("--min-samples-per-class", type=int, default=10)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    try:
        params = load_descriptor_params(args.params)
        read = ReadReport()
        samples = (
            (s.image, s.label)
            for s in read_labelled_images(args.bags, args.image_topic, args.label_topic, read)
        )
        metadata = {
            "bags": [os.path.basename(b) for b in args.bags],
            "image_topic": args.image_topic,
        }
        model, report = train_from_images(
            samples, params, args.seed, args.folds, args.min_samples_per_class, metadata, True
        )
        if args.task_file:
            model.check_classes(task_vision_classes(args.task_file), args.task_file)
    except VisionError as e:
        print(f"train_vision: {e}", file=sys.stderr)
        return 1
    print(f"images read: {read.images}, unlabelled: {read.unlabelled}")
    for reason, n in sorted(read.undecodable.items()) + sorted(report.rejected.items()):
        print(f"  skipped {n}: {reason}")
    total = sum(report.class_counts.values())
    print("class balance:")
    for label in report.classes:
        n = report.class_counts[label]
        share, cv = 100.0 * n / total, report.cv_per_class[label]
        print(f"  {label:28s} {n:6d}  {share:5.1f} %   cv {cv:.3f}")
    print(f"cross-validated accuracy ({args.folds} folds): {report.cv_accuracy:.4f}")
    model.save(args.out)
    confusion = args.confusion or os.path.splitext(args.out)[0] + ".confusion.png"
    write_confusion_png(confusion, report, os.path.basename(args.out))
    print(f"wrote {args.out} and {confusion}")
    return 0
