#!/usr/bin/env bash
# Full chaos campaign (issue 12): the suite under CPU load with a 1000-emergency burst, hostile
# and 5 MB messages, kill -9 + restarts, a late joiner; 20 lossy-proxy hand-offs per condition to
# MAVSDK; demo landings under load. Writes docs/benchmarks/chaos/{report.md,summary.json}.
#   scripts/chaos.sh [--profile short|full] [--phases suite,lossy,demo]
set -euo pipefail
cd "$(dirname "$0")/.."
eval "$(.venv/bin/python -m aclm_msgs_json.ros_env --sh)"
exec timeout 3600 .venv/bin/python tests/chaos_harness.py --profile full --report docs/benchmarks/chaos "$@"
