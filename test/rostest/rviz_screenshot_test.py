#!/usr/bin/env python3
"""Starts rviz with the shipped config on a private X server (Xvfb) against the running
simulator + supervisor + belief_markers of rviz_screenshot.test, captures the screen with
ImageMagick's `import` and checks the PIXELS: the robot and the belief bars must be in the 3D
view (inspection.screenshot_check). The last screenshot is kept at ~screenshot.

Private parameters: config (rviz file), screenshot (PNG path), timeout (wall s, default 90),
min_robot_px, min_bar_px, min_map_bar_px (see screenshot_check.Expectation).
"""

import os
import subprocess
import time
import unittest

import cv2
import numpy as np
import rospy
import rostest
from visualization_msgs.msg import MarkerArray

from online_behavior_selection.inspection.node import BAR_RGBA, MAP_RGBA
from online_behavior_selection.inspection.screenshot_check import Expectation, check_view


def start_xvfb():
    """Xvfb on a display number it picks itself (-displayfd), so parallel runs cannot clash."""
    r, w = os.pipe()
    proc = subprocess.Popen(
        ["Xvfb", "-displayfd", str(w), "-screen", "0", "1280x800x24", "-nolisten", "tcp"],
        pass_fds=(w,),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    os.close(w)
    with os.fdopen(r) as f:
        display = f.readline().strip()
    if not display:
        proc.kill()
        raise RuntimeError("Xvfb did not report a display")
    return proc, f":{display}"


def capture(display):
    out = subprocess.run(
        ["import", "-display", display, "-window", "root", "png:-"],
        capture_output=True,
        timeout=30,
    )
    if out.returncode != 0 or not out.stdout:
        return None
    bgr = cv2.imdecode(np.frombuffer(out.stdout, np.uint8), cv2.IMREAD_COLOR)
    return None if bgr is None else cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)


class RvizScreenshot(unittest.TestCase):
    def test_robot_and_belief_bars_visible(self):
        p = rospy.get_param("~")
        rospy.wait_for_message("/belief_markers/markers", MarkerArray, timeout=120)
        expect = Expectation(
            int(p.get("min_robot_px", 3000)),
            int(p.get("min_bar_px", 150)),
            int(p.get("min_map_bar_px", 150)),
        )
        xvfb, display = start_xvfb()
        rviz = subprocess.Popen(
            ["rviz", "-d", p["config"]],
            env=dict(os.environ, DISPLAY=display),
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        counts, missing, shot = None, ["no screenshot"], None
        try:
            deadline = time.monotonic() + float(p.get("timeout", 90.0))
            while time.monotonic() < deadline and missing:
                time.sleep(3.0)
                self.assertIsNone(rviz.poll(), "rviz exited")
                img = capture(display)
                if img is not None:
                    shot = img
                    counts, missing = check_view(img, BAR_RGBA, MAP_RGBA, expect)
        finally:
            rviz.terminate()
            try:
                rviz.wait(15)
            except subprocess.TimeoutExpired:
                rviz.kill()
            xvfb.terminate()
            xvfb.wait(10)
        if shot is not None and p.get("screenshot"):
            path = p["screenshot"]
            cv2.imwrite(path + ".tmp.png", cv2.cvtColor(shot, cv2.COLOR_RGB2BGR))
            os.replace(path + ".tmp.png", path)
        print(f"rviz screenshot: {counts}", flush=True)
        self.assertEqual(missing, [], f"{missing} (counts {counts})")


if __name__ == "__main__":
    rospy.init_node("rviz_screenshot_test")
    rostest.rosrun("online_behavior_selection", "rviz_screenshot", RvizScreenshot)
