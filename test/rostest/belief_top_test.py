#!/usr/bin/env python3
"""belief_top on a pseudo-terminal: what an operator over ssh sees, read back from the screen.

Publishes a Belief (drawer task), a ControllerState and ControllerCommands (a steady repeat and
two switches), runs belief_top under a pty of 100 columns and checks the last screen it drew:
a bar per state with the MAP marked, the selection, what the controller runs, the stale inputs,
and the switches newest first.
"""

import fcntl
import os
import pty
import select
import struct
import subprocess
import sys
import termios
import time
import unittest

import rospy
from online_behavior_selection.msg import Belief, ControllerCommand, ControllerState

STATES = ["free_space", "pregrasp", "front_plate_contact", "handle_grasped", "drawer_open"]
CLEAR = "\x1b[H\x1b[2J"


def last_screen(text):
    """The newest complete screen: the one before the last clear (the last may still be
    arriving)."""
    frames = text.split(CLEAR)
    return frames[-2].splitlines() if len(frames) >= 3 else []


class BeliefTop(unittest.TestCase):
    def test_the_screen_shows_belief_selection_controller_and_switches(self):
        pub_b = rospy.Publisher("/supervisor/belief", Belief, queue_size=5, latch=True)
        pub_c = rospy.Publisher("/supervisor/command", ControllerCommand, queue_size=10)
        pub_s = rospy.Publisher("/controller/state", ControllerState, queue_size=5, latch=True)
        master, slave = pty.openpty()
        fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", 30, 100, 0, 0))
        proc = subprocess.Popen(
            ["rosrun", "online_behavior_selection", "belief_top", "_rate:=10"],
            stdin=slave,
            stdout=slave,
            stderr=subprocess.DEVNULL,
            close_fds=True,
        )
        os.close(slave)
        try:
            deadline = time.monotonic() + 30
            while pub_b.get_num_connections() == 0 or pub_c.get_num_connections() == 0:
                self.assertLess(time.monotonic(), deadline, "belief_top never subscribed")
                time.sleep(0.1)
            b = Belief(
                task="drawer_opening",
                method="reactive",
                states=STATES,
                probabilities=[0.05, 0.1, 0.6, 0.2, 0.05],
                map_state="front_plate_contact",
                active_controller="slide_down_to_handle",
                stale_inputs=["image"],
            )
            b.header.stamp = rospy.Time.now()
            pub_b.publish(b)
            pub_s.publish(ControllerState(active_controller="slide_down_to_handle"))
            for seq, state, ctrl in (
                (3, "free_space", "ibvs_to_pregrasp"),
                (3, "free_space", "ibvs_to_pregrasp"),
                (4, "front_plate_contact", "slide_down_to_handle"),
            ):
                pub_c.publish(ControllerCommand(sequence=seq, state=state, controller=ctrl))
                time.sleep(0.2)
            text, screen = "", []
            deadline = time.monotonic() + 15
            while time.monotonic() < deadline:
                ready, _, _ = select.select([master], [], [], 0.2)
                if ready:
                    text += os.read(master, 65536).decode(errors="replace")
                    screen = last_screen(text)
                    if any("#4" in ln for ln in screen) and any("#3" in ln for ln in screen):
                        break
            joined = "\n".join(screen)
            self.assertIn("task drawer_opening  method reactive", joined)
            self.assertIn("last belief", joined)
            bars = [ln for ln in screen if "|" in ln]
            self.assertEqual(len(bars), len(STATES), joined)
            self.assertTrue(any(ln.startswith("*front_plate_contact") for ln in bars), joined)
            self.assertIn("MAP front_plate_contact   selected slide_down_to_handle", joined)
            self.assertIn("controller: running slide_down_to_handle", joined)
            self.assertIn("stale inputs: image", joined)
            switches = joined.split("last switches:")[1].strip().splitlines()
            self.assertEqual(len(switches), 2, joined)  # the repeat of #3 is no switch
            self.assertIn("#4", switches[0])
            self.assertIn("#3", switches[1])
            self.assertTrue(all(len(ln) <= 100 for ln in screen), joined)
        finally:
            proc.terminate()
            proc.wait(10)
            os.close(master)


if __name__ == "__main__":
    import rostest

    rospy.init_node("belief_top_test")
    rostest.rosrun("online_behavior_selection", "belief_top", BeliefTop, sys.argv)
