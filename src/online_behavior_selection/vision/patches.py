"""Ball patches: the image's centre crop a patch is, and the PNG file it is kept in.

Shared by the offline (`record_views render-patches`) and live (`record_views patches`) modes,
which must crop and write patches alike for one histogram to be built from both."""

from __future__ import annotations

import cv2
import numpy as np

from ..common.atomic_write import atomic_output
from .errors import VisionDataError, VisionParamError


def centre_patch(image: np.ndarray, radius_px: int) -> np.ndarray:
    h, w = image.shape[:2]
    if 2 * radius_px > min(h, w):
        raise VisionParamError(f"patch_radius_px={radius_px}: larger than the image {w}x{h}")
    cy, cx = h // 2, w // 2
    return image[cy - radius_px : cy + radius_px, cx - radius_px : cx + radius_px].copy()


def write_png_atomic(path: str, image: np.ndarray) -> None:
    with atomic_output(path, suffix=".png") as tmp:  # imwrite picks the format by the ending
        if not cv2.imwrite(tmp, image):
            raise VisionDataError(f"{path}: cannot write PNG")
