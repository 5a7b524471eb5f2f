"""Camera poses of the paper's training views, sampled from view-set specifications.

A view set is a dict (from YAML) with `label` (the SVM class), `kind`, `count` and the kind's
geometry, all in the robot base frame (metres, degrees):

- `distance`: views of `target` from `distance` (e.g. [0.9, 1.1], the drawer from ~1 m), the
  viewing direction within `azimuth_deg` / `elevation_deg` ranges around `direction` (unit
  vector from target to camera), looking at `target` jittered by `target_jitter_m`.
- `sphere`: positions in a ball of `radius_m` around `eye`, looking at `target` (the pre-grasp
  view; grasping views 1-3), orientation jitter `angle_deg`.
- `disk`: positions on a disk of `radius_m` around `eye` in the plane normal to the viewing
  direction (eye -> target), e.g. the camera touching the front plate above the handle.
- `top_down`: camera z pointing down (-z of the base) over `centre`, heights in `height_m`
  above it, positions within `half_extent_m` [x, y], yaw within `yaw_deg`; `randomize_scene`
  (default true) asks the renderer for a new ball arrangement before each view.

`up` (default [0, 0, 1]) is where the image top points, where the view kind does not fix it.
"""

from __future__ import annotations

import numpy as np

from .errors import VisionParamError, require
from .geometry import look_at, rotation_from_rotvec, transform

KINDS = {
    "distance": {"target", "direction", "distance", "azimuth_deg", "elevation_deg"},
    "sphere": {"eye", "target", "radius_m"},
    "disk": {"eye", "target", "radius_m"},
    "top_down": {"centre", "height_m", "half_extent_m"},
}
OPTIONAL = {"label", "kind", "count", "up", "angle_deg", "target_jitter_m", "yaw_deg"}
OPTIONAL |= {"randomize_scene", "x_axis"}


def _vector(spec, key, source, n=3):
    value = spec[key]
    ok = isinstance(value, list | tuple) and len(value) == n
    ok = ok and all(isinstance(v, int | float) for v in value)
    require(ok, source, key, value, f"need a list of {n} numbers")
    return np.asarray(value, float)


def _range(spec, key, source):
    value = spec[key] if key in spec else None
    ok = isinstance(value, list | tuple) and len(value) == 2
    ok = ok and all(isinstance(v, int | float) for v in value) and value[0] <= value[1]
    require(ok, source, key, value, "need [low, high] with low <= high")
    return float(value[0]), float(value[1])


def validate_view_set(spec: dict, source: str) -> None:
    """Check a view set fully, so a bad spec stops before any rendering."""
    require(isinstance(spec, dict), source, "view set", spec, "need a mapping")
    label = spec.get("label")
    require(isinstance(label, str) and label.strip() != "", source, "label", label, "need a name")
    kind = spec.get("kind")
    require(kind in KINDS, source, f"{label}.kind", kind, f"need one of {sorted(KINDS)}")
    for key in spec:
        require(key in KINDS[kind] | OPTIONAL, source, f"{label}.{key}", spec[key], "unknown key")
    for key in sorted(KINDS[kind]):
        require(key in spec, source, f"{label}.{key}", None, f"missing for kind {kind}")
    count = spec.get("count", 0)
    require(isinstance(count, int) and count >= 1, source, f"{label}.count", count, "need >= 1")
    sample_view_poses(spec, np.random.default_rng(0), source, count=1)


def sample_view_poses(spec: dict, rng: np.random.Generator, source: str, count=None):
    """`count` (default spec['count']) camera poses T_base_camera (4x4) for one view set."""
    label, kind = spec["label"], spec["kind"]
    n = spec["count"] if count is None else count
    up = _vector(spec, "up", source) if "up" in spec else np.array([0.0, 0.0, 1.0])
    angle = np.radians(float(spec.get("angle_deg", 0.0)))
    try:
        if kind == "distance":
            return [_distance_view(spec, rng, up, angle, source) for _ in range(n)]
        if kind in ("sphere", "disk"):
            return [_near_view(spec, rng, up, angle, source) for _ in range(n)]
        return [_top_down_view(spec, rng, source) for _ in range(n)]
    except VisionParamError:
        raise
    except (KeyError, TypeError, ValueError) as e:
        raise VisionParamError(f"{source}: view set {label}: {type(e).__name__}: {e}") from None


def _jitter_rotation(T, rng, angle):
    if angle <= 0:
        return T
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    return transform(T[:3, :3] @ rotation_from_rotvec(axis * angle * rng.random()), T[:3, 3])


def _distance_view(spec, rng, up, angle, source):
    target = _vector(spec, "target", source)
    direction = _vector(spec, "direction", source)
    direction /= np.linalg.norm(direction)
    d_lo, d_hi = _range(spec, "distance", source)
    (a_lo, a_hi), (e_lo, e_hi) = (
        _range(spec, "azimuth_deg", source),
        _range(spec, "elevation_deg", source),
    )
    # rotate `direction` by azimuth about `up`, then by elevation about the sideways axis
    azimuth, elevation = np.radians(rng.uniform(a_lo, a_hi)), np.radians(rng.uniform(e_lo, e_hi))
    side = np.cross(up, direction)
    side /= np.linalg.norm(side)
    d = rotation_from_rotvec(up / np.linalg.norm(up) * azimuth) @ direction
    d = rotation_from_rotvec(rotation_from_rotvec(up * azimuth) @ side * -elevation) @ d
    jitter = float(spec.get("target_jitter_m", 0.0))
    aim = target + rng.uniform(-jitter, jitter, 3)
    eye = target + d * rng.uniform(d_lo, d_hi)
    return _jitter_rotation(look_at(eye, aim, up), rng, angle)


def _near_view(spec, rng, up, angle, source):
    eye, target = _vector(spec, "eye", source), _vector(spec, "target", source)
    radius = float(spec["radius_m"])
    require(radius >= 0, source, f"{spec['label']}.radius_m", radius, "need >= 0")
    nominal = look_at(eye, target, up)
    if spec["kind"] == "sphere":
        direction = rng.normal(size=3)
        offset = direction / np.linalg.norm(direction) * radius * rng.random() ** (1 / 3)
    else:  # disk in the camera's image plane
        r, phi = radius * np.sqrt(rng.random()), rng.uniform(0, 2 * np.pi)
        offset = nominal[:3, :3] @ np.array([r * np.cos(phi), r * np.sin(phi), 0.0])
    T = look_at(eye + offset, target + offset, up) if spec["kind"] == "disk" else None
    if T is None:
        T = transform(nominal[:3, :3], eye + offset)
    return _jitter_rotation(T, rng, angle)


def _top_down_view(spec, rng, source):
    centre = _vector(spec, "centre", source)
    h_lo, h_hi = _range(spec, "height_m", source)
    half = _vector(spec, "half_extent_m", source, n=2)
    y_lo, y_hi = _range(spec, "yaw_deg", source) if "yaw_deg" in spec else (0.0, 0.0)
    x_axis = _vector(spec, "x_axis", source) if "x_axis" in spec else np.array([0.0, -1.0, 0.0])
    position = centre + np.array(
        [rng.uniform(-half[0], half[0]), rng.uniform(-half[1], half[1]), rng.uniform(h_lo, h_hi)]
    )
    z = np.array([0.0, 0.0, -1.0])
    x = x_axis - z * (x_axis @ z)
    x /= np.linalg.norm(x)
    R = np.column_stack([x, np.cross(z, x), z])
    yaw = np.radians(rng.uniform(y_lo, y_hi))
    R = rotation_from_rotvec(z * yaw) @ R
    return transform(R, position)
