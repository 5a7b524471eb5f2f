"""The simulated furniture as boxes for rviz (pure; the geometry is the world description's,
the same the simulator builds its model from).

Boxes are (name, lo[3], hi[3], rgba) in the drawer frame (x out of the cabinet, origin at the
plate face, z up from the cabinet's foot) or the cabinet frame (the drawer frame when closed).
This is a display of the simulator's ground truth, never an input to control.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..common.world_description import SLOT_BOTTOM, SLOT_TOP, Drawer

PLATE_RGBA = (0.67, 0.55, 0.41, 1.0)
INNER_RGBA = (0.78, 0.74, 0.69, 1.0)
CARCASS_RGBA = (0.55, 0.45, 0.35, 0.35)  # see-through, so the drawer inside stays visible
HANDLE_RGBA = (0.7, 0.7, 0.72, 1.0)


@dataclass(frozen=True)
class Box:
    name: str
    lo: tuple
    hi: tuple
    rgba: tuple

    @property
    def centre(self):
        return tuple(0.5 * (np.asarray(self.lo) + np.asarray(self.hi)))

    @property
    def size(self):
        return tuple(np.asarray(self.hi) - np.asarray(self.lo))


def drawer_boxes(handle_radius, handle_length, handle_proud):
    t, w, hw = Drawer.PLATE_THICKNESS, Drawer.WALL, Drawer.INNER_HALF_WIDTH
    d, fz, tz, pw = Drawer.INNER_DEPTH, Drawer.FLOOR_Z, Drawer.WALL_TOP_Z, Drawer.PLATE_HALF_WIDTH
    hz, half = Drawer.HANDLE_Z, handle_length / 2
    return [
        Box("front", (-t, -pw, SLOT_BOTTOM + 0.003), (0, pw, SLOT_TOP - 0.003), PLATE_RGBA),
        Box("bottom", (-d - w, -hw - w, fz - w), (-t, hw + w, fz), INNER_RGBA),
        Box("side_l", (-d - w, hw, fz), (-t, hw + w, tz), INNER_RGBA),
        Box("side_r", (-d - w, -hw - w, fz), (-t, -hw, tz), INNER_RGBA),
        Box("back", (-d - w, -hw, fz), (-d, hw, tz), INNER_RGBA),
        Box(
            "handle",
            (handle_proud - handle_radius, -half, hz - handle_radius),
            (handle_proud + handle_radius, half, hz + handle_radius),
            HANDLE_RGBA,
        ),
    ]


def cabinet_boxes(depth, width, height, plinth_height):
    D, W2, H = depth, width / 2, height
    side = W2 - 0.03
    boxes = [
        Box("top", (-D, -W2, SLOT_TOP), (0, W2, H), CARCASS_RGBA),
        Box("side_l", (-D, side, 0), (0, W2, SLOT_TOP), CARCASS_RGBA),
        Box("side_r", (-D, -W2, 0), (0, -side, SLOT_TOP), CARCASS_RGBA),
        Box("lower", (-D, -side, 0), (0, side, SLOT_BOTTOM), CARCASS_RGBA),
    ]
    if plinth_height > 1e-3:
        boxes.append(Box("plinth", (-D, -W2, -plinth_height), (0, W2, 0), CARCASS_RGBA))
    return boxes


def cabinet_position(drawer_position, drawer_x_axis, opening):
    """The cabinet frame's origin: the drawer frame's origin pushed back by the opening."""
    return np.asarray(drawer_position, float) - float(opening) * np.asarray(drawer_x_axis, float)
