"""Fit the task states' FT models to recorded wrenches (no ROS runtime; bags read with rosbags).

The paper chose each state's FT model from what the sensor reads in that state. This does the
same from recordings: every raw sample of the wrist sensor in the bags is compensated exactly as
the supervisor compensates it (supervisor/wrench_processing.py WrenchPreprocessor, built from
config/supervisor.yaml: tare over the first samples, the tool's weight from the pose, torque at
the tool origin, the low-pass), labelled with the simulator's true phase at its time (mapped to
task states as evaluation/switching.py maps them, then changed by the label rules of LabelRules
in labels.py), and each state's mean and covariance is the sample mean and covariance of its
samples, pooled over the bags.

    python -m online_behavior_selection.supervisor.ft_fit --task drawer_opening BAG [BAG ...]
        [--covariance diagonal|full] [--settle S] [--min-std ... | --min-std-from-task]
        [--relabel ...] [--lead ...] [--persist ...] [--skip-after ...] [--pool ...]
        [--agreement] [--write] [--json OUT]

`--min-std` (or the task's free-space covariance, `--min-std-from-task`) floors each axis's
standard deviation: a state held still in simulation reads a spread far below any real
sensor's noise, and a density that narrow lets one odd sample decide the state. `--write` puts
the fitted `ft:` entry of every fitted state into the task file, in place, and the command in a
comment above `states:`; without it the entries are printed. States without samples keep their
models. `--agreement` also reports, per bag, how often the MAP state the recorded supervisor
published (/supervisor/belief) was the true phase and the fit label.

Bags: `run_episode ... --bag` or launch/record_bag.launch; they need the raw wrench
(`/fts/wrench_stamped`, geometry_msgs/WrenchStamped), the tool pose (`/wam/pose`) and the true
phase (`/sim/ground_truth/phase`, std_msgs/String). Scripted disturbances are read from the
bag's `/sim/disturbances` and from the episode record beside it (seed_N.json next to
seed_N.bag). On a real robot, where no simulator says the phase, any String topic that labels
the phase (e.g. one published by hand while recording) does (`--phase-topic`).

By role: recordings.py reads and compensates a bag's wrenches and labels them with the true
phase; labels.py holds the label rules; fitting.py fits the models and compares states with
them; task_file.py writes them into a task file; cli.py is the command line.
"""

from .cli import command_line, describe, main
from .fitting import DEFAULT_MIN_STD, StateFit, fit_states, ft_confusion, recorded_map_agreement
from .labels import LabelRules, fit_labels
from .recordings import (
    AXES,
    DEFAULT_SUPERVISOR_CONFIG,
    FORCE_NORM,
    LabelledWrenches,
    read_bag,
    record_disturbances,
    supervisor_preprocessor,
)
from .task_file import FIT_BLOCK, FIT_MARK, ft_entry, write_task_file

__all__ = [
    "AXES",
    "DEFAULT_MIN_STD",
    "DEFAULT_SUPERVISOR_CONFIG",
    "FIT_BLOCK",
    "FIT_MARK",
    "FORCE_NORM",
    "LabelRules",
    "LabelledWrenches",
    "StateFit",
    "command_line",
    "describe",
    "fit_labels",
    "fit_states",
    "ft_confusion",
    "ft_entry",
    "main",
    "read_bag",
    "record_disturbances",
    "recorded_map_agreement",
    "supervisor_preprocessor",
    "write_task_file",
]
