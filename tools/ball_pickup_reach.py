#!/usr/bin/env python3
"""How far from the drawer's front plate, and how far off the hand's line, a ball can lie and
still be picked up (no ROS).

  tools/ball_pickup_reach.py [--distances 0.04,0.06,...] [--lateral 0,0.01,...]
                                  [--center-on-contact] [--seeds 10] [--world FILE]

For each distance (ball centre to the plate's inner face, metres), each lateral offset (the
hand's approach moved that far sideways of the ball, along the plate; default 0) and each
seeded ball-task world, puts one ball at that distance from the plate (its place across the
drawer as the seed drew it), sets the other two aside, and runs the scripted pick-up of
test/unit/simulation/test_sim_ball_pickup.py (tool 0.13 m behind the ball, slide to the plate,
squeeze, lift). Prints per distance and offset how many pick-ups lifted the ball out and held
it, and what the others reached ('lifted' without the ball: it stayed behind; 'no IK': the
approach pose is out of reach). The distances are what `balls.max_distance_from_plate` in
config/sim/world.yaml rests on; the offsets measure how centred on the ball the hand must
arrive at the plate; --center-on-contact adds the task's centring at the plate (the hand slides
sideways by the torque of the pressed ball, config/controller.yaml). Run with the package's
interpreter (`source tools/env.sh`, MUJOCO_GL=egl).
"""

import argparse
import collections
import pathlib
import sys

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / "test/unit/simulation"))
from test_sim_ball_pickup import lone_ball_world, picked_up, scripted_ball_pickup  # noqa: E402

from online_behavior_selection.common.world_description import load_world_params  # noqa: E402


def pickup_outcome(params, seed, distance, lateral=0.0, center_on_contact=False):
    world = lone_ball_world(params, seed, distance)
    try:
        stage, height = scripted_ball_pickup(
            world, 0, lateral_offset=lateral, center_on_contact=center_on_contact
        )
    except AssertionError:  # the scripted pick-up asserts an IK solution for its approach
        return "no IK"
    return "picked up" if picked_up(world, 0, stage, height) else stage


def main():
    def metres_list(text):
        try:
            return [float(v) for v in text.split(",")]
        except ValueError as err:
            raise argparse.ArgumentTypeError(
                f"{text!r} is not a comma-separated list of metres"
            ) from err

    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--distances", type=metres_list, default="0.04,0.06,0.07,0.08,0.09,0.10,0.11")
    ap.add_argument(
        "--lateral", type=metres_list, default="0", help="approach offsets sideways of the ball (m)"
    )
    ap.add_argument(
        "--center-on-contact",
        action="store_true",
        help="centre on the pressed ball's torque at the plate, as the task's controllers do",
    )
    ap.add_argument("--seeds", type=int, default=10, help="worlds 1..N per distance")
    ap.add_argument("--world", default=None, help="world parameters (default: the shipped ones)")
    args = ap.parse_args()
    params = load_world_params(args.world) if args.world else load_world_params()
    params.robot.start_jitter = 0.0
    print("distance_m  lateral_m  picked_up  others")
    for distance in args.distances:
        for lateral in args.lateral:
            outcomes = collections.Counter(
                pickup_outcome(params, seed, distance, lateral, args.center_on_contact)
                for seed in range(1, args.seeds + 1)
            )
            picked = outcomes.pop("picked up", 0)
            others = ", ".join(f"{k} {n}" for k, n in sorted(outcomes.items())) or "-"
            print(
                f"{distance:10.3f}  {lateral:9.3f}  {picked:4d}/{args.seeds:<4d}  {others}",
                flush=True,
            )


if __name__ == "__main__":
    main()
