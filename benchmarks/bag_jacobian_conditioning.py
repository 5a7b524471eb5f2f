#!/usr/bin/env python3
"""How close a recorded episode's arm came to a singularity (no ROS; rosbags).

  benchmarks/bag_jacobian_conditioning.py EPISODE.bag [--step 1.0] [--from T0] [--to T1]

For every STEP s of simulated time of /wam/joint_states: the joints, the singular values of the
tool Jacobian ([linear; angular], m and rad per rad) and the damped least squares' lambda that
config/controller.yaml gives there (dls_damping, raised below dls_singular_region by
dls_damping_max). The Jacobian is the simulator's model of the URDF (MuJoCo, tool site), so it
is the controller's KDL chain's. Any bag with /wam/joint_states will do, e.g. one from
`python -m online_behavior_selection.evaluation.episode ... --bag`. Run with the package's
interpreter (`source tools/env.sh`).
"""

import argparse
import math
import pathlib

import mujoco
import numpy as np
import yaml
from rosbags.highlevel import AnyReader

from online_behavior_selection.common.world_description import load_world_params
from online_behavior_selection.simulation.kinematics import tool_jacobian
from online_behavior_selection.simulation.world import World

CONTROLLER_YAML = pathlib.Path(__file__).resolve().parents[1] / "config" / "controller.yaml"


def damping(sigma_min, cfg):
    """lambda as the controller computes it (SafetyLimiter::dampingSquared)."""
    lam2 = cfg["dls_damping"] ** 2
    region, extra = cfg["dls_singular_region"], cfg["dls_damping_max"]
    if region > 0 and extra > 0:
        lam2 += max(0.0, 1.0 - (sigma_min / region) ** 2) * extra**2
    return math.sqrt(lam2)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("bag", type=pathlib.Path)
    ap.add_argument("--step", type=float, default=1.0, help="s of simulated time")
    ap.add_argument("--from", dest="start", type=float, default=0.0)
    ap.add_argument("--to", dest="stop", type=float, default=math.inf)
    a = ap.parse_args()
    cfg = yaml.safe_load(CONTROLLER_YAML.read_text())
    world = World(load_world_params(), "balls", seed=0)
    scratch = mujoco.MjData(world.model)
    print("t_s  q(J1..J7)  singular values  lambda")
    last = -math.inf
    with AnyReader([a.bag]) as reader:
        cons = [c for c in reader.connections if c.topic == "/wam/joint_states"]
        if not cons:
            raise SystemExit(f"{a.bag}: no /wam/joint_states")
        for con, _, raw in reader.messages(connections=cons):
            msg = reader.deserialize(raw, con.msgtype)
            t = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
            if t < a.start or t > a.stop or t - last < a.step:
                continue
            last = t
            q = np.asarray(msg.position[:7], dtype=float)
            jac = tool_jacobian(world, scratch, q)
            sv = np.linalg.svd(jac, compute_uv=False)
            print(f"{t:6.2f}  {np.round(q, 2)}  {np.round(sv, 3)}  {damping(sv[-1], cfg):.3f}")


if __name__ == "__main__":
    main()
