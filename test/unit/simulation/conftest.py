import pathlib
import sys

import pytest

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))

from online_behavior_selection.common.world_description import load_world_params  # noqa: E402


@pytest.fixture
def params():
    p = load_world_params()
    p.robot.start_jitter = 0.0
    return p
