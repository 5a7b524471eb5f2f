"""Tennis-ball detector (paper Sec. IV-B): back-projection of a hue-saturation histogram built
from recorded ball patches, threshold, erode-dilate, blobs (contours), and each ball's 3-D centre
from the aligned depth image and the camera intrinsics (camera optical frame)."""

from __future__ import annotations

import datetime
import json
from dataclasses import asdict, dataclass

import cv2
import numpy as np

from ..common.atomic_write import atomic_output
from .errors import VisionDataError, require

HISTOGRAM_FORMAT_VERSION = 1
HUE_RANGE = (0, 180)  # OpenCV 8-bit hue
SATURATION_RANGE = (0, 256)


@dataclass(frozen=True)
class BallDetectorParams:
    # Hysteresis on the back-projection (0..255): blobs above the low threshold are kept only if
    # they contain pixels above the seed threshold, so shaded ball sides count without the floor.
    backprojection_threshold: int = 90
    seed_threshold: int = 150
    smoothing_px: int = 5  # disc filter on the back-projection before thresholding (0: off)
    erode_iterations: int = 2
    dilate_iterations: int = 2
    kernel_px: int = 3
    min_radius_px: float = 6.0
    max_radius_px: float = 200.0
    min_fill: float = 0.45  # blob area / enclosing-circle area; partial occlusion lowers it
    ball_radius_m: float = 0.0335
    # accepted ratio of pixel radius to the radius the depth predicts (rejects wrong-size blobs)
    radius_ratio_range: tuple[float, float] = (0.5, 1.6)
    min_saturation: int = 60  # pixels below it never vote (grey, white, black)
    min_value: int = 40

    @classmethod
    def from_dict(cls, values: dict, source: str) -> BallDetectorParams:
        known = set(asdict(cls()))
        for key in values:
            require(key in known, source, key, values[key], f"unknown key (known: {sorted(known)})")
        values = dict(values)
        if "radius_ratio_range" in values:
            rr = values["radius_ratio_range"]
            require(
                isinstance(rr, list | tuple) and len(rr) == 2,
                source,
                "radius_ratio_range",
                rr,
                "need [low, high]",
            )
            values["radius_ratio_range"] = (float(rr[0]), float(rr[1]))
        params = cls(**values)
        params.validate(source)
        return params

    def validate(self, source: str) -> None:
        def check(key, ok, what):
            require(ok, source, key, getattr(self, key), what)

        def is_num(v):
            return isinstance(v, int | float) and not isinstance(v, bool)

        t = self.backprojection_threshold
        check("backprojection_threshold", isinstance(t, int) and 1 <= t <= 254, "need 1..254")
        st = self.seed_threshold
        check("seed_threshold", isinstance(st, int) and t <= st <= 254, "need threshold..254")
        for key in ("smoothing_px", "erode_iterations", "dilate_iterations"):
            v = getattr(self, key)
            check(key, isinstance(v, int) and 0 <= v <= 50, "need an integer 0..50")
        check("kernel_px", isinstance(self.kernel_px, int) and self.kernel_px >= 1, "need >= 1")
        check("min_radius_px", is_num(self.min_radius_px) and self.min_radius_px > 0, "need > 0")
        check(
            "max_radius_px",
            is_num(self.max_radius_px) and self.max_radius_px > self.min_radius_px,
            "need > min_radius_px",
        )
        check("min_fill", is_num(self.min_fill) and 0 < self.min_fill <= 1, "need 0 < x <= 1")
        check("ball_radius_m", is_num(self.ball_radius_m) and self.ball_radius_m > 0, "need > 0")
        lo, hi = self.radius_ratio_range
        check("radius_ratio_range", 0 < lo < 1 < hi, "need 0 < low < 1 < high")
        for key in ("min_saturation", "min_value"):
            v = getattr(self, key)
            check(key, isinstance(v, int) and 0 <= v <= 255, "need 0..255")


@dataclass
class Ball:
    u: float  # pixel centre, column
    v: float  # pixel centre, row
    radius_px: float
    position: tuple[float, float, float]  # ball centre, camera optical frame, m; NaN: no depth
    score: float  # 0..1: mean back-projection in the blob times its circular fill


