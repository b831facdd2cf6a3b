#!/usr/bin/env bash
# The controller never reads the simulation's truth (issue 18): no line of code (comments
# aside) in the controller's modules names the simulator, the simulated hardware or a
# truth accessor, and no controller module links them. Prints the offending lines and
# exits 1, or says so and exits 0. Run from anywhere; CI runs it.
set -euo pipefail
cd "$(dirname "$0")/.."
controller=(agents system servo vision tasks)
pattern='#include <linework/sim|\bsim(_system)?::|\btrue_[a-z]|\btrue(WorldPose|Pose|Rig)\b|SimBoltFeatures|measureHoleForServo|trueBoltContact'
# Comments removed (from // to the end of the line) before matching.
hits=$(find "${controller[@]}" -name '*.cpp' -o -name '*.hpp' | sort | while read -r f; do
         sed 's://.*$::' "$f" | grep -nE "$pattern" | sed "s|^|$f:|" || true
       done)
links=$(grep -nE 'linework::sim\b|linework::sim_system' "${controller[@]/%//CMakeLists.txt}" || true)
if [ -n "$hits$links" ]; then
  echo "check-controller-truth: the controller names the simulation or its truth:" >&2
  [ -n "$hits" ] && echo "$hits" >&2
  [ -n "$links" ] && echo "$links" >&2
  exit 1
fi
echo "check-controller-truth: no controller source (${controller[*]}) names the simulation or its truth"
