"""The wrist camera's pipeline: capture at fixed sim times, render off the physics thread, publish
at capture + latency as the RealSense driver's topics.

Publishes /camera/color/image_raw (rgb8), /camera/aligned_depth_to_color/image_raw (16UC1 mm)
and both camera_info topics (latched; the node publishes them before the first step, so a frame
consumer has the intrinsics before the first image whatever the arrival order). When a frame goes
out is the node's (and in lockstep the lockstep server's) business: step() only says which
frames are due.
"""

import math
import queue
import threading
from typing import NamedTuple

import numpy as np
import rospy
from sensor_msgs.msg import CameraInfo, Image
from std_msgs.msg import Header

from online_behavior_selection.simulation.camera import CameraRenderer, intrinsics

OPTICAL_FRAME = "camera_color_optical_frame"


class Frame(NamedTuple):
    stamp: float  # s of sim time it was captured at (the images' stamp)
    rgb: np.ndarray
    depth: np.ndarray
    occluded: bool  # a scenario's hand in front of the lens


class CameraWorker:
    """Renders on its own thread (its own GL context and MjData) while physics proceeds.

    Frames are captured at fixed sim times and published at capture + latency sim time; the
    main loop blocks for a frame that is not ready yet, so what consumers see, and when in sim
    time, does not depend on machine load.
    """

    def __init__(self, model, cam):
        self.requests = queue.Queue()
        self.results = queue.Queue()
        self.error = None
        self.thread = threading.Thread(target=self._run, args=(model, cam), daemon=True)
        self.thread.start()

    def _run(self, model, cam):
        try:
            renderer = CameraRenderer(model, cam)
        except Exception as exc:  # reported by the main thread
            self.error = f"camera renderer failed to start: {exc}"
            self.results.put(None)
            return
        while True:
            item = self.requests.get()
            if item is None:
                break
            stamp, qpos = item
            self.results.put((stamp, *renderer.render(qpos)))
        renderer.close()

    def submit(self, stamp, qpos):
        self.requests.put((stamp, qpos.copy()))

    def collect(self):
        result = self.results.get()
        if result is None:
            raise RuntimeError(self.error)
        return result

    def stop(self):
        self.requests.put(None)


def camera_info(cam):
    """The CameraInfo of the rendered images (pinhole, no distortion)."""
    fx, fy, cx, cy = intrinsics(cam)
    info = CameraInfo()
    info.header.frame_id = OPTICAL_FRAME
    info.width, info.height = cam.width, cam.height
    info.distortion_model = "plumb_bob"
    info.D = [0.0] * 5
    info.K = [fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0]
    info.R = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
    info.P = [fx, 0.0, cx, 0.0, 0.0, fy, cy, 0.0, 0.0, 0.0, 1.0, 0.0]
    return info


class CameraPipeline:
    """model: the world's MjModel; cam: the world file's camera section (rate_hz 0: no frames,
    the topics advertised all the same)."""

    def __init__(self, model, cam):
        self.cam = cam
        self.pub_rgb = rospy.Publisher("/camera/color/image_raw", Image, queue_size=2)
        self.pub_info = rospy.Publisher(
            "/camera/color/camera_info", CameraInfo, queue_size=2, latch=True
        )
        self.pub_depth = rospy.Publisher(
            "/camera/aligned_depth_to_color/image_raw", Image, queue_size=2
        )
        self.pub_dinfo = rospy.Publisher(
            "/camera/aligned_depth_to_color/camera_info", CameraInfo, queue_size=2, latch=True
        )
        self.info = camera_info(cam)
        self.worker = CameraWorker(model, cam) if cam.rate_hz > 0 else None
        self.period = 1.0 / cam.rate_hz if cam.rate_hz > 0 else math.inf
        self.next_capture = 0.0
        self.in_flight = []  # (capture stamp, occluded, muted), oldest first

    @property
    def running(self):
        return self.worker is not None

    def publish_info(self, stamp):
        """Both camera_info topics (latched), before the first step."""
        self.info.header.stamp = stamp
        self.pub_info.publish(self.info)
        self.pub_dinfo.publish(self.info)

    def step(self, t, qpos, occluded, muted):
        """After the physics step to t: capture if a frame is due (occluded: it shows the hand
        over the lens; muted: it is rendered but never published, the camera silenced), and
        return the frames whose publication time (capture + latency) has come."""
        if self.worker is None:
            return []
        if t >= self.next_capture - 1e-9:
            self.worker.submit(t, qpos)
            self.in_flight.append((t, occluded, muted))
            self.next_capture += self.period
        due = []
        while self.in_flight and t >= self.in_flight[0][0] + self.cam.latency - 1e-9:
            _capture, frame_occluded, frame_muted = self.in_flight.pop(0)
            stamp_sec, rgb, depth = self.worker.collect()
            if not frame_muted:
                due.append(Frame(stamp_sec, rgb, depth, frame_occluded))
        return due

    def publish(self, frame):
        rgb, depth = frame.rgb, frame.depth
        if frame.occluded:
            # a hand in front of the lens: dark, nearly uniform, no valid depth
            rgb = np.full_like(rgb, 18)
            depth = np.zeros_like(depth)
        stamp = rospy.Time.from_sec(frame.stamp)
        header = Header(stamp=stamp, frame_id=OPTICAL_FRAME)
        img = Image(header=header, height=rgb.shape[0], width=rgb.shape[1], encoding="rgb8")
        img.step = rgb.shape[1] * 3
        img.data = rgb.tobytes()
        dep = Image(header=header, height=depth.shape[0], width=depth.shape[1], encoding="16UC1")
        dep.step = depth.shape[1] * 2
        dep.data = depth.tobytes()
        self.info.header.stamp = stamp
        self.pub_rgb.publish(img)
        self.pub_info.publish(self.info)
        self.pub_depth.publish(dep)
        self.pub_dinfo.publish(self.info)

    def stop(self):
        if self.worker is not None:
            self.worker.stop()
