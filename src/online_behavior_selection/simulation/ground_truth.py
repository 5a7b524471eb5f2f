"""Ground truth for judging outcomes and for triggering scripted disturbances, never for control.

Documented rules (doc/simulation.md):
- a ball is *grasped* when it touches at least two finger links and no drawer geom;
- a ball is *removed* when its centre is outside the drawer's box (ball_in_drawer);
- the hand *pulls* when its contact force on the drawer along the opening direction, averaged
  over PULL_TAU (first-order), exceeds PULL_FORCE; one pull lasts until that average has stayed
  below PULL_FORCE for PULL_GAP (PullTracker). Contact chatter gives 2 ms spikes above 2 N while
  pre-curled fingertips slide over the bar; those are not pulls;
- the true phase of the drawer task, first rule that holds: drawer_open (opening >=
  OPEN_THRESHOLD), handle_grasped (>= 2 finger links on the handle, inflation >= 0.5),
  front_plate_contact (hand touches front plate or handle), pregrasp (tool within
  PREGRASP_DISTANCE in front of the plate, approach within 30 deg of the plate normal),
  free_space;
- the true phase of the ball task: pushing_front_plate (hand touches a ball that touches the
  front plate, or the plate itself), pushing_down (hand touches a ball or the drawer floor),
  else by the tool's approach angle below horizontal: top_down >= 70 deg, view_steep >= 50,
  view_high >= 25, view_front otherwise.
"""

import math

import numpy as np

OPEN_THRESHOLD = 0.20
PULL_FORCE = 1.0  # N, mean; the drawer's slide friction is 1.5 N, so every pull that opens it
PULL_TAU = 0.1  # s
PULL_GAP = 0.3  # s
PREGRASP_DISTANCE = 0.15


class ContactSummary:
    """Who touches whom this step (one pass over MuJoCo's contact list)."""

    def __init__(self, world):
        self.pairs = set()
        self.hand_on_drawer = np.zeros(3)
        w = world
        for g1, g2, f in w.contacts():
            self.pairs.add((g1, g2))
            self.pairs.add((g2, g1))
            if g1 in w.hand_geoms and g2 in w.drawer_geoms:
                self.hand_on_drawer += f
            elif g2 in w.hand_geoms and g1 in w.drawer_geoms:
                self.hand_on_drawer -= f
        self.world = world

    def touching(self, geoms_a, geoms_b):
        return any((a, b) in self.pairs for a in geoms_a for b in geoms_b)

    def count_touching(self, geoms_a, geoms_b):
        return sum(1 for a in geoms_a if any((a, b) in self.pairs for b in geoms_b))


def finger_links_touching(world, contacts, geoms):
    return contacts.count_touching(world.finger_geoms, geoms)


def ball_grasped(world, contacts, index):
    ball = {world.ball_geoms[index]}
    return finger_links_touching(world, contacts, ball) >= 2 and not contacts.touching(
        ball, world.drawer_geoms
    )


def balls_removed(world):
    return [i for i in range(len(world.ball_bodies)) if not world.ball_in_drawer(i)]


def pull_force(world, contacts):
    """The hand's contact force on the drawer along the opening direction (N, this step)."""
    return float(contacts.hand_on_drawer @ world.drawer_axis_world())


class PullTracker:
    """Counts the hand's pulls on the drawer (see the module's rules)."""

    def __init__(self):
        self.count = 0
        self.mean_force = 0.0
        self.pulling = False
        self._above_at = -math.inf

    def update(self, t, dt, force):
        self.mean_force += (force - self.mean_force) * min(1.0, dt / PULL_TAU)
        if self.mean_force > PULL_FORCE:
            if not self.pulling:
                self.count += 1
            self.pulling = True
            self._above_at = t
        elif self.pulling and t - self._above_at > PULL_GAP:
            self.pulling = False
        return self.pulling


def drawer_phase(world, contacts):
    if world.drawer_opening() >= OPEN_THRESHOLD:
        return "drawer_open"
    if finger_links_touching(world, contacts, world.handle_geoms) >= 2 and world.inflation >= 0.5:
        return "handle_grasped"
    if contacts.touching(world.hand_geoms, world.handle_geoms | {world.front_geom}):
        return "front_plate_contact"
    axis = world.drawer_axis_world()
    tool = world.tool_position_world()
    approach = world.tool_axes_world()[:, 2]
    distance = world.drawer_front_distance(tool)
    if 0.0 <= distance <= PREGRASP_DISTANCE and -approach @ axis >= math.cos(math.radians(30)):
        return "pregrasp"
    return "free_space"


def approach_below_horizontal_deg(world):
    """The tool's approach axis (z) below horizontal, in degrees (90 = pointing straight down)."""
    approach = world.tool_axes_world()[:, 2]
    return math.degrees(math.asin(float(np.clip(-approach[2], -1.0, 1.0))))


def ball_phase(world, contacts):
    balls = set(world.ball_geoms)
    front = {world.front_geom}
    touched = {b for b in balls if contacts.touching(world.hand_geoms, {b})}
    if contacts.touching(touched, front) or contacts.touching(world.hand_geoms, front):
        return "pushing_front_plate"
    if touched or contacts.touching(world.hand_geoms, world.drawer_geoms):
        return "pushing_down"
    below_horizontal = approach_below_horizontal_deg(world)
    if below_horizontal >= 70.0:
        return "top_down"
    if below_horizontal >= 50.0:
        return "view_steep"
    if below_horizontal >= 25.0:
        return "view_high"
    return "view_front"


def phase(world, contacts):
    return drawer_phase(world, contacts) if world.task == "drawer" else ball_phase(world, contacts)
