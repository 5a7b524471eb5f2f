# Sourced by the tools/ scripts: the interpreter that sees Debian's ROS Python, and the workspace.
OBS_REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
OBS_WS="${OBS_WS:-$OBS_REPO/.ws}"
OBS_VENV="${OBS_VENV:-$OBS_REPO/.venv}"
export PATH="$OBS_VENV/bin:/usr/local/sbin:/usr/sbin:/usr/bin:/sbin:/bin"
unset PYTHONPATH PYENV_VERSION
export MUJOCO_GL="${MUJOCO_GL:-egl}"
export ROS_PYTHON_VERSION=3
# shellcheck disable=SC1091
set +u
source "$OBS_WS/devel/setup.bash"
set -u 2>/dev/null || true
