"""Scripted disturbances as data: a YAML schedule of events, validated on load, run each step.

File format (doc/simulation.md):

    task: drawer            # drawer | balls | any
    events:
      - when: {ee_within: 0.25}          # all conditions must hold; each event fires once
        delay: 0.0                       # optional, s after the conditions first hold
        do: {push_ee: {force: [0, 25, 0], duration: 0.5}}

Conditions: time (s, sim time >=), ee_within (m, tool in front of the drawer plate within),
first_pull (true: the hand pulls the drawer for the first time), ball_grasped (n: the n-th
grasp of any ball has happened; a grasp counts once held 0.2 s, GraspCounter), balls_removed
(n: exactly n balls are out of the drawer), ee_over_drawer (true: tool above the drawer's open
interior).
Actions: push_ee {force[3] world N, duration, body: hand|wrist}, hold_drawer {duration | n_pulls,
max_force}, pull_ball_from_hand {force, duration}, push_drawer_closed {force, duration},
occlude_camera {duration}, ft_bias {wrench[6]}, silence_topic {topic, duration}.
Process faults (config/scenarios/faults/): kill_node {node} shuts a node down through its ROS API
(as `rosnode kill`; roslaunch respawns it), unload_nodelet {manager, nodelet} unloads a nodelet
through its manager's service (its respawning loader loads it again). The runner only says when
one fires (Effects.process_faults); the fault_injector node carries it out, asked with
fault_request() (parse_fault_request() is its side). Episodes with process faults need a graph
that restarts them: see launch_requirements().
"""

import json
import math

import numpy as np
import yaml

from online_behavior_selection.common.config_check import Checker, ConfigError, load_yaml
from online_behavior_selection.common.world_description import Drawer
from online_behavior_selection.simulation import ground_truth

SILENCEABLE_TOPICS = ("joint_states", "pose", "fts", "camera")
CONDITIONS = ("time", "ee_within", "first_pull", "ball_grasped", "balls_removed", "ee_over_drawer")
ACTIONS = (
    "push_ee",
    "hold_drawer",
    "pull_ball_from_hand",
    "push_drawer_closed",
    "occlude_camera",
    "ft_bias",
    "silence_topic",
    "kill_node",
    "unload_nodelet",
)
PROCESS_FAULTS = ("kill_node", "unload_nodelet")
# faults of the robot graph (evaluation/reliability.py), as opposed to disturbances of the world
FAULT_ACTIONS = ("silence_topic", *PROCESS_FAULTS)


class GraspCounter:
    """Grasps of balls (the ball_grasped condition), debounced: a grasp counts once a ball has
    been held for hold_s, and a release shorter than regrasp_gap_s continues the same grasp.
    Counted per contact step, a closing soft hand gave three grasps of one ball within 0.16 s,
    so the strong scenario's one push after a grasp came three times (ball task)."""

    def __init__(self, hold_s=0.2, regrasp_gap_s=0.5):
        self.hold_s = hold_s
        self.regrasp_gap_s = regrasp_gap_s
        self.count = 0
        self._held_since = {}  # ball -> time the current hold began
        self._counted = set()  # balls whose current grasp has been counted
        self._released_at = {}  # ball -> time its last hold ended

    def update(self, t, grasped):
        for ball in list(self._held_since):
            if ball not in grasped:
                del self._held_since[ball]
                self._released_at[ball] = t
        for ball in grasped:
            if ball not in self._held_since:
                self._held_since[ball] = t
                if t - self._released_at.get(ball, -math.inf) >= self.regrasp_gap_s:
                    self._counted.discard(ball)  # a new grasp, not the same one resumed
            if ball not in self._counted and t - self._held_since[ball] >= self.hold_s:
                self._counted.add(ball)
                self.count += 1


