"""The episode runner's choices that need no ROS graph: what it records, and its watchdog."""

import time

import pytest

from online_behavior_selection.evaluation.episode import (
    GraphDiedError,
    _GraphWatchdog,
    records_controller_ticks,
)


def test_ticks_are_recorded_in_fault_scenarios_only():
    def scenario(*kinds):
        return {"events": [{"action": {"type": k}} for k in kinds]}

    assert not records_controller_ticks(scenario())
    assert not records_controller_ticks(scenario("push", "hold_drawer"))
    assert records_controller_ticks(scenario("push", "silence_topic"))
    assert records_controller_ticks(scenario("kill_node"))
    assert records_controller_ticks(scenario("unload_nodelet"))


def test_a_graph_that_dies_while_the_monitor_connects_ends_the_trial():
    """rospy retries a vanished master forever; the watchdog turns that into an error."""

    class DeadLaunch:
        returncode = 1

        def poll(self):
            return 1

    watchdog = _GraphWatchdog(DeadLaunch(), grace_s=0.2)
    started = time.monotonic()
    with pytest.raises(GraphDiedError, match="exited with code 1"):
        while time.monotonic() - started < 10:  # stands for init_node retrying
            time.sleep(0.01)
    watchdog.stop()
    assert time.monotonic() - started < 3


def test_the_watchdog_stays_quiet_while_the_graph_runs():
    class RunningLaunch:
        returncode = None

        def poll(self):
            return None

    watchdog = _GraphWatchdog(RunningLaunch(), grace_s=0.1)
    time.sleep(1.0)
    watchdog.stop()
