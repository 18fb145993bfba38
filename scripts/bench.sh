#!/usr/bin/env bash
# `make bench`: both benchmark campaigns (airspace-only and joint) of issue 6, 1000 cases each,
# on the reference scenario `ggs-reference` when the authors' data is present
# (../shared/ggs_aclm, or $ACLM_REFERENCE_DIR), on the embedded default `dc` otherwise.
# Outputs: out/bench/<campaign>/{cases.csv,summary.json,report.md,*.png}.
# Overrides (environment): BENCH_CASES, BENCH_WORKERS, BENCH_SCENARIO, BENCH_SEED, BENCH_OUT,
# BENCH_CAMPAIGNS (space-separated), BENCH_ARGS (extra aclm-bench arguments).
set -euo pipefail
cd "$(dirname "$0")/.."
PY=.venv/bin/python
if [ ! -x "$PY" ]; then
  echo "bench.sh: $PY not found; run 'make setup' first" >&2
  exit 1
fi
REF_DIR=${ACLM_REFERENCE_DIR:-../shared/ggs_aclm}
if [ -z "${BENCH_SCENARIO:-}" ]; then
  if [ -d "$REF_DIR" ]; then BENCH_SCENARIO=ggs-reference; else BENCH_SCENARIO=dc; fi
fi
CASES=${BENCH_CASES:-1000}
NPROC=$(nproc 2>/dev/null || echo 1)
WORKERS=${BENCH_WORKERS:-$(( NPROC < 2 ? NPROC : 2 ))}
SEED=${BENCH_SEED:-0}
OUT=${BENCH_OUT:-out/bench}
CAMPAIGNS=${BENCH_CAMPAIGNS:-airspace joint}
echo "[bench] scenario $BENCH_SCENARIO, $CASES cases per campaign, $WORKERS workers, seed $SEED"
status=0
for campaign in $CAMPAIGNS; do
  echo "[bench] campaign $campaign -> $OUT/$campaign"
  # shellcheck disable=SC2086  # BENCH_ARGS is a list of words on purpose
  "$PY" -m aclm_planner.bench.cli --campaign "$campaign" --cases "$CASES" --scenario "$BENCH_SCENARIO" \
    --out "$OUT/$campaign" --workers "$WORKERS" --seed "$SEED" ${BENCH_ARGS:-} || status=$?
done
echo "[bench] reports:"
case "$OUT" in /*) ABS_OUT=$OUT ;; *) ABS_OUT=$(pwd)/$OUT ;; esac
for campaign in $CAMPAIGNS; do
  echo "  $ABS_OUT/$campaign/report.md"
done
exit "$status"