class BallCollector:
    """The experimenter's part of the ball task: a ball that has stayed out of the drawer's box
    for delay_s is taken (out of the hand, or wherever it lies) and put aside, once. A ball that
    goes back in before then (dropped into the drawer) starts over when it next comes out.
    Each take is logged on the disturbance topic as take_text(); is_take() tells those lines
    from the scenario's disturbances (a take is the experimenter's part, not a disturbance)."""

    TAKE_PREFIX = "experimenter:"

    @classmethod
    def take_text(cls, t, ball):
        return f"{cls.TAKE_PREFIX} t={t:.3f} s took ball {ball}, lifted out, and put it aside"

    @classmethod
    def is_take(cls, text):
        return text.startswith(cls.TAKE_PREFIX)

    def __init__(self, delay_s):
        self.delay_s = delay_s
        self._out_since = {}  # ball -> time it left the drawer's box, while it stays out
        self.taken = []  # balls put aside, in order

    def update(self, t, removed):
        """removed: the balls out of the drawer's box now. Returns the balls to take now."""
        removed = set(removed)
        for ball in list(self._out_since):
            if ball not in removed:
                del self._out_since[ball]
        take = []
        for ball in sorted(removed):
            if ball in self.taken:
                continue
            since = self._out_since.setdefault(ball, t)
            if t - since >= self.delay_s - 1e-9:
                self.taken.append(ball)
                take.append(ball)
        return take


def _check_action(c, name):
    a = {"type": name}
    if name == "push_ee":
        a["force"] = c.vector("force", 3, -200.0, 200.0)
        a["duration"] = c.number("duration", 0.0, 60.0)
        a["body"] = c.choice("body", ("hand", "wrist")) if "body" in c.data else "hand"
    elif name == "hold_drawer":
        if ("duration" in c.data) == ("n_pulls" in c.data):
            c.fail("duration", c.data.get("duration"), "give exactly one of duration, n_pulls")
        if "duration" in c.data:
            a["duration"] = c.number("duration", 0.0, 600.0)
        else:
            a["n_pulls"] = c.number("n_pulls", 1, 100, integer=True)
        a["max_force"] = c.number("max_force", 1.0, 500.0) if "max_force" in c.data else 100.0
    elif name in ("pull_ball_from_hand", "push_drawer_closed"):
        a["force"] = c.number("force", 0.0, 200.0)
        a["duration"] = c.number("duration", 0.0, 60.0)
    elif name == "occlude_camera":
        a["duration"] = c.number("duration", 0.0, 600.0)
    elif name == "ft_bias":
        a["wrench"] = c.vector("wrench", 6, -100.0, 100.0)
    elif name == "silence_topic":
        a["topic"] = c.choice("topic", SILENCEABLE_TOPICS)
        a["duration"] = c.number("duration", 0.0, 600.0)
    elif name == "kill_node":
        a["node"] = _graph_name(c, "node")
    elif name == "unload_nodelet":
        a["manager"] = _graph_name(c, "manager")
        a["nodelet"] = _graph_name(c, "nodelet")
    c.finish()
    return a


def _graph_name(c, key):
    value = c.data.get(key)
    if not isinstance(value, str) or not value.startswith("/") or len(value) < 2:
        c.fail(key, value, "must be an absolute ROS name such as /supervisor")
    c.used.add(key)
    return value


def fault_request(action):
    """The text that asks the fault injector for a checked process-fault action: the action as
    a scenario file writes it under `do` ({kill_node: {node: /x}}), in JSON (which is YAML)."""
    args = {k: v for k, v in action.items() if k != "type"}
    return json.dumps({action["type"]: args}, sort_keys=True)


def parse_fault_request(text, source):
    """A process fault asked of the fault injector (fault_request()'s text, or the same mapping
    typed as YAML), checked as a scenario's action is; ConfigError naming source, key and value."""
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ConfigError(f"{source}: not valid YAML ({exc.__class__.__name__})") from exc
    if not isinstance(data, dict) or len(data) != 1:
        raise ConfigError(f"{source}: {data!r}: must be a mapping of one action")
    (name,) = data
    if name not in PROCESS_FAULTS:
        # silencing a topic is the simulator's own: it owns the publishers
        raise ConfigError(f"{source}: action {name!r}: must be one of {list(PROCESS_FAULTS)}")
    return _check_action(Checker(source, data).section(name), name)


