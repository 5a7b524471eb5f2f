#!/usr/bin/env python3
"""Record the vision training views and IBVS goal views of a task in the MuJoCo simulation.

    record_sim_views.py record --task drawer_opening          # bags + goal views
    record_sim_views.py record --task ball_grasping --preview out/preview --limit 3
    record_sim_views.py evaluate --model config/vision/drawer_opening.model \
        --bags out/training/drawer_opening/held_out.bag

`record` renders every view set of config/views/view_sets.yaml for the task (camera placed by
IK on the simulated arm, simulation/view_capture.py) into two labelled training bags (the format
vision/bag_io.py reads: bgr8 images, std_msgs/String labels, camera poses), train.bag and
held_out.bag (other seeds, other poses, other worlds), under out/training/<task>/, and the goal
views (vision/views.py format) into config/views/<task>/<view_id>/. `evaluate` prints the
per-class accuracy of a trained vision model on labelled bags (the held-out check).
"""

from __future__ import annotations

import argparse
import os
import pathlib
import sys

import cv2
import numpy as np
from tqdm import tqdm

REPO = pathlib.Path(__file__).resolve().parents[1]
DEFAULT_VIEW_SETS = REPO / "config" / "views" / "view_sets.yaml"
FRAME_PERIOD_NS = 33_333_333  # 30 Hz bag timestamps
GOAL_WORLD_SEED = 0
# how many poses of a set may be tried per requested view before the set counts as unreachable
MAX_TRIES_PER_VIEW = 3


def world_seed(split_seed, sample_index, views_per_world):
    """Seed of the world (cabinet jitter, ball places) of one sample: new every few views."""
    return split_seed * 100_000 + sample_index // views_per_world


class WorldSession:
    """One seeded World with its ViewCapture; rebuilt when the seed changes."""

    def __init__(self, params, world_task):
        self.params, self.world_task = params, world_task
        self.seed, self.capture = None, None

    def get(self, seed):
        from online_behavior_selection.simulation.view_capture import ViewCapture
        from online_behavior_selection.simulation.world import World

        if seed != self.seed:
            self.close()
            self.capture = ViewCapture(World(self.params, self.world_task, seed=seed))
            self.seed = seed
        return self.capture

    def close(self):
        if self.capture is not None:
            self.capture.close()
            self.capture, self.seed = None, None


def record_split(task_views, params, split, bag_path, limit, preview_dir, bar):
    """Render every set of one split (train | held_out) into one bag; returns class counts."""
    from online_behavior_selection.simulation.view_capture import (
        UnreachableError,
        sample_inflations,
        sample_poses,
    )
    from online_behavior_selection.vision.bag_io import LabelledBagWriter

    session = WorldSession(params, task_views.world_task)
    time_ns = 10**9
    counts, refused = {}, {}  # per class, per view set
    try:
        with LabelledBagWriter(bag_path) as writer:
            for name, s in task_views.view_sets.items():
                label = s.label
                count = s.count if split == "train" else s.held_out_count
                seed = s.seed if split == "train" else s.held_out_seed
                count = min(count, limit) if limit else count
                poses = sample_poses(s, count * MAX_TRIES_PER_VIEW, seed)
                inflations = sample_inflations(s, len(poses), seed)
                done = refused[name] = 0
                for T_front_camera, inflation in zip(poses, inflations, strict=True):
                    if done == count:
                        break
                    seed_k = world_seed(seed, done, task_views.views_per_world)
                    capture = session.get(seed_k)
                    try:
                        view = capture.capture(
                            capture.front_frame_in_base() @ T_front_camera, inflation
                        )
                    except UnreachableError:
                        refused[name] += 1
                        continue
                    writer.write_view(time_ns, label, view.image, view.T_base_camera)
                    if preview_dir and done < 4:
                        png = f"{task_views.task}_{split}_{name}_{done}.png"
                        cv2.imwrite(os.path.join(preview_dir, png), view.image)
                    time_ns += FRAME_PERIOD_NS
                    done += 1
                    bar.update()
                if done < count:
                    raise SystemExit(
                        f"record_sim_views: {task_views.task}.{name}: only {done} of {count} "
                        f"{split} views reachable in {len(poses)} poses (seed {seed})"
                    )
                counts[label] = counts.get(label, 0) + done
    finally:
        session.close()
    return counts, refused


def record_goal_views(task_views, params, views_dir):
    from online_behavior_selection.simulation.view_capture import pose_error
    from online_behavior_selection.vision.views import GoalView, write_goal_view

    session = WorldSession(params, task_views.world_task)
    written = []
    try:
        capture = session.get(GOAL_WORLD_SEED)
        for view_id, name in task_views.goal_views.items():
            s = task_views.view_sets[name]
            T_target = capture.front_frame_in_base() @ s.centre_pose()
            # the goal view with the inflation its IBVS controller runs with (the low end)
            view = capture.capture(T_target, s.hand_inflation[0])
            dp, da = pose_error(view.T_base_camera, T_target)
            goal = GoalView(
                view.image, view.depth_mm, view.K, view.T_base_camera, task_views.task, view_id
            )
            written.append((write_goal_view(str(views_dir), goal), dp, np.degrees(da)))
    finally:
        session.close()
    return written


