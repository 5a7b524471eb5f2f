"""The model builder: the MjModel of the world, compiled from the package URDF plus what the URDF
does not describe (the soft hand's compliant fingers, the FT sensor and camera, the cabinet with
its drawer, the tennis balls), and the seeded layout of one episode.

One source of geometry: arm, FT sensor, palm and camera mount come from urdf/wam7_softhand.urdf
(MuJoCo's URDF import, with static links kept as bodies so that their frames survive); the
fingers, furniture and balls are added here with mjSpec. Grasps come from contact and friction
only (no welds, no equality constraints). The running world (servo, sensors, contact queries)
is world.py.

Frames (see doc/interfaces.md and doc/simulation.md): world z up, the robot base at
robot.base_xyz facing +x; the cabinet frame has x along the front face's outward normal (toward
the robot), z up, origin at the front face centre at the cabinet foot (on its plinth, if
any); the drawer slides along x.
"""

import math
import xml.etree.ElementTree as ET

import mujoco
import numpy as np

from online_behavior_selection.common.world_description import (
    ARM_JOINTS,
    DEFAULT_URDF_FILE,
    SLOT_BOTTOM,
    SLOT_TOP,
    Drawer,
)
from online_behavior_selection.simulation.textures import feature_texture

ARM_JOINT_NAMES = [f"wam_j{i}" for i in range(1, ARM_JOINTS + 1)]
BASE_BODY = "wam/base_link"
FT_BODY = "wam/ft_sensor_link"
PALM_BODY = "hand/palm_link"
TOOL_BODY = "wam/tool"
CAMERA_BODY = "camera_color_optical_frame"
CAMERA_NAME = "wrist_color"
WRIST_BODY = "wam/link7"

# Collision groups: the arm does not collide with itself or with the hand (the URDF's crude
# cylinders overlap at the joints), everything collides with the world, and the hand collides
# with itself (finger capsules interpenetrating fake good grasps, DESIGN.md §6).
ARM_BITS = (2, 1)  # (contype, conaffinity)
HAND_BITS = (4, 5)
WORLD_BITS = (1, 7)


def _quat_z(yaw):
    return [math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)]


def _urdf_origin(root, joint_name):
    joint = root.find(f"joint[@name='{joint_name}']")
    if joint is None:
        raise ValueError(f"URDF: joint '{joint_name}' is missing")
    origin = joint.find("origin")
    return np.array([float(v) for v in origin.get("xyz", "0 0 0").split()])


def _palm_box_size(root):
    link = root.find(f"link[@name='{PALM_BODY}']")
    box = link.find("collision/geometry/box") if link is not None else None
    if box is None:
        raise ValueError(f"URDF: link '{PALM_BODY}' has no collision box")
    return np.array([float(v) for v in box.get("size").split()])


class WorldLayout:
    """The seeded random choices of one episode (initial arm pose, cabinet pose, balls)."""

    def __init__(self, params, task, seed):
        if task not in ("drawer", "balls"):
            raise ValueError(f"task '{task}': must be 'drawer' or 'balls'")
        rng = np.random.default_rng(seed)
        r, c, d, b = params.robot, params.cabinet, params.drawer, params.balls
        nominal = np.array(r.start_drawer if task == "drawer" else r.start_balls)
        self.arm_q = nominal + rng.uniform(-r.start_jitter, r.start_jitter, ARM_JOINTS)
        front = np.array(c.front_xyz_drawer if task == "drawer" else c.front_xyz_balls)
        self.cabinet_xy = front[:2] + rng.uniform(-c.jitter_xy, c.jitter_xy, 2)
        self.cabinet_z = front[2]
        self.cabinet_yaw = c.yaw + rng.uniform(-c.jitter_yaw, c.jitter_yaw)
        self.drawer_opening = 0.0 if task == "drawer" else d.start_opening_balls
        # Balls on the drawer floor, in the drawer frame, not overlapping; in the ball task in
        # the part of the drawer that is out of the cabinet.
        x_lo = -Drawer.INNER_DEPTH + b.radius + 0.005
        x_hi = -Drawer.PLATE_THICKNESS - b.radius - 0.005
        reach = (
            b.max_distance_from_plate if task == "balls" else b.drawer_task_max_distance_from_plate
        )
        x_lo = max(x_lo, -Drawer.PLATE_THICKNESS - reach)
        if task == "balls":
            x_lo = max(x_lo, -self.drawer_opening + b.radius + 0.01)
        y_hi = Drawer.INNER_HALF_WIDTH - b.radius - 0.005
        self.balls_xy = []
        while len(self.balls_xy) < b.count:
            xy = np.array([rng.uniform(x_lo, x_hi), rng.uniform(-y_hi, y_hi)])
            if all(np.linalg.norm(xy - o) > 2.2 * b.radius for o in self.balls_xy):
                self.balls_xy.append(xy)


