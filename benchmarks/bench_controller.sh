#!/usr/bin/env bash
# Controller benchmark on one core: tick compute p50/p99 at 500 Hz, IBVS image processing p50/p95
# at 640x480. Usage: benchmarks/bench_controller.sh [ticks] [frames]
# Needs the workspace built (bash tools/setup.sh). Writes out/bench_controller.txt (atomically).
set -euo pipefail
REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# shellcheck disable=SC1091
source "$REPO/tools/env.sh"
bin="$OBS_WS/devel/lib/online_behavior_selection/bench_controller"
[ -x "$bin" ] || { echo "bench_controller.sh: $bin not built (run tools/setup.sh)" >&2; exit 1; }
mkdir -p "$REPO/out"
tmp="$(mktemp "$REPO/out/.bench_controller.XXXXXX")"
status=0
{
  echo "# $(date -u +%FT%TZ) $(uname -n), one core (taskset -c 0), OpenCV threads on that core"
  taskset -c 0 "$bin" "${1:-5000}" "${2:-100}" 2> >(grep -v 'root link' >&2)
} | tee "$tmp" || status=$?
mv "$tmp" "$REPO/out/bench_controller.txt"
exit "$status"
