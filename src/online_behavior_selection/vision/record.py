"""`record_views`: record labelled training views, IBVS goal views and tennis-ball patches.

Modes (first argument):

  render      drive a "camera pose -> image" renderer through the paper's training views
              (view sets in a YAML file, see training_views.py) and write a labelled bag;
              `--renderer module:factory` plugs in the simulator, the default is the synthetic
              drawer scene used by the tests. No ROS runtime needed.
  live        (real robot) record colour images, the label and the camera pose to a bag while
              the user moves the arm; the label comes from --label or from a std_msgs/String
              topic (--label-topic); an empty label pauses.
  goal-view   (real robot) capture one IBVS goal view: colour, aligned depth, intrinsics and
              the camera pose from tf, written as <views_dir>/<view_id>/ (views.py format).
  patches     (real robot) save ball patches: hold a tennis ball at the image centre so that
              it fills the circle of --patch-radius-px; each capture is one patch PNG.
  render-patches  save ball patches from a renderer (`--renderer module:factory`, factory
              returns rng -> list of BGR patches centred on balls); default: synthetic scenes.
  histogram   build the ball detector's hue-saturation histogram from patch PNGs (offline).
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
from collections.abc import Callable

import cv2
import numpy as np
import yaml

from .bag_io import DEFAULT_IMAGE_TOPIC, LabelledBagWriter
from .ball_detector import histogram_from_patches, save_histogram
from .errors import VisionDataError, VisionError, VisionParamError
from .patches import write_png_atomic
from .training_views import sample_view_poses, validate_view_set

FRAME_PERIOD_NS = 33_333_333  # 30 Hz, the camera's rate, for bag timestamps of rendered views

Renderer = Callable[[np.ndarray], np.ndarray]


# --- renderer-driven recording (simulator or synthetic) -----------------------------------------
def load_view_sets(path: str) -> list[dict]:
    try:
        with open(path) as f:
            data = yaml.safe_load(f)
    except OSError as e:
        raise VisionDataError(f"{path}: cannot read view sets: {e.strerror}") from None
    except yaml.YAMLError as e:
        raise VisionDataError(f"{path}: not YAML: {str(e).splitlines()[0]}") from None
    view_sets = data.get("view_sets") if isinstance(data, dict) else None
    if not isinstance(view_sets, list) or not view_sets:
        raise VisionParamError(f"{path}: view_sets: need a non-empty list")
    for spec in view_sets:
        validate_view_set(spec, path)
    return view_sets


def record_rendered_views(
    render: Renderer,
    view_sets: list[dict],
    bag_path: str,
    seed: int = 0,
    randomize_scene: Callable[[np.random.Generator], None] | None = None,
    source: str = "view sets",
    progress: bool = False,
) -> dict:
    """Render every view of every set and write them to a labelled bag; returns class counts.

    render(T_base_camera) returns a BGR uint8 image (or a tuple whose first item is one).
    randomize_scene(rng), if given, is called before each view of a set with
    `randomize_scene` true (top-down views default to true): new ball places and heights.
    """
    from tqdm import tqdm

    for spec in view_sets:
        validate_view_set(spec, source)
    rng = np.random.default_rng(seed)
    time_ns = 10**9
    total = sum(spec["count"] for spec in view_sets)
    with LabelledBagWriter(bag_path) as writer, tqdm(total=total, disable=not progress) as bar:
        for spec in view_sets:
            shuffle = spec.get("randomize_scene", spec["kind"] == "top_down")
            for T in sample_view_poses(spec, rng, source):
                if shuffle and randomize_scene is not None:
                    randomize_scene(rng)
                image = render(T)
                if isinstance(image, tuple):
                    image = image[0]
                if not (isinstance(image, np.ndarray) and image.dtype == np.uint8):
                    raise VisionDataError(
                        f"renderer returned no BGR uint8 image for {spec['label']}"
                    )
                writer.write_view(time_ns, spec["label"], image, T)
                time_ns += FRAME_PERIOD_NS
                bar.update()
        counts = dict(writer.counts)
    return counts


def synthetic_drawer_renderer(_config: dict | None = None) -> Renderer:
    """The test scene (synthetic.py) as a renderer with lighting noise; for demos and tests."""
    from .synthetic import PlaneSceneRenderer, drawer_scene_texture

    texture, metres_per_px = drawer_scene_texture()
    scene = PlaneSceneRenderer(texture, metres_per_px)
    rng = np.random.default_rng(12345)
    return lambda T: scene(T, rng)


def load_renderer(spec: str, config: dict) -> tuple[Renderer, Callable | None]:
    """`module:factory`: factory(config) returns a renderer, or (renderer, randomize_scene)."""
    module_name, _, factory_name = spec.partition(":")
    try:
        factory = getattr(importlib.import_module(module_name), factory_name)
    except (ImportError, AttributeError) as e:
        raise VisionParamError(f"--renderer={spec!r}: cannot load ({e})") from None
    made = factory(config)
    return made if isinstance(made, tuple) else (made, None)


# --- ball patches -----------------------------------------------------------------------------
def synthetic_ball_patches(_config: dict | None = None):
    """Patch source from the synthetic top-down scenes: crops of fully visible balls."""
    from .synthetic import render_ball_scene

    def patches(rng: np.random.Generator) -> list[np.ndarray]:
        scene = render_ball_scene(rng, occluders=0)
        h, w = scene.image.shape[:2]
        out = []
        for b in scene.balls:
            r, u, v = int(round(b.radius_px)), int(round(b.u)), int(round(b.v))
            if r <= u <= w - r and r <= v <= h - r:
                out.append(scene.image[v - r : v + r, u - r : u + r].copy())
        return out

    return patches


def record_rendered_patches(source, out_dir: str, count: int, seed: int) -> int:
    os.makedirs(out_dir, exist_ok=True)
    rng = np.random.default_rng(seed)
    written = 0
    for _attempt in range(100 * count):
        for patch in source(rng):
            if written < count:
                write_png_atomic(os.path.join(out_dir, f"patch_{seed}_{written:04d}.png"), patch)
                written += 1
        if written >= count:
            break
    return written


def histogram_from_patch_dir(patch_dir: str, out_path: str) -> int:
    names = sorted(n for n in os.listdir(patch_dir) if n.lower().endswith(".png"))
    patches = []
    for name in names:
        patch = cv2.imread(os.path.join(patch_dir, name), cv2.IMREAD_COLOR)
        if patch is None:
            raise VisionDataError(f"{os.path.join(patch_dir, name)}: not a readable PNG")
        patches.append(patch)
    if not patches:
        raise VisionDataError(f"{patch_dir}: no patch PNGs")
    hist = histogram_from_patches(patches, metadata={"patch_dir": patch_dir})
    save_histogram(out_path, hist)
    return len(patches)


# --- command line -----------------------------------------------------------------------------
def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="record_views", description=__doc__.split("\n")[0])
    sub = parser.add_subparsers(dest="mode", required=True)
    render = sub.add_parser("render", help="renderer-driven training views -> bag")
    render.add_argument("--view-sets", required=True, help="YAML with a view_sets list")
    render.add_argument("--bag", required=True)
    render.add_argument("--seed", type=int, default=0)
    render.add_argument(
        "--renderer",
        default="online_behavior_selection.vision.record:synthetic_drawer_renderer",
        help="module:factory returning a pose->image callable (the simulator's)",
    )
    live = sub.add_parser("live", help="real robot: record labelled views to a bag")
    live.add_argument("--bag", required=True)
    live.add_argument("--label", default="", help="fixed label for the whole recording")
    live.add_argument("--label-topic", default="", help="std_msgs/String topic with the label")
    live.add_argument("--rate", type=float, default=5.0, help="images per second to keep")
    live.add_argument("--compressed", action="store_true", help="store JPEG CompressedImage")
    goal = sub.add_parser("goal-view", help="real robot: capture one IBVS goal view")
    goal.add_argument("--views-dir", required=True)
    goal.add_argument("--task", required=True)
    goal.add_argument("--view-id", required=True)
    patches = sub.add_parser("patches", help="real robot: save centre ball patches")
    patches.add_argument("--out-dir", required=True)
    patches.add_argument("--count", type=int, default=20)
    patches.add_argument("--patch-radius-px", type=int, default=40)
    patches.add_argument("--period", type=float, default=1.0, help="seconds between captures")
    rpatches = sub.add_parser("render-patches", help="renderer -> ball patch PNGs")
    rpatches.add_argument("--out-dir", required=True)
    rpatches.add_argument("--count", type=int, default=60)
    rpatches.add_argument("--seed", type=int, default=0)
    rpatches.add_argument(
        "--renderer", default="online_behavior_selection.vision.record:synthetic_ball_patches"
    )
    hist = sub.add_parser("histogram", help="ball patch PNGs -> detector histogram (.npz)")
    hist.add_argument("--patches", required=True, help="directory of patch PNGs")
    hist.add_argument("--out", required=True)
    for p in (live, goal, patches):
        p.add_argument("--image-topic", default=DEFAULT_IMAGE_TOPIC)
        p.add_argument("--depth-topic", default="/camera/aligned_depth_to_color/image_raw")
        p.add_argument("--info-topic", default="/camera/color/camera_info")
        p.add_argument("--base-frame", default="wam/base_link")
        p.add_argument("--camera-frame", default="", help="default: the image's frame_id")
    return parser


def main(argv=None) -> int:
    if argv is None:
        argv = sys.argv[1:]
        try:  # strip ROS remapping arguments (name:=value) when started by rosrun/roslaunch
            import rospy

            argv = rospy.myargv(sys.argv)[1:]
        except ImportError:
            pass
    args = _parser().parse_args(argv)
    try:
        if args.mode == "render":
            view_sets = load_view_sets(args.view_sets)
            render, randomize = load_renderer(args.renderer, {"view_sets": args.view_sets})
            counts = record_rendered_views(
                render, view_sets, args.bag, args.seed, randomize, args.view_sets, True
            )
            print(f"wrote {args.bag}: {counts}")
        elif args.mode == "render-patches":
            source, _ = load_renderer(args.renderer, {})
            n = record_rendered_patches(source, args.out_dir, args.count, args.seed)
            print(f"wrote {n} patches to {args.out_dir}")
        elif args.mode == "histogram":
            n = histogram_from_patch_dir(args.patches, args.out)
            print(f"wrote {args.out} from {n} patches")
        else:
            from .record_live import run_live

            run_live(args)
    except VisionError as e:
        print(f"record_views: {e}", file=sys.stderr)
        return 1
    return 0
