"""Off-screen rendering of the wrist RGB-D camera (MUJOCO_GL=egl) and its camera_info.

One mjr_render gives colour and depth together (one read of both buffers), which halves the
cost of rendering them separately. A CameraRenderer owns a GL context: create and use it on one
thread only. It renders from its own MjData copy, so the physics state is never touched.
"""

import mujoco
import numpy as np

from online_behavior_selection.simulation.model_builder import CAMERA_NAME


def intrinsics(cam):
    """(fx, fy, cx, cy) of the rendered image (square pixels, principal point at the centre)."""
    return cam.focal_px, cam.focal_px, (cam.width - 1) / 2.0, (cam.height - 1) / 2.0


class CameraRenderer:
    def __init__(self, model, cam):
        self.model = model
        self.cam = cam
        self.width, self.height = cam.width, cam.height
        self.gl = mujoco.GLContext(self.width, self.height)
        self.gl.make_current()
        self.context = mujoco.MjrContext(model, mujoco.mjtFontScale.mjFONTSCALE_100)
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN, self.context)
        self.context.readDepthMap = mujoco.mjtDepthMap.mjDEPTH_ZEROFAR
        self.scene = mujoco.MjvScene(model, maxgeom=500)
        self.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = False
        self.scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = False
        self.scene.flags[mujoco.mjtRndFlag.mjRND_SKYBOX] = False
        self.option = mujoco.MjvOption()
        self.option.sitegroup[:] = 0  # sites are markers for us, not things a camera sees
        self.camera = mujoco.MjvCamera()
        self.camera.type = mujoco.mjtCamera.mjCAMERA_FIXED
        self.camera.fixedcamid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, CAMERA_NAME)
        self.rect = mujoco.MjrRect(0, 0, self.width, self.height)
        self.data = mujoco.MjData(model)
        self._rgb = np.empty((self.height, self.width, 3), np.uint8)
        self._depth = np.empty((self.height, self.width), np.float32)
        extent = model.stat.extent
        self.near = model.vis.map.znear * extent
        self.far = model.vis.map.zfar * extent

    def render(self, qpos):
        """(rgb uint8 HxWx3, depth uint16 HxW in mm, 0 = no reading) for the state qpos."""
        m, d = self.model, self.data
        d.qpos[:] = qpos
        mujoco.mj_kinematics(m, d)
        mujoco.mj_camlight(m, d)
        self.gl.make_current()
        mujoco.mjv_updateScene(
            m, d, self.option, None, self.camera, mujoco.mjtCatBit.mjCAT_ALL, self.scene
        )
        mujoco.mjr_render(self.rect, self.scene, self.context)
        mujoco.mjr_readPixels(self._rgb, self._depth, self.rect, self.context)
        rgb = np.flipud(self._rgb).copy()
        # zero-far depth map: d = n (f - z) / (z (f - n)), so z = n f / (n + d (f - n))
        raw = np.flipud(self._depth)
        n, f = np.float32(self.near), np.float32(self.far)
        z = (n * f) / (n + raw * (f - n))
        valid = (z >= self.cam.depth_min) & (z <= self.cam.depth_max)
        depth_mm = np.where(valid, np.round(z * 1000.0), 0).astype(np.uint16)
        return rgb, depth_mm

    def close(self):
        self.context.free()
        self.gl.free()
