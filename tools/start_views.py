#!/usr/bin/env python3
"""How the shipped vision model reads each seeded episode's start view (no ROS).

  tools/start_views.py [--task ball_grasping] [--seeds 1 12] [--model PKL]

For every world seed: the jittered start pose of the simulator's World (the pose the episode
starts in, before any controller runs), its tool approach angle below horizontal (what the
ground-truth phase is judged by), the wrist-camera render and the model's class probabilities.
Run with the package's interpreter (`source tools/env.sh`; MUJOCO_GL=egl renders headless).
"""

import argparse
import pathlib

import cv2
import mujoco
import numpy as np

from online_behavior_selection.common.world_description import load_world_params
from online_behavior_selection.simulation.camera import CameraRenderer
from online_behavior_selection.simulation.ground_truth import approach_below_horizontal_deg
from online_behavior_selection.simulation.view_capture import WORLD_TASKS
from online_behavior_selection.simulation.world import World
from online_behavior_selection.vision.classifier import VisionModel

REPO = pathlib.Path(__file__).resolve().parents[1]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--task", default="ball_grasping", choices=sorted(WORLD_TASKS))
    ap.add_argument("--seeds", type=int, nargs=2, default=(1, 12), metavar=("FIRST", "LAST"))
    ap.add_argument("--model", help="default config/vision/<task>.pkl")
    ap.add_argument("--world", default=str(REPO / "config/sim/world.yaml"))
    a = ap.parse_args()
    model = VisionModel.load(a.model or str(REPO / "config/vision" / f"{a.task}.pkl"))
    params = load_world_params(a.world)
    print("seed  approach  " + "  ".join(f"{c:>10}" for c in model.classes) + "  read as")
    for seed in range(a.seeds[0], a.seeds[1] + 1):
        world = World(params, WORLD_TASKS[a.task], seed)
        mujoco.mj_forward(world.model, world.data)
        below = approach_below_horizontal_deg(world)
        renderer = CameraRenderer(world.model, params.camera)
        try:
            rgb, _ = renderer.render(world.data.qpos)
        finally:
            renderer.close()  # an unclosed renderer blanks the next one's GL output
        log_p = model.predict_log_proba(cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR))
        if log_p is None:
            print(f"{seed:4d}  {below:6.1f}°  (no SIFT evidence)")
            continue
        p = np.exp(log_p)
        cells = "  ".join(f"{v:10.3f}" for v in p)
        print(f"{seed:4d}  {below:6.1f}°  {cells}  {model.classes[int(np.argmax(p))]}")


if __name__ == "__main__":
    main()
