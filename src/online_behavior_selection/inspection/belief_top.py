"""`belief_top`: a live terminal view of the supervisor's belief, for a robot PC over ssh.

    rosrun online_behavior_selection belief_top [_rate:=4]

Subscribes /supervisor/belief, /supervisor/command and /controller/state (remap them as usual)
and redraws the screen `~rate` times a wall second with ANSI escapes (no curses, no display);
on a bag replay it shows the replayed messages. Ctrl-C quits. Lines: belief_view.py.
"""

from __future__ import annotations

import shutil
import sys
import time

import rospy

from online_behavior_selection.msg import Belief, ControllerCommand, ControllerState

from .belief_view import BeliefView

CLEAR = "\x1b[H\x1b[2J"


def main(argv=None):
    rospy.init_node("belief_top", anonymous=True, argv=argv if argv is not None else sys.argv)
    rate = rospy.get_param("~rate", 4.0)
    if isinstance(rate, bool) or not isinstance(rate, int | float) or not 0.1 <= rate <= 50:
        rospy.logfatal(f"{rospy.resolve_name('~rate')} = {rate!r}: must be a number in [0.1, 50]")
        raise SystemExit(1)
    view = BeliefView()

    def on_belief(b):
        view.on_belief(
            b.header.stamp.to_sec(),
            b.task,
            b.method,
            b.states,
            b.probabilities,
            b.map_state,
            b.active_controller,
            b.stale_inputs,
        )
        view.on_operator(b.autonomy, b.operator_mode, b.operator_state, b.operator_source)

    def on_command(c):
        view.on_command(c.header.stamp.to_sec(), c.sequence, c.state, c.controller, c.reason)

    def on_state(s):
        view.on_controller_state(
            s.header.stamp.to_sec(), s.active_controller, s.holding, s.hold_reason
        )

    rospy.Subscriber("/supervisor/belief", Belief, on_belief, queue_size=1)
    rospy.Subscriber("/supervisor/command", ControllerCommand, on_command, queue_size=20)
    rospy.Subscriber("/controller/state", ControllerState, on_state, queue_size=1)
    out = sys.stdout
    try:
        while not rospy.is_shutdown():
            width = shutil.get_terminal_size((80, 24)).columns
            now = rospy.get_time()
            out.write(CLEAR + "\n".join(view.lines(width, now if now > 0 else None)) + "\n")
            out.flush()
            time.sleep(1.0 / rate)  # wall time: a paused bag or a stopped sim still redraws
    except KeyboardInterrupt:
        pass
