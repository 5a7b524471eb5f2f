"""The world the arm works in: config/sim/world.yaml as validated, typed namespaces, and the
furniture's fixed dimensions. Read by the simulator to build its model, and by the displays and
bag analyses that draw or interpret the same world (without importing the simulator)."""

import math
import pathlib
from types import SimpleNamespace

from online_behavior_selection.common.config_check import Checker, load_yaml

PACKAGE_ROOT = pathlib.Path(__file__).resolve().parents[3]
DEFAULT_WORLD_FILE = PACKAGE_ROOT / "config" / "sim" / "world.yaml"
DEFAULT_URDF_FILE = PACKAGE_ROOT / "urdf" / "wam7_softhand.urdf"

ARM_JOINTS = 7

# Slot of the drawer in the cabinet front, metres above the floor (cabinet frame).
SLOT_BOTTOM, SLOT_TOP = 0.30, 0.48


class Drawer:
    """Drawer geometry in the drawer frame (x out of the cabinet, origin at the plate face)."""

    PLATE_THICKNESS = 0.02
    PLATE_HALF_WIDTH = 0.245
    INNER_DEPTH = 0.41
    INNER_HALF_WIDTH = 0.22
    WALL = 0.01
    FLOOR_Z = 0.34  # top of the drawer floor above the cabinet floor
    WALL_TOP_Z = 0.46
    HANDLE_Z = 0.40


