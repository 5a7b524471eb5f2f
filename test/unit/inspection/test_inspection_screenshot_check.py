import numpy as np

from online_behavior_selection.inspection.node import BAR_RGBA, MAP_RGBA
from online_behavior_selection.inspection.screenshot_check import (
    BACKGROUND_RGB,
    check_view,
    render_area,
)


def _rgb(rgba, shade=1.0):
    return tuple(int(255 * c * shade) for c in rgba[:3])


def _screen(robot=True, bars=True, map_bar=True):
    img = np.full((400, 600, 3), 220, np.uint8)  # light panels
    img[20:380, 200:590] = BACKGROUND_RGB  # the 3D view
    img[100:380:25, 200:590] = (160, 160, 164)  # grid lines: thin grey, not a robot
    if robot:
        img[120:300, 300:340] = (170, 170, 175)  # an arm link
    if bars:
        img[320:335, 420:440] = _rgb(BAR_RGBA, 0.45)  # flat, dimly lit bars
        img[320:335, 450:470] = _rgb(BAR_RGBA, 0.45)
    if map_bar:
        img[250:335, 480:500] = _rgb(MAP_RGBA)
    img[0:15, 0:600] = _rgb(BAR_RGBA)  # the same blue in a panel must not count
    return img


def test_render_area_is_the_background_region():
    x0, y0, x1, y1 = render_area(_screen())
    assert abs(x0 - 200) <= 5 and abs(y0 - 20) <= 5 and abs(x1 - 590) <= 5 and abs(y1 - 380) <= 5


def test_complete_view_passes():
    counts, missing = check_view(_screen(), BAR_RGBA, MAP_RGBA)
    assert missing == [], counts


def test_each_missing_part_is_named():
    for kwargs, word in (({"robot": False}, "robot"), ({"bars": False}, "belief bars")):
        _counts, missing = check_view(_screen(**kwargs), BAR_RGBA, MAP_RGBA)
        assert len(missing) == 1 and missing[0].startswith(word)
    _counts, missing = check_view(_screen(map_bar=False), BAR_RGBA, MAP_RGBA)
    assert [m.split(":")[0] for m in missing] == ["MAP bar"]


def test_grid_lines_alone_are_not_a_robot():
    counts, missing = check_view(
        _screen(robot=False, bars=False, map_bar=False), BAR_RGBA, MAP_RGBA
    )
    assert counts["robot_px"] == 0 and len(missing) == 3


def test_no_rviz_window():
    counts, missing = check_view(np.zeros((50, 50, 3), np.uint8), BAR_RGBA, MAP_RGBA)
    assert counts["render_area"] is None and missing
