"""A ROS master of one's own on a free loopback port (benchmarks, episodes, workers)."""

from __future__ import annotations

import os
import socket
import subprocess


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def start_master(port: int | None = None):
    """Start `rosmaster --core` on `port` (a free one if None) and point this process at it.

    Returns (process, environment for child processes); the caller terminates the process."""
    port = port or free_port()
    env = dict(os.environ, ROS_MASTER_URI=f"http://127.0.0.1:{port}")
    os.environ["ROS_MASTER_URI"] = env["ROS_MASTER_URI"]
    proc = subprocess.Popen(
        ["rosmaster", "--core", "-p", str(port)],
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    return proc, env
