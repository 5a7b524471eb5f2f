"""The operator's gate: pin, release, pause, resume and confirm mode, with no ROS."""

import pytest

from online_behavior_selection.supervisor.operator import OperatorGate

STATES = ["free_space", "pregrasp", "front_plate_contact", "handle_grasped", "drawer_open"]


def gate(**kw):
    return OperatorGate(STATES, **kw)


def test_full_autonomy_runs_what_the_selector_chose():
    g = gate()
    for t, sel in enumerate([0, 1, 1, 3, 0]):
        out = g.gate(sel, float(t))
        assert (out.run_index, out.mode, out.hold_reason) == (sel, "", "")


def test_pin_runs_the_pinned_state_whatever_is_selected_until_release():
    g = gate()
    assert g.gate(0, 0.0).run_index == 0
    ok, msg = g.pin("handle_grasped", "alice")
    assert ok and "alice" in msg
    for t, sel in enumerate([0, 1, 4], start=1):
        out = g.gate(sel, float(t))
        assert (out.run_index, out.mode, out.state, out.source) == (
            3,
            "pinned",
            "handle_grasped",
            "alice",
        )
    assert g.release("bob")[0]
    out = g.gate(1, 5.0)
    assert (out.run_index, out.mode, out.source) == (1, "", "")
    assert g.release("bob") == (False, "not pinned")


def test_pin_of_an_unknown_state_is_refused_naming_the_states():
    g = gate()
    ok, msg = g.pin("lid_open", "alice")
    assert not ok and "lid_open" in msg and "drawer_open" in msg
    assert g.gate(2, 0.0).run_index == 2


def test_pause_holds_over_a_pin_and_resume_returns_to_it():
    g = gate()
    g.pin("pregrasp", "alice")
    g.pause("bob")
    out = g.gate(0, 1.0)
    assert out.run_index is None and out.mode == "paused" and "bob" in out.hold_reason
    assert g.resume("carol")[0]
    out = g.gate(0, 2.0)
    assert (out.run_index, out.mode, out.source) == (1, "pinned", "carol")
    assert g.resume("carol") == (False, "not paused")


def test_confirm_mode_holds_a_change_until_confirmed():
    g = gate(autonomy="confirm", confirm_timeout=5.0)
    out = g.gate(0, 0.0)  # the first state is a change from holding too
    assert out.run_index is None and out.mode == "waiting" and out.state == "free_space"
    assert g.confirm("", "alice")[0]
    assert g.gate(0, 0.1).run_index == 0
    out = g.gate(1, 0.2)
    assert out.run_index is None and (out.mode, out.state) == ("waiting", "pregrasp")
    ok, msg = g.confirm("drawer_open", "alice")  # not what is proposed: refused
    assert not ok and "pregrasp" in msg
    assert g.gate(1, 0.3).run_index is None
    assert g.confirm("pregrasp", "alice")[0]
    assert g.gate(1, 0.4).run_index == 1
    assert g.confirm("", "alice") == (False, "nothing waits for confirmation")


def test_confirm_mode_keeps_waiting_when_the_selection_returns_to_the_running_state():
    """A belief trading two states must not stop and start the arm at every trade."""
    g = gate(autonomy="confirm", confirm_timeout=5.0)
    g.gate(0, 0.0)
    g.confirm("", "alice")
    assert g.gate(1, 1.0).run_index is None
    out = g.gate(0, 1.5)  # back to the running state: still waiting, now proposing it
    assert (out.run_index, out.mode, out.state) == (None, "waiting", "free_space")
    assert g.gate(1, 2.0).state == "pregrasp"
    assert g.gate(1, 6.0).mode == "paused"  # the timeout runs from the start of the wait
    g.resume("alice")
    assert g.gate(0, 7.0).run_index == 0  # the state that ran before: no change to confirm
    assert g.gate(1, 7.1).mode == "waiting"
    assert g.confirm("pregrasp", "alice")[0]
    assert g.gate(1, 7.2).run_index == 1


def test_unconfirmed_change_pauses_at_the_timeout_and_needs_resume():
    g = gate(autonomy="confirm", confirm_timeout=2.0)
    assert g.gate(2, 10.0).mode == "waiting"
    assert g.gate(2, 11.9).mode == "waiting"
    out = g.gate(2, 12.0)
    assert out.run_index is None and out.mode == "paused" and "confirm timeout" in out.source
    assert g.gate(2, 20.0).mode == "paused"  # stays held
    assert g.confirm("", "alice")[0] is False  # the request expired
    g.resume("alice")
    out = g.gate(2, 21.0)  # asks again, with a fresh timeout
    assert out.mode == "waiting" and g.gate(2, 22.9).mode == "waiting"


def test_switching_to_confirm_keeps_the_running_state_and_full_clears_a_wait():
    g = gate()
    g.gate(3, 0.0)
    g.configure("confirm", 30.0)
    assert g.gate(3, 1.0).run_index == 3  # what runs stays approved
    assert g.gate(4, 2.0).mode == "waiting"
    g.configure("full", 30.0)
    assert g.gate(4, 3.0).run_index == 4


@pytest.mark.parametrize(
    "autonomy, timeout, problem",
    [("supervised", 30.0, "autonomy"), ("confirm", 0.0, "confirm_timeout")],
)
def test_bad_configuration_is_refused_naming_the_value(autonomy, timeout, problem):
    with pytest.raises(ValueError, match=problem):
        gate(autonomy=autonomy, confirm_timeout=timeout)
