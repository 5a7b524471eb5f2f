#!/usr/bin/env bash
# The main job, set-up included: one simulated drawer-opening episode under the paper's strong
# disturbance, then one ball-grasping episode, headless and in lockstep. Prints the state and
# controller timeline and the outcome; writes a belief-over-time PNG per episode.
# Usage: tools/demo.sh [OUT_DIR]   (default: out/demo)
set -uo pipefail
REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$REPO/tools/setup.sh" || exit 1
# shellcheck disable=SC1091
source "$REPO/tools/env.sh"
OUT="${1:-$REPO/out/demo}"
status=0
# task condition seed; ball seed 1 lifted all three balls out (58 s), seed 3 one
# (results/ball_grasping_2026-12-18* in 3383eb9)
for spec in "drawer_opening strong 1" "ball_grasping none 1"; do
  set -- $spec
  rosrun online_behavior_selection run_episode --task "$1" --method reactive --condition "$2" \
    --seed "$3" --out "$OUT" --plot --print-timeline || status=1
done
echo "records and belief plots: $OUT/trials/"
exit $status
