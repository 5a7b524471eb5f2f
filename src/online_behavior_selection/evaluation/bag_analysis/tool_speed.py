"""Commanded against measured tool speed in a recorded episode.

The safety monitor's tool_speed entry is the *measured* tool-origin speed (/wam/pose,
displacement over config/safety.yaml's tool_speed_window). This prints, every N-th joint
velocity command in [T0, T1], the tool twist that command asks for (J(q) qdot_cmd at the newest
joint state: linear m/s, angular rad/s, base frame) next to the measured speed, then the
largest of each and the commanded twist's sign changes per second per axis. A measured speed
above max_tool_speed while the commanded one stays below the controller's cap is the arm's
tracking of the command, not the command. The Jacobian is the simulator's model of the URDF
(MuJoCo, tool site), i.e. the controller's KDL chain's.
"""

from __future__ import annotations

import bisect
import math

import numpy as np

from ...common.bags import BagError, messages, open_bag, stamp_seconds
from ...common.world_description import PACKAGE_ROOT
from ...safety.envelope import load_envelope
from .model import ArmModel

SAFETY_YAML = PACKAGE_ROOT / "config" / "safety.yaml"
TOPICS = ("/wam/joint_states", "/wam/jnt_vel_cmd", "/wam/pose")


def read_bag(path, start, stop):
    """(joint states [(t, q)], commands [(t, qdot)], poses [(t, p)]) in [start, stop] (bag time)."""
    series = {topic: [] for topic in TOPICS}
    with open_bag(path) as reader:
        for topic, stamp, msg in messages(reader, TOPICS, required=TOPICS):
            t = stamp * 1e-9  # the episode's bags are recorded on sim time
            if t < start - 1.0 or t > stop:
                continue
            if hasattr(msg, "header"):  # measured samples: their own stamps, as the monitor
                t = stamp_seconds(msg)
            if topic == "/wam/joint_states":
                series[topic].append((t, np.asarray(msg.position[:7], float)))
            elif topic == "/wam/jnt_vel_cmd":
                series[topic].append((t, np.asarray(msg.velocities[:7], float)))
            else:
                p = msg.pose.position
                series[topic].append((t, np.array([p.x, p.y, p.z])))
    return (series[topic] for topic in TOPICS)


def measured_speed(poses, times, t, window):
    """Tool-origin displacement over the last `window` s before t, as the monitor takes it."""
    i = bisect.bisect_right(times, t) - 1
    j = bisect.bisect_right(times, t - window) - 1
    if i < 0 or j < 0 or times[i] - times[j] <= 0.0:
        return math.nan
    return float(np.linalg.norm(poses[i][1] - poses[j][1]) / (times[i] - times[j]))


def add_arguments(parser):
    parser.add_argument("--from", dest="start", type=float, default=0.0, help="s (bag time)")
    parser.add_argument("--to", dest="stop", type=float, default=math.inf, help="s (bag time)")
    parser.add_argument("--every", type=int, default=25, help="print every N-th command")


def run(a):
    envelope = load_envelope(SAFETY_YAML)
    states, commands, poses = read_bag(a.bag, a.start, a.stop)
    state_t = [t for t, _ in states]
    pose_t = [t for t, _ in poses]
    arm = ArmModel("drawer")
    print("t_s  commanded twist [vx vy vz wx wy wz]  |v| cmd  |v| measured")
    rows = []
    for k, (t, qdot) in enumerate(commands):
        i = bisect.bisect_right(state_t, t) - 1
        if t < a.start or i < 0:
            continue
        twist = arm.tool_jacobian(states[i][1]) @ qdot
        speed = measured_speed(poses, pose_t, t, envelope.tool_speed_window)
        rows.append((t, twist, speed))
        if k % a.every == 0:
            lin = np.linalg.norm(twist[:3])
            print(f"{t:7.3f}  {np.round(twist, 3)}  {lin:.3f}  {speed:.3f}")
    if not rows:
        raise BagError(f"{a.bag}: no commands in [{a.start}, {a.stop}]")
    times = np.array([r[0] for r in rows])
    twists = np.array([r[1] for r in rows])
    measured = np.array([r[2] for r in rows])
    commanded = np.linalg.norm(twists[:, :3], axis=1)
    span = max(times[-1] - times[0], 1e-9)
    flips = (np.diff(np.sign(twists), axis=0) != 0).sum(axis=0) / span
    over = times[measured > envelope.max_tool_speed]
    k, j = commanded.argmax(), np.nanargmax(measured)
    print(f"largest commanded linear speed {commanded[k]:.3f} m/s at {times[k]:.3f} s")
    print(f"largest measured tool speed {measured[j]:.3f} m/s at {times[j]:.3f} s")
    print(
        f"measured above max_tool_speed {envelope.max_tool_speed} m/s: {len(over)} commands"
        + (f", {over[0]:.3f}–{over[-1]:.3f} s" if len(over) else "")
    )
    print("commanded twist sign changes per s [vx vy vz wx wy wz]:", np.round(flips, 1))
