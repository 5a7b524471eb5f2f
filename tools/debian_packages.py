#!/usr/bin/env python3
"""tools/debian-packages.txt from package.xml: every dependency package.xml declares (rosdep key)
becomes the Debian 12 packages that provide it, so the two cannot list different things.

  python3 tools/debian_packages.py            print the list
  python3 tools/debian_packages.py --write    rewrite tools/debian-packages.txt
  python3 tools/debian_packages.py --check    exit 1 if tools/debian-packages.txt differs

Standard library only: tools/setup.sh runs --check with /usr/bin/python3 before the venv exists.
"""

from __future__ import annotations

import argparse
import pathlib
import sys
import xml.etree.ElementTree as ET

REPO = pathlib.Path(__file__).resolve().parent.parent
PACKAGE_XML = REPO / "package.xml"
DEBIAN_LIST = REPO / "tools" / "debian-packages.txt"
REQUIREMENTS_VENV = REPO / "tools" / "requirements-venv.txt"

DEPENDENCY_TAGS = (
    "buildtool_depend",
    "depend",
    "build_depend",
    "build_export_depend",
    "exec_depend",
    "test_depend",
)


class DependencyError(Exception):
    """A one-line reason: package.xml or the map below cannot give the Debian list."""


def _msgs(name: str) -> tuple[str, ...]:
    """A ROS message package on Debian: the .msg/.srv files, the C++ headers, the Python module."""
    dashed = name.replace("_", "-")
    return (f"ros-{dashed}", f"lib{dashed}-dev", f"python3-{dashed}")


# rosdep key -> the Debian 12 packages that provide it (ROS 1 as Debian packages it, not the
# ros-noetic-* builds rosdep would name). Keys are ROS packages of the noetic distribution or
# system keys of ros/rosdistro's rosdep/base.yaml and rosdep/python.yaml.
DEBIAN = {
    "catkin": ("catkin",),
    "python3-catkin-pkg": ("python3-catkin-pkg",),
    "python3-setuptools": ("python3-setuptools",),
    "roscpp": ("libroscpp-dev",),
    "rospy": ("python3-rospy",),
    "rosgraph": ("python3-rosgraph",),
    "rosmaster": ("python3-rosmaster",),
    "roslaunch": ("python3-roslaunch",),
    "rosparam": ("python3-rosparam",),
    "rosbash": ("rosbash",),
    "rosbag": ("python3-rosbag",),
    "message_filters": ("python3-message-filters",),
    "message_generation": ("ros-message-generation",),
    "message_runtime": ("ros-message-runtime",),
    "std_msgs": _msgs("std_msgs"),
    "std_srvs": _msgs("std_srvs"),
    "sensor_msgs": _msgs("sensor_msgs"),
    "geometry_msgs": _msgs("geometry_msgs"),
    "diagnostic_msgs": _msgs("diagnostic_msgs"),
    "visualization_msgs": _msgs("visualization_msgs"),
    "rosgraph_msgs": ("ros-rosgraph-msgs", "libros-rosgraph-msgs-dev", "python3-rosgraph-msgs"),
    # the nodelet manager executable, the C++ library, and nodelet.srv for Python
    "nodelet": ("libnodeletlib-dev", "libnodeletlib-tools", "python3-nodelet"),
    "pluginlib": ("pluginlib-dev",),
    # the cfg generator and C++ server, and the Python server and client
    "dynamic_reconfigure": (
        "libdynamic-reconfigure-config-init-mutex-dev",
        "python3-dynamic-reconfigure",
    ),
    "cv_bridge": ("libcv-bridge-dev", "python3-cv-bridge"),
    "kdl_parser": ("libkdl-parser-dev",),
    "tf2_ros": ("libtf2-ros-dev", "python3-tf2-ros"),
    "diagnostic_updater": ("libdiagnostic-updater-dev", "python3-diagnostic-updater"),
    "robot_state_publisher": ("ros-robot-state-publisher",),
    "rviz": ("rviz",),
    "visp": ("libvisp-dev",),
    "eigen": ("libeigen3-dev",),
    # headers only: rosdep's libboost-all-dev would add every compiled Boost library
    "boost": ("libboost-dev",),
    "liborocos-kdl-dev": ("liborocos-kdl-dev",),
    "liburdfdom-dev": ("liburdfdom-dev",),
    "libopencv-dev": ("libopencv-dev",),
    "python3-yaml": ("python3-yaml",),
    "python3-numpy": ("python3-numpy",),
    "python3-opencv": ("python3-opencv",),
    "python3-sklearn": ("python3-sklearn",),
    "python3-matplotlib": ("python3-matplotlib",),
    "python3-tqdm": ("python3-tqdm",),
    # rostest's CMake macros (add_rostest) and its Python runner
    "rostest": ("librostest-dev", "python3-rostest"),
    "rosunit": ("python3-rosunit",),
    "gtest": ("libgtest-dev",),
    "python3-rospkg": ("python3-rospkg",),
    "python3-pytest": ("python3-pytest",),
    "python3-hypothesis": ("python3-hypothesis",),
    "python3-scipy": ("python3-scipy",),
    "xvfb": ("xvfb",),
    "imagemagick": ("imagemagick",),
    "clang-format": ("clang-format",),
}