# --- hue-saturation histograms from recorded patches ------------------------------------------
@dataclass
class BallHistogram:
    histogram: np.ndarray  # float32 (hue_bins, saturation_bins), max 255
    metadata: dict

    @property
    def bins(self) -> tuple[int, int]:
        return self.histogram.shape


def patch_mask(patch: np.ndarray) -> np.ndarray:
    """Patches are square crops centred on a ball: the inscribed disc (90 %) is the ball."""
    h, w = patch.shape[:2]
    mask = np.zeros((h, w), np.uint8)
    cv2.circle(mask, (w // 2, h // 2), int(0.45 * min(h, w)), 255, -1)
    return mask


def histogram_from_patches(
    patches: list[np.ndarray],
    hue_bins: int = 30,
    saturation_bins: int = 32,
    compression: float = 0.5,
    params: BallDetectorParams | None = None,
    metadata: dict | None = None,
) -> BallHistogram:
    """H-S histogram of the ball pixels of BGR patches, normalised to a maximum of 255."""
    params = params or BallDetectorParams()
    if not patches:
        raise VisionDataError("ball histogram: no patches given")
    total = np.zeros((hue_bins, saturation_bins), np.float32)
    for patch in patches:
        hsv = cv2.cvtColor(patch, cv2.COLOR_BGR2HSV)
        mask = patch_mask(patch) & _colourful(hsv, params)
        total += cv2.calcHist(
            [hsv], [0, 1], mask, [hue_bins, saturation_bins], [*HUE_RANGE, *SATURATION_RANGE]
        )
    if total.max() <= 0:
        raise VisionDataError("ball histogram: the patches hold no saturated pixels")
    # A raw histogram is dominated by the lit side's few bins; blurring over neighbouring bins
    # and a power < 1 let the shaded side and unseen lighting still vote.
    total = cv2.GaussianBlur(total, (3, 3), 0) ** compression
    cv2.normalize(total, total, 0, 255, cv2.NORM_MINMAX)
    meta = {
        "format_version": HISTOGRAM_FORMAT_VERSION,
        "patches": len(patches),
        "created_utc": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
    }
    meta.update(metadata or {})
    return BallHistogram(total, meta)


def save_histogram(path: str, histogram: BallHistogram) -> None:
    """npz with `histogram` and `metadata_json`, written atomically."""
    with atomic_output(path, suffix=".npz") as tmp:  # savez would append .npz to another name
        np.savez(
            tmp,
            histogram=histogram.histogram.astype(np.float32),
            metadata_json=np.array(json.dumps(histogram.metadata)),
        )


def load_histogram(path: str) -> BallHistogram:
    try:
        with np.load(path, allow_pickle=False) as data:
            hist = np.asarray(data["histogram"], np.float32)
            meta = json.loads(str(data["metadata_json"]))
    except FileNotFoundError:
        raise VisionDataError(f"{path}: ball histogram file not found") from None
    except KeyError as e:
        raise VisionDataError(f"{path}: ball histogram lacks key {e}") from None
    except Exception as e:
        raise VisionDataError(f"{path}: not a ball histogram ({type(e).__name__}: {e})") from None
    if meta.get("format_version") != HISTOGRAM_FORMAT_VERSION:
        raise VisionDataError(
            f"{path}: ball histogram format_version {meta.get('format_version')!r}, "
            f"this code reads {HISTOGRAM_FORMAT_VERSION}"
        )
    if hist.ndim != 2 or hist.max() <= 0 or not np.all(np.isfinite(hist)):
        raise VisionDataError(f"{path}: ball histogram shape {hist.shape} or values unusable")
    return BallHistogram(hist, meta)


def _colourful(hsv: np.ndarray, params: BallDetectorParams) -> np.ndarray:
    return cv2.inRange(hsv, (0, params.min_saturation, params.min_value), (180, 255, 255))


# --- detection -------------------------------------------------------------------------------
def image_rejection(image, depth, K) -> str | None:
    """Why a colour/depth/intrinsics triple cannot be used, or None (depth may be None)."""
    if not isinstance(image, np.ndarray) or image.dtype != np.uint8:
        return "colour image is not a uint8 array"
    if image.ndim != 3 or image.shape[2] != 3 or image.shape[0] < 8 or image.shape[1] < 8:
        return f"colour image has shape {image.shape} (need HxWx3 BGR)"
    if depth is not None:
        if not isinstance(depth, np.ndarray) or depth.dtype not in (np.uint16, np.float32):
            return "depth image is not uint16 (mm) or float32 (m)"
        if depth.shape != image.shape[:2]:
            return f"depth {depth.shape} not aligned to colour {image.shape[:2]}"
    K = np.asarray(K, float) if K is not None else None
    if K is None or K.shape != (3, 3) or K[0, 0] <= 0 or K[1, 1] <= 0:
        return "camera matrix K missing or invalid"
    return None


class BallDetector:
    def __init__(self, histogram: BallHistogram, params: BallDetectorParams | None = None):
        self.histogram = histogram
        self.params = params or BallDetectorParams()
        p = self.params
        self._kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (p.kernel_px, p.kernel_px))
        self._close = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (7, 7))
        self._smooth = (
            cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (p.smoothing_px, p.smoothing_px)).astype(
                np.float32
            )
            / float(p.smoothing_px**2 * np.pi / 4.0)
            if p.smoothing_px > 1
            else None
        )
        self.last_rejection: str | None = None

    def backprojection(self, image_bgr: np.ndarray) -> np.ndarray:
        hsv = cv2.cvtColor(image_bgr, cv2.COLOR_BGR2HSV)
        back = cv2.calcBackProject(
            [hsv], [0, 1], self.histogram.histogram, [*HUE_RANGE, *SATURATION_RANGE], 1
        )
        back &= _colourful(hsv, self.params)
        if self._smooth is not None:
            back = cv2.filter2D(back, -1, self._smooth)
        return back

    def detect(
        self, image_bgr: np.ndarray, depth: np.ndarray | None, K: np.ndarray
    ) -> list[Ball] | None:
        """Balls in the image, best score first; None (last_rejection set) on unusable input.

        depth: aligned to colour, uint16 millimetres (0 = missing) or float32 metres (0/NaN =
        missing), or None; balls without valid depth get a NaN position.
        """
        reason = image_rejection(image_bgr, depth, K)
        self.last_rejection = reason
        if reason is not None:
            return None
        p = self.params
        K = np.asarray(K, float)
        image_bgr = np.ascontiguousarray(image_bgr)  # views (flipped, cropped) are fine too
        back = self.backprojection(image_bgr)
        _, mask = cv2.threshold(back, p.backprojection_threshold, 255, cv2.THRESH_BINARY)
        if p.seed_threshold > p.backprojection_threshold:
            count, labels = cv2.connectedComponents(mask, connectivity=8)
            seeded = np.zeros(count, bool)
            seeded[np.unique(labels[back > p.seed_threshold])] = True
            seeded[0] = False
            mask = np.where(seeded[labels], 255, 0).astype(np.uint8)
        if p.erode_iterations:
            mask = cv2.erode(mask, self._kernel, iterations=p.erode_iterations)
        if p.dilate_iterations:
            mask = cv2.dilate(mask, self._kernel, iterations=p.dilate_iterations)
        contours, _ = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
        depth_m = _depth_in_metres(depth)
        circles = [(cv2.minEnclosingCircle(c), c) for c in contours]
        balls: list[Ball] = []

        def inside_accepted(u, v):  # e.g. the cap that a ball's seam cuts off: that ball
            return any(np.hypot(u - b.u, v - b.v) < b.radius_px for b in balls)

        for ((u, v), radius), contour in sorted(circles, key=lambda c: -c[0][1]):
            if radius < p.min_radius_px or inside_accepted(u, v):
                continue
            x, y, w, h = cv2.boundingRect(contour)
            roi = _Roi(x, y, w, h, mask, back, depth_m)
            hull = np.zeros((h, w), np.uint8)
            cv2.drawContours(hull, [cv2.convexHull(contour) - [x, y]], -1, 255, -1)
            # Fill of the convex hull: a ball's seam or highlight cuts the blob but not its hull.
            fill = cv2.countNonZero(hull) / (np.pi * radius * radius)
            verdict = "not round"
            if fill >= p.min_fill and radius <= p.max_radius_px:
                ball, verdict = self._measure(u, v, radius, fill, hull, roi, K)
                if ball is not None:
                    balls.append(ball)
                    continue
            if verdict == "too small":
                continue
            # Too big or not round for one ball: touching balls. One ball per peak of the
            # distance transform of the blob (its seams closed first).
            solid = np.zeros((h + 2, w + 2), np.uint8)
            cv2.drawContours(solid, [contour - [x - 1, y - 1]], -1, 255, -1)
            solid = cv2.morphologyEx(solid, cv2.MORPH_CLOSE, self._close)
            for pu, pv, pr in _distance_peaks(solid, p.min_radius_px):
                pu, pv = pu + x - 1, pv + y - 1
                if inside_accepted(pu, pv):
                    continue
                disc = np.zeros((h, w), np.uint8)
                cv2.circle(disc, (int(round(pu - x)), int(round(pv - y))), int(pr), 255, -1)
                ball, _ = self._measure(pu, pv, pr, 1.0, disc & hull, roi, K)
                if ball is not None:
                    balls.append(ball)
        balls.sort(key=lambda b: -b.score)
        return balls

    def _measure(self, u, v, radius, fill, region, roi, K):
        """(Ball, "ok"), or (None, "too small" | "too big") when the depth says the circle
        cannot be one ball at that distance."""
        p = self.params
        strength = float(cv2.mean(roi.back, region)[0]) / 255.0
        position = (float("nan"),) * 3
        if roi.depth is not None:
            colour_region = region & roi.mask  # occluders in front are not ball-coloured
            surface = _blob_depth(roi.depth, colour_region)
            if surface is not None:
                ratio = radius / (K[0, 0] * p.ball_radius_m / surface)
                lo, hi = p.radius_ratio_range
                if ratio < lo:
                    return None, "too small"
                if ratio > hi:
                    return None, "too big"
                position = _ball_centre(K, u, v, surface, p.ball_radius_m)
        score = min(1.0, strength * min(1.0, fill / 0.785 + 0.215))
        return Ball(float(u), float(v), float(radius), position, score), "ok"


