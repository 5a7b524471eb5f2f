#!/usr/bin/env bash
# Idempotent set-up on Debian 12: Debian packages, the PyPI-only venv, and the catkin workspace
# (outside the tracked tree, under ~/.cache/online_behavior_selection/). Safe to run again; every step checks before it acts.
# Environment: OBS_WS (workspace dir), OBS_VENV (venv dir), OBS_SKIP_BUILD=1 (no catkin_make).
set -euo pipefail

REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# Build products live outside the repository: inside it, rosrun's `find -L` over the package
# would walk the workspace (which links back to the package) and the venv.
OBS_BUILD_ROOT="${OBS_BUILD_ROOT:-${XDG_CACHE_HOME:-$HOME/.cache}/online_behavior_selection/$(printf %s "$REPO" | sha1sum | cut -c1-12)}"
WS="${OBS_WS:-$OBS_BUILD_ROOT/ws}"
VENV="${OBS_VENV:-$OBS_BUILD_ROOT/venv}"
SYS_PY=/usr/bin/python3

die() { echo "setup.sh: error: $*" >&2; exit 1; }
say() { echo "setup.sh: $*"; }

# Another interpreter earlier on PATH (pyenv, conda) cannot see Debian's ROS Python.
export PATH="$VENV/bin:/usr/local/sbin:/usr/sbin:/usr/bin:/sbin:/bin:$PATH"
# A workspace sourced in the calling shell would become an underlay of this one: start clean.
unset PYTHONPATH PYENV_VERSION CMAKE_PREFIX_PATH ROS_PACKAGE_PATH LD_LIBRARY_PATH PKG_CONFIG_PATH

if [ -r /etc/os-release ]; then
  . /etc/os-release
  if [ "${ID:-}" != debian ] || [ "${VERSION_ID:-}" != 12 ]; then
    say "warning: written for Debian 12, this is ${PRETTY_NAME:-unknown}"
  fi
fi

# 1. Debian packages --------------------------------------------------------------------------
# The list is written from package.xml (tools/debian_packages.py); a stale one is refused. A
# machine without python3 yet gets it from the list.
if [ -x "$SYS_PY" ]; then
  "$SYS_PY" "$REPO/tools/debian_packages.py" --check ||
    die "tools/debian-packages.txt does not match package.xml (see above)"
fi
# One name a line; a comment may follow it (`package  # the package.xml key it provides`).
mapfile -t wanted < <(sed -e 's/#.*//' -e 's/^[[:space:]]*//' -e 's/[[:space:]]*$//' -e '/^$/d' \
  "$REPO/tools/debian-packages.txt")
missing_debs() {
  local p
  for p in "${wanted[@]}"; do
    dpkg-query -W -f='${Status}\n' "$p" 2>/dev/null | grep -q '^install ok installed$' || echo "$p"
  done
}
mapfile -t missing < <(missing_debs)
if [ "${#missing[@]}" -gt 0 ]; then
  [ "$(id -u)" -eq 0 ] || die "missing Debian packages (run as root to install): ${missing[*]}"
  say "installing ${#missing[@]} Debian packages: ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq || die "apt-get update failed"
  apt-get install -y -qq --no-install-recommends "${missing[@]}" >/tmp/obs-apt.log 2>&1 ||
    { tail -20 /tmp/obs-apt.log >&2; die "apt-get install failed (log: /tmp/obs-apt.log)"; }
  mapfile -t missing < <(missing_debs)
  [ "${#missing[@]}" -eq 0 ] || die "still missing after apt-get install: ${missing[*]}"
fi

# 2. venv with the PyPI-only packages ---------------------------------------------------------
if [ ! -x "$VENV/bin/python" ]; then
  say "creating venv $VENV"
  "$SYS_PY" -m venv --system-site-packages "$VENV" || die "could not create venv $VENV"
fi
req="$REPO/tools/requirements-venv.txt"
stamp="$VENV/.obs-requirements.sha256"
want_hash="$(sha256sum "$req" | cut -d' ' -f1)"
if [ "$(cat "$stamp" 2>/dev/null)" != "$want_hash" ]; then
  # Pin numpy (and the other Debian-built numerics) so pip never replaces them in the venv.
  constraints="$VENV/obs-constraints.txt"
  "$SYS_PY" - >"$constraints" <<'PY'
import importlib.metadata as md
for name in ("numpy", "scipy", "scikit-learn", "opencv-python", "matplotlib", "PyYAML"):
    try:
        print(f"{name}=={md.version(name)}")
    except md.PackageNotFoundError:
        pass
PY
  say "installing PyPI packages from $(basename "$req")"
  "$VENV/bin/python" -m pip install -q -r "$req" -c "$constraints" ||
    die "pip install -r $req failed"
  echo "$want_hash" >"$stamp"
fi
"$VENV/bin/python" - <<'PY' || die "the venv cannot import what the package needs (see above)"
import importlib, sys
bad = []
for mod in ("rospy", "rosbag", "rostest", "numpy", "cv2", "sklearn", "yaml", "cv_bridge",
            "matplotlib", "tqdm", "pytest", "hypothesis", "mujoco", "rosbags"):
    try:
        importlib.import_module(mod)
    except Exception as exc:  # report every failure, not only the first
        bad.append(f"{mod} ({exc.__class__.__name__}: {exc})")
import numpy
if not numpy.__version__.startswith("1."):
    bad.append(f"numpy {numpy.__version__} replaced Debian's 1.x")
if bad:
    print("setup.sh: error: cannot import: " + "; ".join(bad), file=sys.stderr)
    sys.exit(1)
PY

# 3. catkin workspace -------------------------------------------------------------------------
mkdir -p "$WS/src"
link="$WS/src/online_behavior_selection"
if [ "$(readlink "$link" 2>/dev/null)" != "$REPO" ]; then
  rm -rf "$link"
  ln -s "$REPO" "$link"
fi
if [ "${OBS_SKIP_BUILD:-0}" != 1 ]; then
  say "building workspace $WS"
  (cd "$WS" && catkin_make -DPYTHON_EXECUTABLE="$VENV/bin/python" -DCMAKE_BUILD_TYPE=Release \
      -j"$(nproc)" >"$WS/build.log" 2>&1) ||
    { grep -E -m 20 -B2 -A8 'error|Error|CMake Error' "$WS/build.log" >&2 || tail -40 "$WS/build.log" >&2
      die "catkin_make failed (full log: $WS/build.log)"; }
fi
say "ok (workspace $WS, venv $VENV)"