def load_world_params(path=DEFAULT_WORLD_FILE):
    """Read and check every key of the world file; raises ConfigError naming file, key, value."""
    path = pathlib.Path(path)
    root = Checker(str(path), load_yaml(path))
    p = SimpleNamespace()

    s = root.section("physics")
    p.physics = SimpleNamespace(
        timestep=s.number("timestep", 1e-4, 0.01),
        noslip_iterations=s.number("noslip_iterations", 0, 100, integer=True),
        solver_iterations=s.number("solver_iterations", 1, 1000, integer=True),
        contact_solref=s.vector("contact_solref", 2, 1e-4, 10.0),
        contact_solimp=s.vector("contact_solimp", 3, 0.0, 1.0),
    )
    s.finish()

    s = root.section("robot")
    n = ARM_JOINTS
    p.robot = SimpleNamespace(
        base_xyz=s.vector("base_xyz", 3, -5.0, 5.0),
        base_yaw=s.number("base_yaw", -math.pi, math.pi),
        armature=s.vector("armature", n, 0.0, 10.0),
        kp=s.vector("kp", n, 0.0, 1e5),
        kd=s.vector("kd", n, 0.0, 1e4),
        home=s.vector("home", n, -5.0, 5.0),
        start_drawer=s.vector("start_drawer", n, -5.0, 5.0),
        start_balls=s.vector("start_balls", n, -5.0, 5.0),
        start_jitter=s.number("start_jitter", 0.0, 0.5),
        joint_move_speed=s.number("joint_move_speed", 0.01, 3.0),
        velocity_limit=s.number("velocity_limit", 0.01, 10.0),
        stream_servo=s.choice("stream_servo", {"position", "velocity_loop"}),
    )
    v = s.section("velocity_loop")
    p.robot.velocity_loop = SimpleNamespace(
        kp=v.vector("kp", n, 0.0, 1e4),
        kd=v.vector("kd", n, 0.0, 100.0),
        torque_limit=v.vector("torque_limit", n, 0.0, 1e3),
        # the filters are integrated explicitly at the physics step: omega * timestep < 1
        torque_filter_omega=v.vector("torque_filter_omega", n, 0.1, 0.5 / p.physics.timestep),
        velocity_filter_omega=v.number("velocity_filter_omega", 0.1, 0.5 / p.physics.timestep),
    )
    v.finish()
    s.finish()

    s = root.section("hand")
    p.hand = SimpleNamespace(
        finger_count=s.number("finger_count", 1, 8, integer=True),
        finger_spacing=s.number("finger_spacing", 0.0, 0.1),
        link_count=s.number("link_count", 1, 6, integer=True),
        link_length=s.number("link_length", 0.005, 0.2),
        link_radius=s.number("link_radius", 0.001, 0.05),
        link_mass=s.number("link_mass", 1e-4, 1.0),
        curl_at_full_inflation=s.number("curl_at_full_inflation", 0.0, 1.66),
        kp=s.number("kp", 0.0, 100.0),
        kv=s.number("kv", 0.0, 10.0),
        torque_limit=s.number("torque_limit", 0.0, 100.0),
        inflation_rate=s.number("inflation_rate", 0.01, 100.0),
        friction=s.number("friction", 0.0, 5.0),
    )
    s.finish()

    s = root.section("ft_sensor")
    p.ft_sensor = SimpleNamespace(
        force_noise_std=s.number("force_noise_std", 0.0, 10.0),
        torque_noise_std=s.number("torque_noise_std", 0.0, 1.0),
        bias_drift_std=s.number("bias_drift_std", 0.0, 10.0),
        saturation=s.number("saturation", 1.0, 1e4),
    )
    s.finish()

    s = root.section("cabinet")
    p.cabinet = SimpleNamespace(
        front_xyz_drawer=s.vector("front_xyz_drawer", 3, -5.0, 5.0),
        front_xyz_balls=s.vector("front_xyz_balls", 3, -5.0, 5.0),
        yaw=s.number("yaw", -math.pi, math.pi),
        jitter_xy=s.number("jitter_xy", 0.0, 0.2),
        jitter_yaw=s.number("jitter_yaw", 0.0, 0.5),
        depth=s.number("depth", 0.3, 2.0),
        width=s.number("width", 0.3, 2.0),
        height=s.number("height", 0.3, 2.0),
    )
    s.finish()

    s = root.section("drawer")
    p.drawer = SimpleNamespace(
        mass=s.number("mass", 0.05, 50.0),
        slide_friction=s.number("slide_friction", 0.0, 100.0),
        slide_damping=s.number("slide_damping", 0.0, 100.0),
        plate_friction=s.number("plate_friction", 0.0, 5.0),
        travel=s.number("travel", 0.05, 0.45),
        handle_radius=s.number("handle_radius", 0.002, 0.03),
        handle_length=s.number("handle_length", 0.03, 0.4),
        handle_proud=s.number("handle_proud", 0.015, 0.1),
        start_opening_balls=s.number("start_opening_balls", 0.1, 0.45),
    )
    s.finish()
    if p.drawer.start_opening_balls > p.drawer.travel:
        root.fail(
            "drawer.start_opening_balls", p.drawer.start_opening_balls, "exceeds drawer.travel"
        )

    s = root.section("balls")
    p.balls = SimpleNamespace(
        count=s.number("count", 0, 6, integer=True),
        radius=s.number("radius", 0.01, 0.06),
        mass=s.number("mass", 0.005, 1.0),
        friction=s.number("friction", 0.0, 5.0),
        rolling_friction=s.number("rolling_friction", 0.0, 0.01),
        rgba=s.vector("rgba", 4, 0.0, 1.0),
        max_distance_from_plate=s.number("max_distance_from_plate", 0.06, 0.4),
        drawer_task_max_distance_from_plate=s.number(
            "drawer_task_max_distance_from_plate", 0.06, 0.4
        ),
        experimenter_takes_removed=s.flag("experimenter_takes_removed"),
        experimenter_take_delay=s.number("experimenter_take_delay", 0.0, 60.0),
    )
    s.finish()

    s = root.section("camera")
    p.camera = SimpleNamespace(
        width=s.number("width", 16, 1920, integer=True),
        height=s.number("height", 16, 1080, integer=True),
        focal_px=s.number("focal_px", 10.0, 5000.0),
        rate_hz=s.number("rate_hz", 0.0, 90.0),
        depth_min=s.number("depth_min", 0.0, 1.0),
        depth_max=s.number("depth_max", 1.0, 20.0),
        latency=s.number("latency", 0.0, 0.5),
    )
    s.finish()
    root.finish()
    return p
