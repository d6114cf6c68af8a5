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
# the small outputs of each run, and its last generation, are what is committed: the report reads them there, so
# that the simulate command it prints for each selection works in any checkout of the repository
for run in "$RUN_DIR"/t0_*s/seed_*; do
  dest="$HERE/runs/$(basename "$(dirname "$run")")/$(basename "$run")"
  rm -rf "$dest"
  mkdir -p "$dest/generations"
  for f in run.json front.csv front_global.csv infeasible.csv individuals.json refine_sobol.csv refine_local.csv; do
    [ -f "$run/$f" ] && cp "$run/$f" "$dest/"
  done
  last=$(ls "$run"/generations/gen_*.csv | sort | tail -1)
  cp "$last" "$dest/generations/"
done
rm -rf "$HERE/report"
python -m nasp_drake.report "$HERE/runs" --out "$HERE/report"
echo "done: $HERE/report/report.md"
