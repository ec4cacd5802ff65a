#!/usr/bin/env bash
# `make test`'s pytest part: three sessions, two of them side by side (docs/design.md, the test layout).
#   1. the wall_clock tests (a node set running free on the wall clock), one at a time, at normal priority;
#   2. beside them, at nice 10, the tests that start no ROS on 2 workers: they use the core that 1 leaves
#      idle, and yield it at once to a free-run node when it wakes up;
#   3. then the other ROS process tests (lockstep, or one node driven by the test) on 2 workers.
# Every session runs to its end; the exit status is non-zero if any failed.
set -uo pipefail
cd "$(dirname "$0")/.."
args=("$@")
SECONDS=0
log="$(mktemp "${TMPDIR:-/tmp}/cdpr-tests-without-ros.XXXXXX")"
nice -n 10 python -m pytest tests -m 'not ros_process' -n 2 --durations=5 "${args[@]}" >"$log" 2>&1 &
beside=$!
trap 'kill "$beside" 2>/dev/null; wait "$beside" 2>/dev/null; rm -f "$log"' EXIT
echo "== the tests without ROS run beside the wall_clock tests (nice 10); their report follows them"
python -m pytest tests -m wall_clock --durations=12 "${args[@]}"
wall=$?
python -m pytest tests -m 'ros_process and not wall_clock' -n 2 --durations=5 "${args[@]}"
ros=$?
wait "$beside"
cpu=$?
echo "== the tests without ROS (beside the wall_clock tests, nice 10):"
cat "$log"
echo "== exit status: wall_clock $wall, ROS process $ros, without ROS $cpu; pytest took ${SECONDS} s (the three sessions)"
[ "$wall" -eq 0 ] && [ "$ros" -eq 0 ] && [ "$cpu" -eq 0 ]