def cmd_record(args):
    from online_behavior_selection.common.config_check import ConfigError
    from online_behavior_selection.common.world_description import load_world_params
    from online_behavior_selection.simulation.view_capture import UnreachableError, load_view_sets

    try:
        tasks = load_view_sets(args.view_sets)
        params = load_world_params(args.world) if args.world else load_world_params()
    except ConfigError as exc:
        raise SystemExit(f"record_sim_views: {exc}") from None
    if args.task not in tasks:
        raise SystemExit(
            f"record_sim_views: {args.view_sets}: no task '{args.task}' (has {sorted(tasks)})"
        )
    task_views = tasks[args.task]
    out_dir = pathlib.Path(args.out_dir or REPO / "out" / "training" / args.task)
    views_dir = pathlib.Path(args.views_dir or REPO / "config" / "views" / args.task)
    if args.preview:
        os.makedirs(args.preview, exist_ok=True)
    if not args.no_goal_views:
        try:
            for path, dp, da in record_goal_views(task_views, params, views_dir):
                print(f"goal view {path}: IK error {1000 * dp:.2f} mm, {da:.3f} deg")
                if args.preview:
                    image = cv2.imread(os.path.join(path, "color.png"))
                    name = f"{args.task}_goal_{os.path.basename(path)}.png"
                    cv2.imwrite(os.path.join(args.preview, name), image)
        except UnreachableError as exc:
            raise SystemExit(f"record_sim_views: goal view of {args.task}: {exc}") from None
    if args.no_bags:
        return 0
    out_dir.mkdir(parents=True, exist_ok=True)
    splits = [("train", out_dir / "train.bag"), ("held_out", out_dir / "held_out.bag")]
    for split, bag in splits:
        sets = task_views.view_sets.values()
        total = sum(s.count if split == "train" else s.held_out_count for s in sets)
        if args.limit:
            total = sum(
                min(args.limit, s.count if split == "train" else s.held_out_count) for s in sets
            )
        with tqdm(total=total, desc=f"{args.task} {split}", unit="view") as bar:
            counts, refused = record_split(
                task_views, params, split, str(bag), args.limit, args.preview, bar
            )
        print(f"wrote {bag}: {counts} (unreachable poses skipped: {refused})")
    return 0


def cmd_evaluate(args):
    from online_behavior_selection.vision.bag_io import read_labelled_images
    from online_behavior_selection.vision.classifier import VisionModel
    from online_behavior_selection.vision.errors import VisionError

    try:
        model = VisionModel.load(args.model)
        classes = list(model.classes)
        confusion = np.zeros((len(classes), len(classes)), int)
        no_evidence = 0
        for sample in tqdm(read_labelled_images(args.bags), desc="evaluate", unit="img"):
            if sample.label not in classes:
                raise SystemExit(
                    f"record_sim_views: {sample.bag}: label '{sample.label}' is not a class "
                    f"of {args.model} {classes}"
                )
            log_p = model.predict_log_proba(sample.image)
            if log_p is None:
                no_evidence += 1
                continue
            confusion[classes.index(sample.label), int(np.argmax(log_p))] += 1
    except VisionError as exc:
        raise SystemExit(f"record_sim_views: {exc}") from None
    print(f"{args.model} on {[os.path.basename(b) for b in args.bags]}:")
    for i, c in enumerate(classes):
        n = confusion[i].sum()
        print(f"  {c:24s} {n:5d} images  accuracy {confusion[i, i] / max(n, 1):.3f}")
    total = confusion.sum()
    print(
        f"  overall accuracy {np.trace(confusion) / max(total, 1):.4f}; no evidence {no_evidence}"
    )
    print("  confusion (rows true, columns predicted):", classes)
    for row in confusion:
        print("   ", row.tolist())
    return 0


def main(argv=None):
    parser = argparse.ArgumentParser(prog="record_sim_views", description=__doc__.split("\n")[0])
    sub = parser.add_subparsers(dest="command", required=True)
    rec = sub.add_parser("record", help="render training bags and goal views of a task")
    rec.add_argument("--task", required=True, help="drawer_opening | ball_grasping")
    rec.add_argument("--view-sets", default=str(DEFAULT_VIEW_SETS))
    rec.add_argument("--world", help="world parameters (default config/sim/world.yaml)")
    rec.add_argument("--out-dir", help="bag directory (default out/training/<task>)")
    rec.add_argument("--views-dir", help="goal views directory (default config/views/<task>)")
    rec.add_argument("--limit", type=int, default=0, help="at most this many views per set")
    rec.add_argument("--preview", help="also save the first views of each set as PNGs here")
    rec.add_argument("--no-goal-views", action="store_true")
    rec.add_argument("--no-bags", action="store_true")
    ev = sub.add_parser("evaluate", help="per-class accuracy of a vision model on bags")
    ev.add_argument("--model", required=True)
    ev.add_argument("--bags", nargs="+", required=True)
    args = parser.parse_args(argv)
    return cmd_record(args) if args.command == "record" else cmd_evaluate(args)


if __name__ == "__main__":
    sys.exit(main())
