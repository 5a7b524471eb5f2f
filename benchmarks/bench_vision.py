#!/usr/bin/env python3
"""Vision throughput on one core (a benchmark that prints figures, not a test).

1. vision likelihoods/s: VisionModel.predict_log_proba (SIFT at the model's scale, word
   histogram, SVM probabilities) on held-out 640x480 views of the synthetic drawer scene, with
   the model trained on other views with config/vision/descriptor.yaml;
2. ball detections/s: BallDetector.detect (back-projection .. 3-D centres) on rendered 640x480
   top-down scenes with aligned depth, with the shipped histogram and parameters.

Usage (after `source tools/env.sh`):
    python benchmarks/bench_vision.py [--frames 200]
    python benchmarks/bench_vision.py --model M.pkl --bags held_out.bag   # e.g. simulator views
With --model/--bags, (1) times that model on the bags' images instead (and reports accuracy).
One core: OpenCV and BLAS are limited to one thread and the process is pinned to one CPU.
"""

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse  # noqa: E402
import itertools  # noqa: E402
import pathlib  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402

import cv2  # noqa: E402
import numpy as np  # noqa: E402
import yaml  # noqa: E402

REPO = pathlib.Path(__file__).resolve().parents[1]
TARGET_PER_S = 30.0


def percentiles(times_s):
    ms = np.asarray(times_s) * 1000.0
    return f"median {np.median(ms):5.1f} ms, p95 {np.percentile(ms, 95):5.1f} ms"


def bench_likelihoods(frames: int):
    from online_behavior_selection.vision.synthetic import PlaneSceneRenderer, drawer_scene_texture
    from online_behavior_selection.vision.train import load_descriptor_params, train_from_images
    from online_behavior_selection.vision.view_sets import load_task_views, sample_poses

    params = load_descriptor_params(str(REPO / "config/vision/descriptor.yaml"))
    task = load_task_views(REPO / "config/vision/synthetic_drawer_views.yaml", "drawer_opening")
    view_sets = list(task.view_sets.values())
    texture, metres_per_px = drawer_scene_texture()
    render = PlaneSceneRenderer(texture, metres_per_px)

    def views(seed, per_set):
        rng = np.random.default_rng(seed)
        return [
            (render(T, rng), s.label)
            for s in view_sets
            for T in sample_poses(s, per_set, s.seed * 1000 + seed)
        ]

    t0 = time.perf_counter()
    model, report = train_from_images(views(1, 40), params, folds=3)
    train_s = time.perf_counter() - t0
    test = views(2, max(1, frames // len(view_sets)))
    model.predict_log_proba(test[0][0])  # warm-up
    times, correct = [], 0
    for image, label in test:
        t = time.perf_counter()
        log_p = model.predict_log_proba(image)
        times.append(time.perf_counter() - t)
        correct += log_p is not None and model.classes[int(np.argmax(log_p))] == label
    rate = len(times) / sum(times)
    print(
        f"vision likelihoods: {rate:6.1f} /s on one core ({percentiles(times)}), "
        f"{len(times)} frames 640x480, scale {params.image_scale}, <= {params.max_keypoints} "
        f"keypoints, {params.vocabulary_size} words; held-out accuracy {correct / len(test):.3f}"
        f" (training {train_s:.0f} s, cv {report.cv_accuracy:.3f})"
    )
    return rate


def bench_likelihoods_on_bags(model_path: str, bags: list, frames: int):
    from online_behavior_selection.vision.bag_io import read_labelled_images
    from online_behavior_selection.vision.classifier import VisionModel

    model = VisionModel.load(model_path)
    samples = [(s.image, s.label) for s in itertools.islice(read_labelled_images(bags), frames)]
    model.predict_log_proba(samples[0][0])  # warm-up
    times, correct = [], 0
    for image, label in samples:
        t = time.perf_counter()
        log_p = model.predict_log_proba(image)
        times.append(time.perf_counter() - t)
        correct += log_p is not None and model.classes[int(np.argmax(log_p))] == label
    rate = len(times) / sum(times)
    p = model.params
    print(
        f"vision likelihoods: {rate:6.1f} /s on one core ({percentiles(times)}), "
        f"{len(times)} frames of {[os.path.basename(b) for b in bags]}, scale {p.image_scale}, "
        f"<= {p.max_keypoints} keypoints, {p.vocabulary_size} words; accuracy "
        f"{correct / len(samples):.3f}"
    )
    return rate


def bench_detections(frames: int):
    from online_behavior_selection.vision.ball_detector import (
        BallDetector,
        BallDetectorParams,
        load_histogram,
    )
    from online_behavior_selection.vision.synthetic import render_ball_scene

    with open(REPO / "config/vision/ball_detector.yaml") as f:
        params = BallDetectorParams.from_dict(yaml.safe_load(f), "ball_detector.yaml")
    detector = BallDetector(load_histogram(str(REPO / "config/vision/ball_histogram.npz")), params)
    scenes = [render_ball_scene(np.random.default_rng(5000 + i)) for i in range(min(frames, 50))]
    detector.detect(scenes[0].image, scenes[0].depth_mm, scenes[0].K)  # warm-up
    times, found, truth = [], 0, 0
    for i in range(frames):
        scene = scenes[i % len(scenes)]
        t = time.perf_counter()
        balls = detector.detect(scene.image, scene.depth_mm, scene.K)
        times.append(time.perf_counter() - t)
        found += len(balls)
        truth += sum(b.visible_fraction >= 0.5 for b in scene.balls)
    rate = len(times) / sum(times)
    print(
        f"ball detections:    {rate:6.1f} /s on one core ({percentiles(times)}), "
        f"{len(times)} frames 640x480 with depth; {found} balls found, {truth} at least half "
        f"visible"
    )
    return rate


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--frames", type=int, default=200)
    parser.add_argument("--model", help="time this vision model ...")
    parser.add_argument("--bags", nargs="+", help="... on these labelled bags' images")
    args = parser.parse_args()
    if bool(args.model) != bool(args.bags):
        parser.error("--model and --bags go together")
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})
    cv2.setNumThreads(1)
    if args.model:
        likelihoods = bench_likelihoods_on_bags(args.model, args.bags, args.frames)
    else:
        likelihoods = bench_likelihoods(args.frames)
    rates = [likelihoods, bench_detections(args.frames)]
    ok = all(r >= TARGET_PER_S for r in rates)
    print(f"target >= {TARGET_PER_S:.0f}/s each: {'met' if ok else 'NOT met'}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