def build_model(params, layout, urdf_path=DEFAULT_URDF_FILE):
    """Compile the MjModel of the world; returns (model, info) with the URDF-derived offsets."""
    urdf_root = ET.parse(urdf_path).getroot()
    mj = ET.SubElement(urdf_root, "mujoco")
    ET.SubElement(
        mj, "compiler", {"fusestatic": "false", "discardvisual": "true", "strippath": "false"}
    )
    spec = mujoco.MjSpec.from_string(ET.tostring(urdf_root, encoding="unicode"))
    # the URDF's visual duplicates are gone now; keep the materials and textures added below
    spec.compiler.discardvisual = False
    info = {
        "palm_to_tool": _urdf_origin(urdf_root, "wam_tool_joint")
        - _urdf_origin(urdf_root, "hand_palm_link_joint"),
        "palm_box": _palm_box_size(urdf_root),
    }

    ph = params.physics
    spec.option.timestep = ph.timestep
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.cone = mujoco.mjtCone.mjCONE_PYRAMIDAL
    spec.option.noslip_iterations = ph.noslip_iterations
    spec.option.iterations = ph.solver_iterations
    spec.visual.global_.offwidth = max(640, params.camera.width)
    spec.visual.global_.offheight = max(480, params.camera.height)
    spec.visual.quality.shadowsize = 0
    spec.visual.quality.offsamples = 0  # no MSAA: software GL renders 4x faster without it

    for body in spec.bodies:
        for geom in body.geoms:
            bits = HAND_BITS if body.name in (FT_BODY, PALM_BODY, CAMERA_BODY) else ARM_BITS
            geom.contype, geom.conaffinity = bits
            geom.rgba = {PALM_BODY: [0.95, 0.55, 0.15, 1], CAMERA_BODY: [0.1, 0.1, 0.1, 1]}.get(
                body.name, [0.1, 0.1, 0.1, 1] if body.name == FT_BODY else [0.75, 0.75, 0.78, 1]
            )

    base = spec.body(BASE_BODY)
    base.pos = params.robot.base_xyz
    base.quat = _quat_z(params.robot.base_yaw)
    for name, armature in zip(ARM_JOINT_NAMES, params.robot.armature, strict=True):
        spec.joint(name).armature = armature

    _add_hand(spec, params.hand, info)
    _add_sensors_and_camera(spec, params.camera, info)
    _add_arm_actuators(spec, params.robot)
    _add_world(spec, params, layout)

    for geom in spec.geoms:
        geom.solref = params.physics.contact_solref
        geom.solimp = list(params.physics.contact_solimp) + [0.5, 2.0]
    return spec.compile(), info