# rosdep pip keys -> their PyPI names: Debian 12 has no package for them, the venv
# (tools/requirements-venv.txt) carries them.
PYPI = {
    "python3-mujoco-pip": "mujoco",
    "python3-rosbags-pip": "rosbags",
    "python3-ruff-pip": "ruff",
}

# Debian packages the set-up needs that are no dependency of the package itself.
SETUP_ONLY = {
    "python3-venv": "tools/setup.sh makes the venv for the PyPI-only packages",
    "python3-rostopic": "the command-line tools the docs use to inspect a running graph",
    "python3-rosnode": "the command-line tools the docs use to inspect a running graph",
    # The derived list has been checked against this machine's installed closure only; the
    # ROS base meta-package is what every fresh-machine set-up so far was verified with.
    "ros-base-dev": "the ROS base set (catkin, roscpp, rospy, message generation)",
}


def read_dependencies(package_xml: pathlib.Path = PACKAGE_XML) -> dict[str, list[str]]:
    """rosdep key -> the dependency tags that name it, in package.xml's order."""
    try:
        root = ET.parse(package_xml).getroot()
    except (OSError, ET.ParseError) as e:
        raise DependencyError(f"{package_xml}: cannot read ({e})") from None
    deps: dict[str, list[str]] = {}
    for element in root:
        if element.tag not in DEPENDENCY_TAGS:
            continue
        key = (element.text or "").strip()
        if not key:
            raise DependencyError(f"{package_xml}: an empty <{element.tag}>")
        deps.setdefault(key, []).append(element.tag)
    return deps


def render(deps: dict[str, list[str]]) -> str:
    """The text of tools/debian-packages.txt for these dependencies."""
    lines = [
        "# Debian 12 packages the package builds, runs and tests with (tools/setup.sh installs",
        "# them). Written from package.xml by tools/debian_packages.py: edit those two, then run",
        "# `python3 tools/debian_packages.py --write`; a unit test fails while this file differs.",
        "# Each line names the package.xml key it provides.",
    ]
    seen: dict[str, int] = {}
    pip_keys = []
    for key in deps:
        if key in PYPI:
            pip_keys.append(key)
            continue
        if key not in DEBIAN:
            raise DependencyError(
                f"{PACKAGE_XML.name}: dependency {key!r} has no Debian 12 package in "
                f"tools/debian_packages.py DEBIAN (or PyPI name in PYPI)"
            )
        for deb in DEBIAN[key]:
            if deb in seen:
                lines[seen[deb]] += f", {key}"
            else:
                seen[deb] = len(lines)
                lines.append(f"{deb}  # {key}")
    if pip_keys:
        lines.append(
            "# from PyPI into the venv (tools/requirements-venv.txt): "
            + ", ".join(f"{key} ({PYPI[key]})" for key in pip_keys)
        )
    lines.append("# for the set-up, not the package:")
    for deb, reason in SETUP_ONLY.items():
        if deb in seen:
            raise DependencyError(f"tools/debian_packages.py: {deb} is in SETUP_ONLY and DEBIAN")
        lines.append(f"{deb}  # {reason}")
    return "\n".join(lines) + "\n"


def listed_packages(text: str) -> list[str]:
    """The package names of a debian-packages.txt, as tools/setup.sh reads them."""
    names = []
    for line in text.splitlines():
        name = line.split("#", 1)[0].strip()
        if name:
            names.append(name)
    return names


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    mode = parser.add_mutually_exclusive_group()
    mode.add_argument("--write", action="store_true", help=f"rewrite {DEBIAN_LIST.name}")
    mode.add_argument("--check", action="store_true", help=f"fail if {DEBIAN_LIST.name} differs")
    a = parser.parse_args(argv)
    try:
        text = render(read_dependencies(PACKAGE_XML))
    except DependencyError as e:
        print(f"debian_packages.py: error: {e}", file=sys.stderr)
        return 1
    if a.check:
        try:
            current = DEBIAN_LIST.read_text()
        except OSError as e:
            print(f"debian_packages.py: error: {DEBIAN_LIST}: cannot read ({e})", file=sys.stderr)
            return 1
        if current != text:
            print(
                f"debian_packages.py: error: {DEBIAN_LIST} differs from what package.xml gives; "
                "run `python3 tools/debian_packages.py --write`",
                file=sys.stderr,
            )
            return 1
        return 0
    if a.write:
        sys.path.insert(0, str(REPO / "src"))
        from online_behavior_selection.common.atomic_write import atomic_write_text

        atomic_write_text(DEBIAN_LIST, text)
        return 0
    sys.stdout.write(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
