"""The running world: the MuJoCo state of one episode, stepped with the arm's servo (or the driver's
velocity loop), the hand's inflation and scripted external forces, and read as a robot senses it
(joints, tool pose, FT load) or as ground truth (drawer, balls, contacts).

The model it runs is compiled by model_builder.py; the names other modules know the model by
(bodies, the drawer's geometry, the layout) are re-exported here for them.
"""

import types

import mujoco
import numpy as np

from online_behavior_selection.common.world_description import ARM_JOINTS, DEFAULT_URDF_FILE
from online_behavior_selection.simulation.model_builder import (
    ARM_JOINT_NAMES,
    BASE_BODY,
    CAMERA_BODY,
    CAMERA_NAME,
    FT_BODY,
    PALM_BODY,
    SLOT_BOTTOM,
    SLOT_TOP,
    TOOL_BODY,
    WRIST_BODY,
    Drawer,
    WorldLayout,
    build_model,
)

# importers of the world's names from before the builder had a module of its own
__all__ = [
    "ARM_JOINT_NAMES",
    "BASE_BODY",
    "CAMERA_BODY",
    "CAMERA_NAME",
    "FT_BODY",
    "PALM_BODY",
    "SLOT_BOTTOM",
    "SLOT_TOP",
    "TOOL_BODY",
    "WRIST_BODY",
    "Drawer",
    "World",
    "WorldLayout",
    "build_model",
]