def _add_hand(spec, h, info):
    palm = spec.body(PALM_BODY)
    tip_z = info["palm_to_tool"][2]
    for f in range(h.finger_count):
        y = (f - (h.finger_count - 1) / 2.0) * h.finger_spacing
        parent, pos = palm, [0.0, y, tip_z]
        for k in range(h.link_count):
            body = parent.add_body(name=f"hand/finger{f}_link{k}", pos=pos)
            # rotation about +y turns the tool's z (approach) toward +x: fingers curl to +x
            body.add_joint(
                name=f"hand/finger{f}_joint{k}",
                type=mujoco.mjtJoint.mjJNT_HINGE,
                axis=[0, 1, 0],
                range=[-math.radians(5), math.radians(95)],
                damping=0.002,
            )
            body.add_geom(
                name=f"hand/finger{f}_geom{k}",
                type=mujoco.mjtGeom.mjGEOM_CAPSULE,
                fromto=[0, 0, 0, 0, 0, h.link_length],
                size=[h.link_radius, 0, 0],
                mass=h.link_mass,
                condim=4,
                friction=[h.friction, 0.005, 0.0001],
                contype=HAND_BITS[0],
                conaffinity=HAND_BITS[1],
                rgba=[0.95, 0.6, 0.2, 1],
            )
            spec.add_actuator(
                name=f"hand/finger{f}_act{k}",
                target=f"hand/finger{f}_joint{k}",
                trntype=mujoco.mjtTrn.mjTRN_JOINT,
                gainprm=[h.kp] + [0] * 9,
                biastype=mujoco.mjtBias.mjBIAS_AFFINE,
                biasprm=[0, -h.kp, -h.kv] + [0] * 7,
                forcelimited=True,
                forcerange=[-h.torque_limit, h.torque_limit],
                ctrlrange=[-1, 3],
            )
            parent, pos = body, [0.0, 0.0, h.link_length]
    for geom in palm.geoms:
        geom.condim = 4
        geom.friction = [h.friction, 0.005, 0.0001]
    # neighbouring proximal links touch the palm edge by construction
    for f in range(h.finger_count):
        spec.add_exclude(bodyname1=PALM_BODY, bodyname2=f"hand/finger{f}_link0")


def _add_sensors_and_camera(spec, cam, info):
    ft = spec.body(FT_BODY)
    ft.add_site(name="ft_site", pos=[0, 0, 0], size=[0.005, 0, 0])
    spec.add_sensor(
        name="ft_force",
        type=mujoco.mjtSensor.mjSENS_FORCE,
        objtype=mujoco.mjtObj.mjOBJ_SITE,
        objname="ft_site",
    )
    spec.add_sensor(
        name="ft_torque",
        type=mujoco.mjtSensor.mjSENS_TORQUE,
        objtype=mujoco.mjtObj.mjOBJ_SITE,
        objname="ft_site",
    )
    spec.body(TOOL_BODY).add_site(name="tool_site", pos=[0, 0, 0], size=[0.005, 0, 0])
    # MuJoCo cameras look along -z with +y up; the optical frame looks along +z with +y down.
    fovy = math.degrees(2.0 * math.atan2(cam.height / 2.0, cam.focal_px))
    spec.body(CAMERA_BODY).add_camera(name=CAMERA_NAME, quat=[0, 1, 0, 0], fovy=fovy)


def _add_arm_actuators(spec, r):
    # Position servo with implicit damping (stable at 2 ms); the velocity feed-forward kd*qd_ref
    # and the gravity compensation go in as applied joint torques.
    for name, kp, kd in zip(ARM_JOINT_NAMES, r.kp, r.kd, strict=True):
        effort = 60.0
        spec.add_actuator(
            name=f"{name}_servo",
            target=name,
            trntype=mujoco.mjtTrn.mjTRN_JOINT,
            gainprm=[kp] + [0] * 9,
            biastype=mujoco.mjtBias.mjBIAS_AFFINE,
            biasprm=[0, -kp, -kd] + [0] * 7,
            forcelimited=True,
            forcerange=[-effort, effort],
        )