def launch_requirements(scenario):
    """sim.launch arguments a scenario needs: process faults need restartable nodes (the
    supervisor respawned by roslaunch, the controller as a nodelet with a respawning loader)."""
    kinds = {e["action"]["type"] for e in scenario["events"]}
    if kinds & set(PROCESS_FAULTS):
        return {"restartable": "true"}
    return {}


def load_scenario(path):
    """Parse and validate a scenario file; ConfigError names file, key and value."""
    root = Checker(str(path), load_yaml(path))
    task = root.choice("task", ("drawer", "balls", "any"))
    events_raw = root.data.get("events", [])
    root.used.add("events")
    if not isinstance(events_raw, list):
        root.fail("events", events_raw, "must be a list")
    events = []
    for i, raw in enumerate(events_raw):
        if not isinstance(raw, dict):
            root.fail(f"events[{i}]", raw, "must be a mapping")
        e = Checker(str(path), raw, f"events[{i}].")
        when = e.section("when")
        conditions = {}
        for key in when.data:
            if key not in CONDITIONS:
                when.fail(key, when.data[key], f"unknown condition (one of {list(CONDITIONS)})")
            if key == "time":
                conditions[key] = when.number(key, 0.0, 1e6)
            elif key == "ee_within":
                conditions[key] = when.number(key, 0.0, 5.0)
            elif key in ("ball_grasped", "balls_removed"):
                conditions[key] = when.number(key, 0, 100, integer=True)
            else:
                if when.flag(key) is not True:
                    when.fail(key, False, "only 'true' is meaningful")
                conditions[key] = True
        if not conditions:
            e.fail("when", {}, "needs at least one condition")
        delay = e.number("delay", 0.0, 600.0) if "delay" in raw else 0.0
        do = e.section("do")
        if len(do.data) != 1:
            e.fail("do", do.data, "must hold exactly one action")
        (name,) = do.data
        if name not in ACTIONS:
            do.fail(name, do.data[name], f"unknown action (one of {list(ACTIONS)})")
        action = _check_action(do.section(name), name)
        do.finish()
        e.finish()
        events.append({"when": conditions, "delay": delay, "action": action, "index": i})
    root.finish()
    return {"task": task, "events": events, "source": str(path)}


