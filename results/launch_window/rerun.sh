#!/usr/bin/env bash
# Reruns the committed launch-window campaign end to end (three independent seeds, each a chain of eleven launch
# times by continuation: global search, Sobol sample, local search, inward pass, second outward pass, mirror pass), then its report.
#   bash results/launch_window/rerun.sh [RUN_DIR]        (default RUN_DIR: runs/launch_window)
# RUN_DIR keeps everything (checkpoints, trajectories, plots); the same command continues an interrupted campaign.
# The small outputs of each run are copied into results/launch_window/runs/ (the local searches' logs gzipped) and
# the report is written from that copy, so that the simulate command it prints for each selection works in any
# checkout of the repository.
set -euo pipefail
cd "$(dirname "$0")/../.."
RUN_DIR=${1:-runs/launch_window}
HERE=results/launch_window
python -m nasp_drake.window --config "$HERE/window.toml" --out "$RUN_DIR" --report "$RUN_DIR/report"
rm -rf "$HERE/runs" "$HERE/report"
mkdir -p "$HERE/runs"
cp "$RUN_DIR/window.json" "$RUN_DIR/window.toml.json" "$HERE/runs/"
for run in "$RUN_DIR"/t0_*s/seed_*; do
  dest="$HERE/runs/$(basename "$(dirname "$run")")/$(basename "$run")"
  mkdir -p "$dest/generations"
  for f in run.json front.csv front_global.csv individuals.json refine_sobol.csv refine_local.none refine_inward.none refine_outward.none refine_mirror.none; do
    [ -f "$run/$f" ] && cp "$run/$f" "$dest/"
  done
  for f in refine_local.csv refine_inward.csv refine_outward.csv refine_mirror.csv; do
    [ -f "$run/$f" ] && gzip -9 -n -c "$run/$f" > "$dest/$f.gz"
  done
  cp "$run"/generations/gen_*.csv "$dest/generations/"
done
python -m nasp_drake.window --config "$HERE/window.toml" --out "$HERE/runs" --report-only --report "$HERE/report"
echo "done: $HERE/report/report.md"