class _Roi:
    """Views of the full-image arrays inside one blob's bounding box."""

    def __init__(self, x, y, w, h, mask, back, depth_m):
        self.mask = mask[y : y + h, x : x + w]
        self.back = back[y : y + h, x : x + w]
        self.depth = None if depth_m is None else depth_m[y : y + h, x : x + w]


def _distance_peaks(solid: np.ndarray, min_radius_px: float, max_peaks: int = 8):
    """(u, v, inscribed radius) of the discs that make up a blob, largest first."""
    dist = cv2.distanceTransform(solid, cv2.DIST_L2, 5)
    peaks = []
    first = None
    for _ in range(max_peaks):
        _, value, _, (pu, pv) = cv2.minMaxLoc(dist)
        first = value if first is None else first
        if value < max(min_radius_px, 0.5 * first):
            break
        peaks.append((float(pu), float(pv), float(value)))
        cv2.circle(dist, (pu, pv), int(1.5 * value), 0, -1)  # touching balls are 2 r apart
    return peaks


def _depth_in_metres(depth):
    if depth is None:
        return None
    if depth.dtype == np.uint16:
        return depth.astype(np.float32) * 0.001
    d = depth.astype(np.float32, copy=True)
    d[~np.isfinite(d)] = 0.0
    return d


def _blob_depth(depth_m: np.ndarray, blob: np.ndarray) -> float | None:
    """Depth of the ball's near surface: the 10th percentile of the blob's valid depths, because
    blob edges mix in the floor behind and occluders in front are excluded by the colour mask."""
    values = depth_m[(blob > 0) & (depth_m > 0)]
    if len(values) < 5:
        return None
    return float(np.percentile(values, 10))


def _ball_centre(K, u, v, surface_depth, radius):
    """Back-project the centre pixel at the surface depth, then step one radius along the ray."""
    ray = np.array([(u - K[0, 2]) / K[0, 0], (v - K[1, 2]) / K[1, 1], 1.0])
    surface_point = ray * surface_depth
    centre = surface_point + radius * ray / np.linalg.norm(ray)
    return (float(centre[0]), float(centre[1]), float(centre[2]))
