"""The wrist camera renders non-empty colour and aligned depth matching its camera_info."""

import mujoco
import numpy as np

from online_behavior_selection.simulation.camera import CameraRenderer, intrinsics
from online_behavior_selection.simulation.model_builder import CAMERA_NAME
from online_behavior_selection.simulation.world import World


def test_colour_and_depth_match_intrinsics(params):
    world = World(params, "drawer", seed=0)
    renderer = CameraRenderer(world.model, params.camera)
    try:
        rgb, depth = renderer.render(world.data.qpos)
    finally:
        renderer.close()
    cam = params.camera
    assert rgb.shape == (cam.height, cam.width, 3) and rgb.dtype == np.uint8
    assert depth.shape == (cam.height, cam.width) and depth.dtype == np.uint16
    assert rgb.std() > 20.0  # textured furniture, not a blank frame
    assert (depth > 0).mean() > 0.5
    fx, fy, cx, cy = intrinsics(cam)
    m, d = world.model, world.data
    cam_id = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_CAMERA, CAMERA_NAME)
    # the optical frame: MuJoCo's camera frame turned by pi about x (z forward, y down)
    R_opt = d.cam_xmat[cam_id].reshape(3, 3) @ np.diag([1.0, -1.0, -1.0])
    origin = d.cam_xpos[cam_id]
    checked = 0
    for u, v in [(320, 240), (100, 380), (540, 300), (200, 150)]:
        ray_opt = np.array([(u - cx) / fx, (v - cy) / fy, 1.0])
        ray = R_opt @ ray_opt
        geom = np.zeros(1, np.int32)
        own_body = m.cam_bodyid[cam_id]  # the camera's housing is behind the lens plane
        dist = mujoco.mj_ray(m, d, origin, ray / np.linalg.norm(ray), None, 1, own_body, geom)
        if dist < 0 or depth[v, u] == 0:
            continue
        z_expected = dist / np.linalg.norm(ray_opt)  # along the optical axis
        assert abs(depth[v, u] / 1000.0 - z_expected) < 0.01, (u, v)
        checked += 1
    assert checked >= 3
