#!/usr/bin/env bash
# Reproduce every thesis figure of docs/RESULTS.md and copy the plots and summaries into docs/figures.
#
# Usage: scripts/reproduce_all.sh [RESULTS_DIR] [extra `sb3-dpg reproduce` options, e.g. --workers 2]
#
# Each figure runs as `sb3-dpg reproduce <id> --out RESULTS_DIR/fig-<id>` (resumable: rerunning skips
# finished runs, and runs shared with an earlier figure are copied from its directory). Its log goes
# to RESULTS_DIR/logs/fig-<id>.log. The Cart Pole figure (4-24) runs last: it is the long one.
set -euo pipefail

cd "$(dirname "$0")/.."
results="${1:-results/figures}"
shift || true
mkdir -p "$results/logs" docs/figures

figures=$(python -c "from sb3_dpg.experiments.figures import figure_ids; print(' '.join(figure_ids()))")
for figure in $figures; do
    sb3-dpg reproduce "$figure" --out "$results/fig-$figure" "$@" 2>&1 | tee "$results/logs/fig-$figure.log" | tail -n 1
    cp "$results/fig-$figure/figure.png" "docs/figures/fig-$figure.png"
    cp "$results/fig-$figure/summary.csv" "docs/figures/fig-$figure-summary.csv"
done
