#!/usr/bin/env bash
# Reruns the committed launch-window campaign end to end: optimisation, front refinement, report.
#   bash results/launch_window/rerun.sh [RUN_DIR]        (default RUN_DIR: runs/launch_window)
# The raw run directory (every generation, checkpoints) goes to RUN_DIR; the small outputs that are
# committed (report, fronts, selected individuals, run.json) are copied into results/launch_window/.
set -euo pipefail
cd "$(dirname "$0")/../.."
RUN_DIR=${1:-runs/launch_window}
HERE=results/launch_window
python -m nasp_drake.optimize --config "$HERE/campaign.toml" --out "$RUN_DIR" --overwrite
python -m nasp_drake.refine "$RUN_DIR" --sobol 96 --local 2 --local-iterations 3 --box thesis --node-tolerance-deg 0.25 --inclination-tolerance-deg 0.1
python -m nasp_drake.report "$RUN_DIR" --out "$HERE/report"
for run in "$RUN_DIR"/t0_*s/seed_*; do
  dest="$HERE/runs/$(basename "$(dirname "$run")")/$(basename "$run")"
  mkdir -p "$dest"
  for f in run.json front.csv front_global.csv infeasible.csv individuals.json refine_sobol.csv refine_local.csv; do
    [ -f "$run/$f" ] && cp "$run/$f" "$dest/"
  done
done
echo "done: $HERE/report/report.md"