def _material(spec, name, seed, base_rgb, repeat=(1, 1)):
    tex_img = feature_texture(seed, base_rgb=base_rgb)
    tex = spec.add_texture(
        name=f"{name}_tex",
        type=mujoco.mjtTexture.mjTEXTURE_2D,
        width=tex_img.shape[1],
        height=tex_img.shape[0],
        nchannel=3,
    )
    tex.data = np.ascontiguousarray(np.flipud(tex_img)).tobytes()
    mat = spec.add_material(name=name, texrepeat=list(repeat), texuniform=False)
    mat.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = f"{name}_tex"
    return name


def _box(body, name, lo, hi, material=None, rgba=None, **kw):
    lo, hi = np.array(lo, float), np.array(hi, float)
    geom = body.add_geom(
        name=name,
        type=mujoco.mjtGeom.mjGEOM_BOX,
        pos=((lo + hi) / 2).tolist(),
        size=((hi - lo) / 2).tolist(),
        contype=WORLD_BITS[0],
        conaffinity=WORLD_BITS[1],
        **kw,
    )
    if material:
        geom.material = material
    if rgba is not None:
        geom.rgba = rgba
    return geom


def _add_world(spec, params, layout):
    wb = spec.worldbody
    wb.add_light(name="ceiling", pos=[0.4, 0.0, 2.5], dir=[0, 0, -1], castshadow=False)
    wb.add_light(name="front", pos=[-0.5, 0.5, 1.5], dir=[0.6, -0.3, -0.5], castshadow=False)
    wb.add_geom(
        name="floor",
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        size=[3, 3, 0.1],
        rgba=[0.35, 0.35, 0.37, 1],
        contype=WORLD_BITS[0],
        conaffinity=WORLD_BITS[1],
    )
    c, d = params.cabinet, params.drawer
    front = _material(spec, "cabinet_front", 21, (150, 120, 90))
    plate = _material(spec, "drawer_plate", 22, (170, 140, 105))
    inner = _material(spec, "drawer_inner", 23, (200, 190, 175), repeat=(2, 2))
    carcass = [0.55, 0.45, 0.35, 1]

    cab = wb.add_body(
        name="cabinet",
        pos=[layout.cabinet_xy[0], layout.cabinet_xy[1], layout.cabinet_z],
        quat=_quat_z(math.pi + layout.cabinet_yaw),
    )
    D, W2, H = c.depth, c.width / 2, c.height
    side = W2 - 0.03
    _box(cab, "cabinet_top", [-D, -W2, SLOT_TOP], [0, W2, H], front)
    _box(cab, "cabinet_side_l", [-D, side, 0], [0, W2, SLOT_TOP], front)
    _box(cab, "cabinet_side_r", [-D, -W2, 0], [0, -side, SLOT_TOP], front)
    _box(cab, "cabinet_back", [-D, -side, 0], [-D + 0.02, side, SLOT_TOP], rgba=carcass)
    _box(cab, "cabinet_lower", [-D, -side, 0], [0, side, SLOT_BOTTOM], front)
    if layout.cabinet_z > 0.0:
        _box(cab, "plinth", [-D, -W2, -layout.cabinet_z], [0, W2, 0], rgba=carcass)

    dr = cab.add_body(name="drawer", pos=[0, 0, 0])
    dr.add_joint(
        name="drawer_slide",
        type=mujoco.mjtJoint.mjJNT_SLIDE,
        axis=[1, 0, 0],
        range=[0.0, d.travel],
        frictionloss=d.slide_friction,
        damping=d.slide_damping,
    )
    t, w, hw = Drawer.PLATE_THICKNESS, Drawer.WALL, Drawer.INNER_HALF_WIDTH
    depth = Drawer.INNER_DEPTH
    fz, tz = Drawer.FLOOR_Z, Drawer.WALL_TOP_Z
    pw = Drawer.PLATE_HALF_WIDTH
    # The lacquered plate is slippery (its friction wins over the fingers' and balls' by priority):
    # a ball pinched between the curling fingertips and the plate slides up it (at 1.0 the ball
    # jams; with the slippery plate for the ball only, the fingertips catch: 5 of 10 pick-ups).
    _box(
        dr,
        "drawer_front",
        [-t, -pw, SLOT_BOTTOM + 0.003],
        [0, pw, SLOT_TOP - 0.003],
        plate,
        priority=1,
        friction=[d.plate_friction, 0.005, 0.0001],
    )
    _box(dr, "drawer_bottom", [-depth - w, -hw - w, fz - w], [-t, hw + w, fz], inner)
    _box(dr, "drawer_side_l", [-depth - w, hw, fz], [-t, hw + w, tz], inner)
    _box(dr, "drawer_side_r", [-depth - w, -hw - w, fz], [-t, -hw, tz], inner)
    _box(dr, "drawer_back", [-depth - w, -hw, fz], [-depth, hw, tz], inner)
    r, half, proud = d.handle_radius, d.handle_length / 2, d.handle_proud
    metal = [0.7, 0.7, 0.72, 1]
    for s in (-1, 1):
        dr.add_geom(
            name=f"handle_post_{'l' if s > 0 else 'r'}",
            type=mujoco.mjtGeom.mjGEOM_CAPSULE,
            fromto=[
                0,
                s * (half - 0.01),
                Drawer.HANDLE_Z,
                proud,
                s * (half - 0.01),
                Drawer.HANDLE_Z,
            ],
            size=[0.006, 0, 0],
            rgba=metal,
            contype=WORLD_BITS[0],
            conaffinity=WORLD_BITS[1],
        )
    dr.add_geom(
        name="handle_bar",
        type=mujoco.mjtGeom.mjGEOM_CYLINDER,
        fromto=[proud, -half, Drawer.HANDLE_Z, proud, half, Drawer.HANDLE_Z],
        size=[r, 0, 0],
        rgba=metal,
        condim=4,
        friction=[1.0, 0.005, 0.0001],
        contype=WORLD_BITS[0],
        conaffinity=WORLD_BITS[1],
    )
    # the drawer's mass as one explicit inertia (its boxes are thin shells)
    dr.explicitinertial = True
    dr.mass = d.mass
    dr.ipos = [-depth / 2, 0, (fz + tz) / 2]
    dr.inertia = [d.mass * 0.02, d.mass * 0.03, d.mass * 0.04]
    spec.add_exclude(bodyname1="cabinet", bodyname2="drawer")

    b = params.balls
    for i, (x, y) in enumerate(layout.balls_xy):
        # free bodies live in the world: drawer frame + opening along x, then the cabinet pose
        yaw = math.pi + layout.cabinet_yaw
        cx, cy = x + layout.drawer_opening, y
        pos = [
            layout.cabinet_xy[0] + math.cos(yaw) * cx - math.sin(yaw) * cy,
            layout.cabinet_xy[1] + math.sin(yaw) * cx + math.cos(yaw) * cy,
            layout.cabinet_z + fz + b.radius + 0.001,
        ]
        ball = wb.add_body(name=f"ball{i}", pos=pos)
        ball.add_freejoint(name=f"ball{i}_free")
        ball.add_geom(
            name=f"ball{i}_geom",
            type=mujoco.mjtGeom.mjGEOM_SPHERE,
            size=[b.radius, 0, 0],
            mass=b.mass,
            rgba=b.rgba,
            # 6: sliding, torsional and rolling friction (4 has no rolling resistance: a ball
            # the hand nudged rolled on at a steady 1-2 cm/s, 0.3 m into the cabinet)
            condim=6 if b.rolling_friction > 0.0 else 4,
            friction=[b.friction, 0.005, b.rolling_friction],
            contype=WORLD_BITS[0],
            conaffinity=WORLD_BITS[1],
        )