class World:
    """The running simulation: arm joint servo, hand inflation, sensors, contact queries.

    Controllers see only what a real robot would: joint states, tool pose, the FT load and the
    camera. Everything else here (drawer opening, contacts, ball poses) is ground truth for
    judging outcomes and for triggering scripted disturbances.
    """

    def __init__(self, params, task="drawer", seed=0, urdf_path=DEFAULT_URDF_FILE):
        self.params = params
        self.task = task
        self.layout = WorldLayout(params, task, seed)
        self.model, self.info = build_model(params, self.layout, urdf_path)
        self.data = mujoco.MjData(self.model)
        m = self.model
        jid = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n) for n in ARM_JOINT_NAMES]
        self.arm_qpos = np.array([m.jnt_qposadr[j] for j in jid])
        self.arm_dof = np.array([m.jnt_dofadr[j] for j in jid])
        self.arm_body = np.array([m.jnt_bodyid[j] for j in jid])
        self.arm_joint = np.array(jid)
        self.arm_act = np.array(
            [
                mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, f"{n}_servo")
                for n in ARM_JOINT_NAMES
            ]
        )
        self.arm_kd = np.array(params.robot.kd)
        self.arm_range = m.jnt_range[self.arm_joint].copy()
        self.finger_act = np.array(
            [i for i in range(m.nu) if m.actuator(i).name.startswith("hand/finger")]
        )
        self.body_id = lambda name: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, name)
        self.geom_id = lambda name: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, name)
        self.base_body = self.body_id(BASE_BODY)
        self.tool_body = self.body_id(TOOL_BODY)
        self.palm_body = self.body_id(PALM_BODY)
        self.wrist_body = self.body_id(WRIST_BODY)
        self.drawer_body = self.body_id("drawer")
        self.cabinet_body = self.body_id("cabinet")
        self.ft_site = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "ft_site")
        self.drawer_joint = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, "drawer_slide")
        self.drawer_qpos = m.jnt_qposadr[self.drawer_joint]
        self.drawer_dof = m.jnt_dofadr[self.drawer_joint]
        self.ball_bodies = [self.body_id(f"ball{i}") for i in range(params.balls.count)]
        self.ball_geoms = [self.geom_id(f"ball{i}_geom") for i in range(params.balls.count)]
        hand_bodies = {self.body_id(n) for n in (FT_BODY, PALM_BODY, CAMERA_BODY)}
        hand_bodies |= {b for b in range(m.nbody) if m.body(b).name.startswith("hand/finger")}
        self.hand_geoms = {g for g in range(m.ngeom) if m.geom_bodyid[g] in hand_bodies}
        self.finger_geoms = {g for g in range(m.ngeom) if m.geom(g).name.startswith("hand/finger")}
        self.handle_geoms = {
            self.geom_id(n) for n in ("handle_bar", "handle_post_l", "handle_post_r")
        }
        self.front_geom = self.geom_id("drawer_front")
        self.drawer_geoms = {g for g in range(m.ngeom) if m.geom_bodyid[g] == self.drawer_body}
        self.arm_geoms = {
            g for g in range(m.ngeom) if m.geom_bodyid[g] in set(self.arm_body) | {self.base_body}
        }
        self.inflation_target = 0.0
        self.inflation = 0.0
        self.q_ref = np.zeros(ARM_JOINTS)
        self.qd_ref = np.zeros(ARM_JOINTS)
        self.arm_free = False
        self.arm_streaming = False
        # the position servo's gains, switched off while the velocity loop drives the arm
        self.servo_gain = m.actuator_gainprm[self.arm_act].copy()
        self.servo_bias = m.actuator_biasprm[self.arm_act].copy()
        # libbarrett's velocity loop (robot.stream_servo velocity_loop), as per-joint arrays
        # and per-step filter factors; None: streams drive the position servo
        self.velocity_loop = None
        if params.robot.stream_servo == "velocity_loop":
            c, dt = params.robot.velocity_loop, m.opt.timestep
            self.velocity_loop = types.SimpleNamespace(
                kp=np.array(c.kp),
                kd=np.array(c.kd),
                torque_limit=np.array(c.torque_limit),
                torque_alpha=np.array(c.torque_filter_omega) * dt,
                velocity_alpha=c.velocity_filter_omega * dt,
            )
        self.reset()

    # -- state ---------------------------------------------------------------------------
    def reset(self):
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        q = np.clip(self.layout.arm_q, self.arm_range[:, 0], self.arm_range[:, 1])
        d.qpos[self.arm_qpos] = q
        d.qpos[self.drawer_qpos] = self.layout.drawer_opening
        self.q_ref = q.copy()
        self.qd_ref[:] = 0.0
        d.ctrl[self.arm_act] = q
        self._use_position_servo(True)
        self.loop_velocity = np.zeros(ARM_JOINTS)  # libbarrett's jvFilter output
        self.loop_error = None  # last velocity error (for the D term), None: loop not running
        self.loop_torque = np.zeros(ARM_JOINTS)  # jvController2's output
        mujoco.mj_forward(m, d)

    @property
    def time(self):
        return self.data.time

    def set_arm_reference(self, q_ref, qd_ref, free=False, streaming=False):
        """Joint position/velocity the servo tracks; free=True: gravity compensation only.

        streaming: a velocity stream drives the arm. With robot.stream_servo velocity_loop the
        driver's velocity loop then tracks qd_ref alone (q_ref is not used); otherwise, and when
        not streaming, the position servo tracks q_ref with the feed-forward of qd_ref.
        """
        self.q_ref = np.clip(np.asarray(q_ref, float), self.arm_range[:, 0], self.arm_range[:, 1])
        self.qd_ref = np.asarray(qd_ref, float)
        self.arm_free = free
        self.arm_streaming = streaming and self.velocity_loop is not None

    def _use_position_servo(self, on):
        m = self.model
        m.actuator_gainprm[self.arm_act] = self.servo_gain if on else 0.0
        m.actuator_biasprm[self.arm_act] = self.servo_bias if on else 0.0

    def _velocity_loop_torque(self, dt):
        """libbarrett's jvController1 (PD on the filtered velocity) and jvController2 (low-pass)."""
        c = self.velocity_loop
        error = self.qd_ref - self.loop_velocity
        rate = np.zeros(ARM_JOINTS) if self.loop_error is None else (error - self.loop_error) / dt
        self.loop_error = error
        command = np.clip(c.kp * error + c.kd * rate, -c.torque_limit, c.torque_limit)
        self.loop_torque += c.torque_alpha * (command - self.loop_torque)
        return self.loop_torque

    def set_inflation(self, value):
        self.inflation_target = float(np.clip(value, 0.0, 1.0))

    def gravity_torque(self):
        """Joint torques that cancel gravity on everything the arm carries (calibrated model)."""
        m, d = self.model, self.data
        lever = d.subtree_com[self.arm_body] - d.xanchor[self.arm_joint]
        weight = m.body_subtreemass[self.arm_body][:, None] * m.opt.gravity[None, :]
        return -np.einsum("ij,ij->i", d.xaxis[self.arm_joint], np.cross(lever, weight))

    def step(self, external=()):
        """Advance one timestep. external: (body id, force[3], torque[3]) in world, this step."""
        m, d = self.model, self.data
        dt = m.opt.timestep
        if self.velocity_loop is not None:  # the driver filters it in every mode (Wam's jvFilter)
            self.loop_velocity += self.velocity_loop.velocity_alpha * (
                self.arm_qd() - self.loop_velocity
            )
        if self.arm_streaming:
            if self.loop_error is None:  # the stream starts: the position servo lets go
                self._use_position_servo(False)
                self.loop_torque[:] = 0.0
            d.ctrl[self.arm_act] = d.qpos[self.arm_qpos]
            servo_torque = self._velocity_loop_torque(dt)
        else:
            if self.loop_error is not None:  # back to holding / moving on the position servo
                self._use_position_servo(True)
                self.loop_error = None
            if self.arm_free:
                d.ctrl[self.arm_act] = d.qpos[self.arm_qpos]
                servo_torque = 0.0
            else:
                d.ctrl[self.arm_act] = self.q_ref
                servo_torque = self.arm_kd * self.qd_ref  # velocity feed-forward
        d.qfrc_applied[:] = 0.0
        d.qfrc_applied[self.arm_dof] = self.gravity_torque() + servo_torque
        step = self.params.hand.inflation_rate * dt
        self.inflation += float(np.clip(self.inflation_target - self.inflation, -step, step))
        d.ctrl[self.finger_act] = self.inflation * self.params.hand.curl_at_full_inflation
        d.xfrc_applied[:] = 0.0
        for body, force, torque in external:
            d.xfrc_applied[body, :3] += force
            d.xfrc_applied[body, 3:] += torque
        mujoco.mj_step(m, d)

    # -- what a robot senses -------------------------------------------------------------
    def arm_q(self):
        return self.data.qpos[self.arm_qpos].copy()

    def arm_qd(self):
        return self.data.qvel[self.arm_dof].copy()

    def arm_effort(self):
        d = self.data
        return d.actuator_force[self.arm_act] + d.qfrc_applied[self.arm_dof]

    def body_pose_in_base(self, body):
        """(position[3], quaternion wxyz[4]) of a body in wam/base_link."""
        d = self.data
        Rb = d.xmat[self.base_body].reshape(3, 3)
        pos = Rb.T @ (d.xpos[body] - d.xpos[self.base_body])
        R = Rb.T @ d.xmat[body].reshape(3, 3)
        quat = np.empty(4)
        mujoco.mju_mat2Quat(quat, R.reshape(-1))
        return pos, quat

    def tool_pose_in_base(self):
        return self.body_pose_in_base(self.tool_body)

    def ft_load(self):
        """Noise-free (force, torque) the tool applies to the sensor, in the sensor frame.

        MuJoCo's force/torque sensors give what the arm side exerts on the hand side; the ATI
        convention of doc/interfaces.md is the opposite, the hand's load on the sensor.
        """
        s = self.data.sensordata
        return -s[0:3].copy(), -s[3:6].copy()

    # -- ground truth --------------------------------------------------------------------
    def drawer_opening(self):
        return float(self.data.qpos[self.drawer_qpos])

    def drawer_velocity(self):
        return float(self.data.qvel[self.drawer_dof])

    def ball_positions(self):
        return np.array([self.data.xpos[b] for b in self.ball_bodies]).reshape(-1, 3)

    def ball_quats(self):
        return np.array([self.data.xquat[b] for b in self.ball_bodies]).reshape(-1, 4)

    def contacts(self):
        """[(geom1, geom2, force on geom2 from geom1 in world[3])] of the active contacts."""
        m, d = self.model, self.data
        out = []
        f6 = np.zeros(6)
        for i in range(d.ncon):
            c = d.contact[i]
            mujoco.mj_contactForce(m, d, i, f6)
            frame = c.frame.reshape(3, 3)  # rows: normal, tangent1, tangent2 (geom1 -> geom2)
            out.append((c.geom1, c.geom2, frame.T @ f6[:3]))
        return out

    def force_between(self, geoms_a, geoms_b):
        """Total contact force on set B from set A (world) and the number of contacts."""
        total, count = np.zeros(3), 0
        for g1, g2, f in self.contacts():
            if g1 in geoms_a and g2 in geoms_b:
                total += f
                count += 1
            elif g2 in geoms_a and g1 in geoms_b:
                total -= f
                count += 1
        return total, count

    def drawer_axis_world(self):
        """Unit vector (world) along which the drawer opens."""
        return self.data.xmat[self.drawer_body].reshape(3, 3)[:, 0].copy()

    def drawer_front_distance(self, point):
        """Signed distance (m) of a world point in front of the drawer plate's face."""
        d = self.data
        return float((point - d.xpos[self.drawer_body]) @ self.drawer_axis_world())

    def tool_position_world(self):
        return self.data.xpos[self.tool_body].copy()

    def tool_axes_world(self):
        return self.data.xmat[self.tool_body].reshape(3, 3).copy()

    def set_ball_aside(self, index):
        """The experimenter takes ball `index` (wherever it is, the hand included) and puts it on
        the floor behind the robot, out of the camera's and the arm's way, at rest: 0.8 m behind
        the base and 0.5 m to its right, the balls in a row 3 radii apart."""
        m, d = self.model, self.data
        joint = m.body_jntadr[self.ball_bodies[index]]
        qadr, vadr = m.jnt_qposadr[joint], m.jnt_dofadr[joint]
        r = self.params.balls.radius
        robot = self.params.robot
        yaw = robot.base_yaw
        behind = np.array([-0.8, -0.5 + 3.0 * r * index])  # in the base's heading frame
        rotation = np.array([[np.cos(yaw), -np.sin(yaw)], [np.sin(yaw), np.cos(yaw)]])
        d.qpos[qadr : qadr + 2] = np.asarray(robot.base_xyz[:2]) + rotation @ behind
        d.qpos[qadr + 2] = r + 0.001
        d.qpos[qadr + 3 : qadr + 7] = [1.0, 0.0, 0.0, 0.0]
        d.qvel[vadr : vadr + 6] = 0.0
        mujoco.mj_forward(m, d)

    def ball_in_drawer(self, index):
        """Whether ball `index` is inside the drawer's box (drawer frame, up to the wall tops)."""
        d = self.data
        R = d.xmat[self.drawer_body].reshape(3, 3)
        p = R.T @ (d.xpos[self.ball_bodies[index]] - d.xpos[self.drawer_body])
        return bool(
            -Drawer.INNER_DEPTH <= p[0] <= 0.0
            and abs(p[1]) <= Drawer.INNER_HALF_WIDTH
            and Drawer.FLOOR_Z - 0.01 <= p[2] <= Drawer.WALL_TOP_Z + 0.02
        )
