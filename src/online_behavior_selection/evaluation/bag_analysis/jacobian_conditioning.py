"""How close a recorded episode's arm came to a singularity.

For every STEP s of simulated time of /wam/joint_states: the joints, the singular values of the
tool Jacobian ([linear; angular], m and rad per rad) and the damped least squares' lambda that
config/controller.yaml gives there (dls_damping, raised below dls_singular_region by
dls_damping_max). The Jacobian is the simulator's model of the URDF (MuJoCo, tool site), so it
is the controller's KDL chain's. Any bag with /wam/joint_states will do.
"""

from __future__ import annotations

import math

import numpy as np
import yaml

from ...common.bags import messages, open_bag, stamp_seconds
from ...common.world_description import PACKAGE_ROOT
from .model import ArmModel

CONTROLLER_YAML = PACKAGE_ROOT / "config" / "controller.yaml"


def damping(sigma_min, cfg):
    """lambda as the controller computes it (SafetyLimiter::dampingSquared)."""
    lam2 = cfg["dls_damping"] ** 2
    region, extra = cfg["dls_singular_region"], cfg["dls_damping_max"]
    if region > 0 and extra > 0:
        lam2 += max(0.0, 1.0 - (sigma_min / region) ** 2) * extra**2
    return math.sqrt(lam2)


def add_arguments(parser):
    parser.add_argument("--step", type=float, default=1.0, help="s of simulated time")
    parser.add_argument("--from", dest="start", type=float, default=0.0, help="s (stamp)")
    parser.add_argument("--to", dest="stop", type=float, default=math.inf, help="s (stamp)")


def run(a):
    cfg = yaml.safe_load(CONTROLLER_YAML.read_text())
    arm = ArmModel("balls")
    print("t_s  q(J1..J7)  singular values  lambda")
    last = -math.inf
    with open_bag(a.bag) as reader:
        topic = "/wam/joint_states"
        for _, _, msg in messages(reader, [topic], required=[topic]):
            t = stamp_seconds(msg)
            if t < a.start or t > a.stop or t - last < a.step:
                continue
            last = t
            q = np.asarray(msg.position[:7], dtype=float)
            sv = np.linalg.svd(arm.tool_jacobian(q), compute_uv=False)
            print(f"{t:6.2f}  {np.round(q, 2)}  {np.round(sv, 3)}  {damping(sv[-1], cfg):.3f}")
