"""Bag-of-SIFT image descriptor: SIFT keypoints on a downscaled grey image, a k-means visual
vocabulary, and an L1-normalised histogram of visual words (Yang et al. 2008, as in the paper)."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import cv2
import numpy as np
from sklearn.cluster import MiniBatchKMeans

from .errors import VisionChecker

SIFT_DESCRIPTOR_SIZE = 128


@dataclass(frozen=True)
class DescriptorParams:
    """Preprocessing that must be identical at training and at run time (stored in the model)."""

    image_scale: float = 0.4  # downscale before SIFT: 640x480 -> 256x192 keeps >= 30 Hz on a core
    max_keypoints: int = 200  # SIFT keeps the strongest; describing them is half the cost
    vocabulary_size: int = 200
    min_keypoints: int = 5  # fewer keypoints than this is no evidence, not a confident class
    expected_width: int = 0  # 0: any size; otherwise images of another size are rejected
    expected_height: int = 0

    @classmethod
    def from_dict(cls, values: dict, source: str) -> DescriptorParams:
        """Parameters from a mapping (defaults for absent keys); VisionParamError names the
        source, the key and the value of a bad or unknown one."""
        c = VisionChecker(source, values)
        out = asdict(cls())
        limits = {"image_scale": (0.05, 1.0, False), "max_keypoints": (2, math.inf, True)}
        limits |= {"vocabulary_size": (2, math.inf, True), "min_keypoints": (1, math.inf, True)}
        limits |= {"expected_width": (0, math.inf, True), "expected_height": (0, math.inf, True)}
        for key, (lo, hi, integer) in limits.items():
            if key in values:
                out[key] = c.number(key, lo, hi, integer)
        c.finish()
        return cls(**out)


def image_rejection(image, params: DescriptorParams) -> str | None:
    """Why `image` cannot be used as an HxWx3 uint8 BGR colour image, or None if it can."""
    if not isinstance(image, np.ndarray):
        return f"not an image array ({type(image).__name__})"
    if image.dtype != np.uint8:
        return f"wrong dtype {image.dtype} (need uint8)"
    if image.ndim != 3 or image.shape[2] != 3:
        return f"wrong shape {image.shape} (need HxWx3 BGR)"
    if image.shape[0] < 16 or image.shape[1] < 16:
        return f"empty or tiny image {image.shape[1]}x{image.shape[0]}"
    if params.expected_width and params.expected_height:
        if (image.shape[1], image.shape[0]) != (params.expected_width, params.expected_height):
            return (
                f"wrong size {image.shape[1]}x{image.shape[0]} "
                f"(model trained on {params.expected_width}x{params.expected_height})"
            )
    return None


class SiftExtractor:
    """SIFT descriptors of a BGR image after the model's downscaling."""

    def __init__(self, params: DescriptorParams):
        self.params = params
        self._sift = cv2.SIFT_create(nfeatures=params.max_keypoints)

    def descriptors(self, image_bgr: np.ndarray) -> np.ndarray:
        """(N, 128) float32 descriptors, N <= max_keypoints (N may be 0)."""
        grey = cv2.cvtColor(image_bgr, cv2.COLOR_BGR2GRAY)
        if self.params.image_scale != 1.0:
            grey = cv2.resize(
                grey,
                None,
                fx=self.params.image_scale,
                fy=self.params.image_scale,
                interpolation=cv2.INTER_AREA,
            )
        _, desc = self._sift.detectAndCompute(grey, None)
        if desc is None:
            return np.empty((0, SIFT_DESCRIPTOR_SIZE), np.float32)
        # SIFT's nfeatures can be exceeded by keypoints with equal response; the cap is a contract.
        return desc[: self.params.max_keypoints]


def build_vocabulary(descriptors: np.ndarray, size: int, seed: int) -> np.ndarray:
    """(size, 128) float32 cluster centres of the descriptors (k-means, mini-batch)."""
    if len(descriptors) < size:
        raise ValueError(f"{len(descriptors)} SIFT descriptors are too few for {size} words")
    kmeans = MiniBatchKMeans(
        n_clusters=size, random_state=seed, batch_size=4096, n_init=3, max_iter=200
    )
    kmeans.fit(descriptors.astype(np.float32))
    return kmeans.cluster_centers_.astype(np.float32)


def word_histogram(descriptors: np.ndarray, vocabulary: np.ndarray) -> np.ndarray:
    """L1-normalised histogram of nearest visual words; all zeros when there are no descriptors."""
    histogram = np.zeros(len(vocabulary), np.float64)
    if len(descriptors) == 0:
        return histogram
    # Squared distances via |a|^2 - 2ab + |b|^2: one matrix product, fast enough at 300x200.
    d = descriptors.astype(np.float32)
    dist = (
        np.einsum("ij,ij->i", d, d)[:, None]
        - 2.0 * d @ vocabulary.T
        + np.einsum("ij,ij->i", vocabulary, vocabulary)[None, :]
    )
    words = np.argmin(dist, axis=1)
    np.add.at(histogram, words, 1.0)
    return histogram / histogram.sum()