class ScenarioRunner:
    """Evaluates event conditions each step and turns active actions into world effects."""

    def __init__(self, scenario, world, log=print):
        if scenario["task"] not in ("any", world.task):
            raise ConfigError(
                f"{scenario['source']}: key 'task' = {scenario['task']!r}: "
                f"does not match the world's task {world.task!r}"
            )
        self.world = world
        self.events = scenario["events"]
        self.log = log
        self.armed_at = [None] * len(self.events)  # time the conditions first held
        self.fired = [False] * len(self.events)
        self.active = []  # [action, start, end]
        self._pulls = ground_truth.PullTracker()
        self.first_pull_seen = False
        self._grasps = GraspCounter()
        self.fired_log = []
        self.ft_bias = np.zeros(6)

    @property
    def pull_count(self):
        return self._pulls.count

    @property
    def grasp_count(self):
        return self._grasps.count

    def _condition(self, key, value, t, contacts):
        w = self.world
        if key == "time":
            return t >= value
        if key == "ee_within":
            dist = w.drawer_front_distance(w.tool_position_world())
            return 0.0 <= dist <= value
        if key == "first_pull":
            return self.first_pull_seen
        if key == "ball_grasped":
            return self.grasp_count >= value
        if key == "balls_removed":
            return len(ground_truth.balls_removed(w)) == value
        if key == "ee_over_drawer":
            tool = w.tool_position_world()
            floor = w.data.xpos[w.drawer_body][2] + Drawer.FLOOR_Z
            return w.drawer_front_distance(tool) < 0.0 and tool[2] > floor
        raise KeyError(key)

    def _track(self, contacts):
        w = self.world
        t = w.time
        # the mean pull force, so that contact chatter neither starts a pull nor splits one
        self._pulls.update(t, w.model.opt.timestep, ground_truth.pull_force(w, contacts))
        self.first_pull_seen = self._pulls.count > 0
        grasped = {
            i for i in range(len(w.ball_bodies)) if ground_truth.ball_grasped(w, contacts, i)
        }
        self._grasps.update(t, grasped)

    def step(self, t, contacts):
        """Update triggers at time t; returns the effects for this step (see Effects)."""
        self._track(contacts)
        for i, event in enumerate(self.events):
            if self.fired[i]:
                continue
            if self.armed_at[i] is None and all(
                self._condition(k, v, t, contacts) for k, v in event["when"].items()
            ):
                self.armed_at[i] = t
            if self.armed_at[i] is not None and t >= self.armed_at[i] + event["delay"]:
                self.fired[i] = True
                self._start(event["action"], t)
                self.fired_log.append((t, event["index"], event["action"]["type"]))
                self.log(f"scenario: t={t:.3f} s event {event['index']}: {event['action']['type']}")
        return self._effects(t, contacts)

    def _start(self, action, t):
        if action["type"] == "ft_bias":
            self.ft_bias += np.array(action["wrench"])  # a bias step stays
            return
        end = t + action.get("duration", math.inf)
        state = {"action": action, "start": t, "end": end}
        if action["type"] == "hold_drawer":
            state["hold_at"] = self.world.drawer_opening()
            state["pulls_at_start"] = self.pull_count
        self.active.append(state)

    def _effects(self, t, contacts):
        w = self.world
        fx = Effects()
        fx.ft_bias = self.ft_bias.copy()
        keep = []
        for s in self.active:
            a = s["action"]
            if a["type"] == "hold_drawer" and "n_pulls" in a:
                done = (
                    self.pull_count - s["pulls_at_start"] >= a["n_pulls"]
                    and not self._pulls.pulling
                )
            else:
                done = t >= s["end"]
            if done:
                continue
            keep.append(s)
            if a["type"] == "push_ee":
                body = w.palm_body if a["body"] == "hand" else w.wrist_body
                fx.external.append((body, np.array(a["force"]), np.zeros(3)))
            elif a["type"] == "hold_drawer":
                # a person holding the front: a stiff spring to where it was, force-limited
                err = s["hold_at"] - w.drawer_opening()
                f = float(
                    np.clip(
                        15000.0 * err - 250.0 * w.drawer_velocity(), -a["max_force"], a["max_force"]
                    )
                )
                fx.external.append((w.drawer_body, f * w.drawer_axis_world(), np.zeros(3)))
            elif a["type"] == "push_drawer_closed":
                fx.external.append(
                    (w.drawer_body, -a["force"] * w.drawer_axis_world(), np.zeros(3))
                )
            elif a["type"] == "pull_ball_from_hand":
                for i in range(len(w.ball_bodies)):
                    if ground_truth.ball_grasped(w, contacts, i):
                        away = np.array([0.0, 0.0, -1.0])
                        fx.external.append((w.ball_bodies[i], a["force"] * away, np.zeros(3)))
            elif a["type"] == "occlude_camera":
                fx.occlude_camera = True
            elif a["type"] == "silence_topic":
                fx.silenced.add(a["topic"])
            elif a["type"] in PROCESS_FAULTS:
                fx.process_faults.append(a)
                continue  # done once executed: the graph restarts the node itself
        self.active = [s for s in keep if s["action"]["type"] not in PROCESS_FAULTS]
        return fx


class Effects:
    def __init__(self):
        self.external = []
        self.ft_bias = np.zeros(6)
        self.occlude_camera = False
        self.silenced = set()
        self.process_faults = []  # kill_node / unload_nodelet actions to execute this step
