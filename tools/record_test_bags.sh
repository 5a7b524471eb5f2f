#!/usr/bin/env bash
# Re-record the bags of test/data/ from the simulator (doc/inspection.md, "Test bags").
# Each is one lockstep episode of the named method's supervisor recorded with `rosbag record`
# (colour JPEG-compressed at 3 Hz, display-only topics thinned, bz2 chunks); see
# src/online_behavior_selection/inspection/record_bag.py for the topic list.
#   tools/record_test_bags.sh            # all six, about 15 min on 2 cores
#   tools/record_test_bags.sh drawer_strong
#   OBS_BAG_DIR=/tmp/bags tools/record_test_bags.sh balls_none   # elsewhere (default test/data)
# After re-recording, re-measure the replay figures and update the bag_*.test parameters.
set -euo pipefail
cd "$(dirname "$0")/.."
# shellcheck disable=SC1091
source tools/env.sh
export MUJOCO_GL="${MUJOCO_GL:-egl}"
out_dir="${OBS_BAG_DIR:-test/data}"
mkdir -p "$out_dir"

# name task method condition seed sim-seconds (at most; a drawer episode stops 2 s after
# success). The ball task's linear replays get linear episodes (each method replays its own
# runs; the drawer's linear replays still use the reactive bags).
BAGS=(
  "drawer_none drawer_opening reactive none 3 45"
  "drawer_strong drawer_opening reactive strong 1 45"
  "balls_none ball_grasping reactive none 1 20"
  "balls_pushed ball_grasping reactive test/data/balls_pushed.yaml 1 20"
  "balls_none_linear ball_grasping linear none 1 20"
  "balls_pushed_linear ball_grasping linear test/data/balls_pushed.yaml 1 20"
)
wanted=("$@")
for entry in "${BAGS[@]}"; do
  read -r name task method condition seed limit <<<"$entry"
  if [ ${#wanted[@]} -gt 0 ] && [[ ! " ${wanted[*]} " == *" $name "* ]]; then continue; fi
  echo "record_test_bags: $name ($task, $method, $condition, seed $seed, <= $limit s)"
  python -m online_behavior_selection.inspection.record_bag --task "$task" --method "$method" \
    --condition "$condition" --seed "$seed" --sim-limit "$limit" --image-rate 3 \
    --jpeg-quality 70 --out "$out_dir/$name.bag"
done
du -ch "$out_dir"/*.bag | tail -1
