# Sourced by the tools/ scripts: the interpreter that sees Debian's ROS Python, and the workspace.
OBS_REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
OBS_BUILD_ROOT="${OBS_BUILD_ROOT:-${XDG_CACHE_HOME:-$HOME/.cache}/online_behavior_selection/$(printf %s "$OBS_REPO" | sha1sum | cut -c1-12)}"
OBS_WS="${OBS_WS:-$OBS_BUILD_ROOT/ws}"
OBS_VENV="${OBS_VENV:-$OBS_BUILD_ROOT/venv}"
export PATH="$OBS_VENV/bin:/usr/local/sbin:/usr/sbin:/usr/bin:/sbin:/bin:$PATH"  # system dirs before pyenv/conda
unset PYTHONPATH PYENV_VERSION
export MUJOCO_GL="${MUJOCO_GL:-egl}"
export ROS_PYTHON_VERSION=3
# shellcheck disable=SC1091
set +u
source "$OBS_WS/devel/setup.bash"
set -u 2>/dev/null || true
