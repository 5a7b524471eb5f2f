"""Synthetic scenes with known ground truth, for tests and benchmarks while no simulator images
exist: a textured drawer front rendered for any camera pose by a plane homography, and top-down
drawer-floor scenes with shaded fluorescent tennis balls, partial occlusion and aligned depth.

`PlaneSceneRenderer` is a "camera pose -> image" callable of the kind `record` drives; the
simulator's renderer plugs into the same place.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from .geometry import intrinsics

# Simulator tennis ball colour (config/sim/world.yaml rgba 0.80, 1.0, 0.10) in BGR order.
BALL_BGR = np.array([0.10, 1.0, 0.80])
BALL_RADIUS_M = 0.0335


def _noise_texture(rng, shape, scale_px, low, high):
    """Smooth random blobs: upsampled uniform noise, per channel ranges low..high (BGR)."""
    small = rng.random((max(2, shape[0] // scale_px), max(2, shape[1] // scale_px), 3))
    big = cv2.resize(small, (shape[1], shape[0]), interpolation=cv2.INTER_CUBIC)
    low, high = np.asarray(low, float), np.asarray(high, float)
    return np.clip(low + big * (high - low), 0, 255).astype(np.uint8)


def drawer_scene_texture(seed: int = 7, px_per_m: int = 1600) -> tuple[np.ndarray, float]:
    """A 2.0 x 1.5 m wall with a cabinet: drawer front plate, handle bar, screws, a poster.

    Returns (texture BGR, metres per texture pixel). Fixed seed: it is the *world*, the same in
    training and testing; what varies between views is the camera pose, lighting and noise.
    """
    rng = np.random.default_rng(seed)
    k = px_per_m / 800.0  # the layout below is drawn in units of 1.25 mm

    def q(value):
        return int(round(value * k))

    h, w = int(1.5 * px_per_m), int(2.0 * px_per_m)
    tex = _noise_texture(rng, (h, w), q(40), (150, 160, 170), (200, 205, 215))  # plaster wall
    for _ in range(250):  # speckle so the wall has SIFT texture at every distance
        c = (int(rng.integers(0, w)), int(rng.integers(0, h)))
        cv2.circle(tex, c, q(rng.integers(2, 10)), rng.integers(60, 230, 3).tolist(), -1)
    tex[q(100) : q(400), q(150) : q(390)] = _noise_texture(
        rng, (q(300), q(240)), q(12), (30, 30, 30), (250, 250, 250)
    )  # poster
    # Cabinet body and drawer front plate (wood-like stripes), centred on the texture.
    cx, cy = w // 2, h // 2
    cv2.rectangle(tex, (cx - q(400), cy - q(350)), (cx + q(400), cy + q(550)), (40, 70, 110), -1)
    ph, pw = q(360), q(640)
    rows = np.arange(ph)[:, None]
    shade = 120 + 30 * np.sin(rows / (7.0 * k) + rng.random()) + rng.normal(0, 6, (ph, 1))
    plate = np.clip(np.dstack([shade * 0.45, shade * 0.7, shade]) * np.ones((ph, pw, 1)), 0, 255)
    plate = cv2.add(
        plate.astype(np.uint8), _noise_texture(rng, (ph, pw), q(6), (0,) * 3, (40,) * 3)
    )
    for _ in range(160):  # knots and grain marks
        c = (int(rng.integers(0, pw)), int(rng.integers(0, ph)))
        axes = (q(rng.integers(4, 25)), q(rng.integers(2, 6)))
        cv2.ellipse(plate, c, axes, 0, 0, 360, rng.integers(20, 90, 3).tolist(), -1)
    for _ in range(400):  # small marks: texture for close-up views of the plate
        c = (int(rng.integers(0, pw)), int(rng.integers(0, ph)))
        cv2.circle(plate, c, int(rng.integers(1, 4)), rng.integers(30, 200, 3).tolist(), -1)
    tex[cy - q(300) : cy + q(60), cx - q(320) : cx + q(320)] = plate
    # Handle: metal bar with a highlight and two screws at the ends.
    cv2.rectangle(tex, (cx - q(60), cy - q(140)), (cx + q(60), cy - q(124)), (170, 170, 175), -1)
    cv2.line(tex, (cx - q(58), cy - q(136)), (cx + q(58), cy - q(136)), (235, 235, 240), q(3))
    for sx in (cx - q(52), cx + q(52)):
        cv2.circle(tex, (sx, cy - q(132)), q(6), (60, 60, 60), -1)
        cv2.line(tex, (sx - q(4), cy - q(132)), (sx + q(4), cy - q(132)), (200, 200, 200), 2)
    # A second, closed drawer below with a different look.
    tex[cy + q(120) : cy + q(500), cx - q(320) : cx + q(320)] = _noise_texture(
        rng, (q(380), q(640)), q(20), (20, 60, 90), (90, 130, 170)
    )
    return tex, 1.0 / px_per_m


class PlaneSceneRenderer:
    """Renders a texture lying in the world plane z = 0 (centred at the origin, texture rows
    along -y) for a camera pose T_world_camera (optical frame), via the plane homography."""

    def __init__(self, texture, metres_per_px, width=640, height=480, horizontal_fov_deg=69.0):
        self.texture = texture
        self.width, self.height = width, height
        self.K = intrinsics(width, height, horizontal_fov_deg)
        th, tw = texture.shape[:2]
        # texture pixel (col, row) -> plane point (X, Y) in metres
        self._S = np.array(
            [
                [metres_per_px, 0.0, -0.5 * tw * metres_per_px],
                [0.0, -metres_per_px, 0.5 * th * metres_per_px],
                [0.0, 0.0, 1.0],
            ]
        )

    def homography(self, T_world_camera: np.ndarray) -> np.ndarray:
        T_cw = np.linalg.inv(T_world_camera)
        Rt = np.column_stack([T_cw[:3, 0], T_cw[:3, 1], T_cw[:3, 3]])
        return self.K @ Rt @ self._S

    def __call__(self, T_world_camera: np.ndarray, rng: np.random.Generator | None = None):
        H = self.homography(T_world_camera)
        image = cv2.warpPerspective(
            self.texture,
            H,
            (self.width, self.height),
            flags=cv2.INTER_LINEAR,
            borderMode=cv2.BORDER_CONSTANT,
            borderValue=(90, 90, 90),
        )
        if rng is not None:  # lighting and sensor noise differ between captures
            gain = rng.uniform(0.8, 1.2)
            bias = rng.uniform(-15, 15)
            noisy = image.astype(np.float32) * gain + bias
            noisy += rng.normal(0.0, 3.0, noisy.shape).astype(np.float32)
            image = np.clip(noisy, 0, 255).astype(np.uint8)
        return image


@dataclass
class BallTruth:
    u: float
    v: float
    radius_px: float
    position: np.ndarray  # ball centre, camera optical frame, metres
    visible_fraction: float


@dataclass
class BallScene:
    image: np.ndarray  # BGR uint8
    depth_mm: np.ndarray  # uint16, 0 = no depth
    K: np.ndarray
    balls: list[BallTruth]


def render_ball_scene(
    rng: np.random.Generator,
    n_balls: int | None = None,
    width: int = 640,
    height: int = 480,
    camera_height_m: float | None = None,
    occluders: int = 2,
    ball_bgr: np.ndarray = BALL_BGR,
    min_separation: float = 2.3,
) -> BallScene:
    """A top-down view onto a drawer floor with 0..4 tennis balls, distractors and occluders.

    The camera looks straight down from `camera_height_m` (0.25..0.6 m if None). Balls are
    Lambert-shaded spheres with a seam and noise; occluders (gripper fingers, the drawer edge)
    reach in from the image borders and cover parts of some balls. Ground truth lists balls
    with >= 5 % of their disc visible.
    """
    K = intrinsics(width, height, 69.0)
    f = K[0, 0]
    h = rng.uniform(0.25, 0.6) if camera_height_m is None else camera_height_m
    n = int(rng.integers(0, 5)) if n_balls is None else n_balls
    floor = _noise_texture(rng, (height, width), 25, (60, 100, 140), (110, 150, 190))  # wood
    for _ in range(40):
        y = int(rng.integers(0, height))
        cv2.line(floor, (0, y), (width, y + int(rng.integers(-30, 30))), (50, 80, 115), 1)
    for _ in range(6):  # distractors: red, blue and a dull yellow (not fluorescent) object
        c = (int(rng.integers(0, width)), int(rng.integers(0, height)))
        color = [(40, 40, 200), (200, 80, 40), (40, 160, 190)][int(rng.integers(0, 3))]
        cv2.circle(floor, c, int(rng.integers(10, 40)), color, -1)
    image = floor.astype(np.float32)
    depth = np.full((height, width), h, np.float64)
    light = np.array([-0.3, -0.4, -0.85])  # toward the light, which is near the camera
    light /= np.linalg.norm(light)
    r = BALL_RADIUS_M
    centres = []
    truths = []
    vv, uu = np.mgrid[0:height, 0:width].astype(np.float64)
    for _ in range(n):
        for _attempt in range(50):  # balls do not overlap and stay mostly in the image
            z = h - r
            x = (rng.uniform(0.05, 0.95) * width - K[0, 2]) * z / f
            y = (rng.uniform(0.05, 0.95) * height - K[1, 2]) * z / f
            if all(np.hypot(x - cx, y - cy) > min_separation * r for cx, cy in centres):
                break
        else:
            continue
        centres.append((x, y))
        uc, vc = f * x / z + K[0, 2], f * y / z + K[1, 2]
        rp = f * r / np.sqrt(z * z - r * r)
        # shade only the ball's bounding window (speed); `inside` is kept full size
        u0, u1 = max(0, int(uc - rp) - 1), min(width, int(uc + rp) + 2)
        v0, v1 = max(0, int(vc - rp) - 1), min(height, int(vc + rp) + 2)
        uw, vw = uu[v0:v1, u0:u1], vv[v0:v1, u0:u1]
        d2 = (uw - uc) ** 2 + (vw - vc) ** 2
        window = d2 <= rp * rp
        inside = np.zeros((height, width), bool)
        inside[v0:v1, u0:u1] = window
        # surface normal from the disc coordinate (orthographic approximation per ball)
        nx, ny = (uw - uc) / rp, (vw - vc) / rp
        nz = -np.sqrt(np.clip(1.0 - nx * nx - ny * ny, 0.0, 1.0))
        lambert = np.clip(nx * light[0] + ny * light[1] + nz * light[2], 0, 1)
        shade = 0.35 + 0.65 * lambert
        # brightness and a little desaturation (specular, white balance) differ per ball
        white = rng.uniform(0.0, 0.2)
        ball_rgb = ((1 - white) * ball_bgr + white) * 255.0 * rng.uniform(0.85, 1.0)
        colour = shade[..., None] * ball_rgb[None, None, :]
        colour += rng.normal(0, 6, colour.shape)
        seam = window & (np.abs(np.hypot(nx - 0.3, ny + 0.2) - 0.7) < 0.05)
        colour[seam] = colour[seam] * 0.85 + 255 * 0.15
        patch = image[v0:v1, u0:u1]
        patch[window] = colour[window]
        surface = z - np.sqrt(np.clip(r * r - d2 * (z / f) ** 2, 0, None))
        dpatch = depth[v0:v1, u0:u1]
        dpatch[window] = np.minimum(dpatch[window], surface[window])
        truths.append((uc, vc, rp, np.array([x, y, z]), inside))
    occluded = np.zeros((height, width), bool)
    for _ in range(int(rng.integers(0, occluders + 1))):
        # fingers / the drawer edge: grey bars reaching in from an image border
        length, thickness = int(rng.integers(60, 260)), int(rng.integers(20, 70))
        side = int(rng.integers(0, 4))
        along = int(rng.integers(0, width if side < 2 else height))
        if side == 0:  # top
            corners = (along, 0), (along + thickness, length)
        elif side == 1:  # bottom
            corners = (along, height - length), (along + thickness, height)
        elif side == 2:  # left
            corners = (0, along), (length, along + thickness)
        else:  # right
            corners = (width - length, along), (width, along + thickness)
        mask = np.zeros((height, width), np.uint8)
        cv2.rectangle(mask, *corners, 255, -1)
        bar = mask > 0
        image[bar] = rng.uniform(70, 160)
        depth[bar] = h * rng.uniform(0.4, 0.7)
        occluded |= bar
    image = np.clip(image + rng.normal(0, 2.5, image.shape), 0, 255).astype(np.uint8)
    image = cv2.GaussianBlur(image, (3, 3), 0)
    depth_mm = np.round(depth * 1000.0).astype(np.uint16)
    balls = []
    for uc, vc, rp, p, inside in truths:
        visible = float((inside & ~occluded).sum()) / max(1, int(inside.sum()))
        if visible >= 0.05:
            balls.append(BallTruth(uc, vc, rp, p, visible))
    return BallScene(image, depth_mm, K, balls)
