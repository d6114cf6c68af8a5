"""Speed benchmarks on the example ascent (printed numbers, not tests).

    python -m nasp_drake.benchmarks [--json] [--batch 16] [--repeats 3] [--skip-drake] [--skip-cold-start] [--quiet]

Measures, on examples/decision_t0_0_reaches_orbit.json (a whole ascent to 120 km):

- ``fast_s_per_ascent``: the fast path (one core), minimum of ``--repeats`` warm runs;
- ``drake_s_per_ascent``: the same ascent through the Drake Diagram and our RK4 simulator;
- ``batch_ascents_per_s``: a batch of ``--batch`` ascents (the example with jittered gamma nodes, so
  the lengths differ) on all cores, and the ratio to the same batch on one thread; the two are flown in
  alternation ``--repeats`` times and the minimum wall time of each is used (every repeat's times and ratio are
  in ``batch_wall_s_*`` and ``batch_speedups_by_repeat``);
- ``plant_floor_s_per_ascent``: the plant's share, the example's own RK4 steps and post-step evaluations
  replayed at its flown states and actuator commands, without the G&C chain (the cost any closed-loop
  ascent of this model with this integrator pays); ``fast_over_plant_floor`` is the ratio, and
  1 - 1 / ratio the G&C chain's share of a step;
- ``bare_lookup_s_per_ascent``: a lower floor, a bare RK4 loop over the same number of steps that makes
  only the fused table lookups a step needs (5 model evaluations: 5 x 5 interval searches, 28
  aerodynamic and 2 engine lookups each, plus the G&C chain's re-evaluations and 15 derivative
  lookups) and no physics; ``fast_over_floor`` is the ratio;
- ``cold_start_s``: the first ascent of a new process with a fresh, empty kernel cache (a child process with
  ``NASP_DRAKE_CACHE`` set to a new temporary folder: import, vehicle, the example ascent, compiling every
  kernel it uses), and ``warm_start_s``, the same child again on the cache the first one filled;
- ``steps``, ``cores``, ``load_average`` (1-minute, before and after), and per-step microseconds;
  for the batch also its CPU times, ``batch_cpu_overhead`` and ``batch_cores_used`` (see below).

Wall-clock numbers on a shared machine depend on its load: the load average is reported with them.
"""

from __future__ import annotations

import argparse
import json
import sys

from .measure.benchmarks import run

def _table(result: dict) -> str:
    rows = [
        ("steps of the example ascent", f"{result['steps']}"),
        ("fast path, s per ascent (min)", f"{result['fast_s_per_ascent']:.4f}  ({result['fast_us_per_step']:.2f} us/step; "
                                          f"CPU {result['fast_cpu_s_per_ascent']:.4f} s)"),
        ("plant floor (RK4 + post-step, no G&C)", f"{result['plant_floor_s_per_ascent']:.4f}  "
                                                  f"(fast / plant floor = {result['fast_over_plant_floor']:.2f})"),
        ("floor (bare RK4 + fused lookups)", f"{result['bare_lookup_s_per_ascent']:.4f}  "
                                             f"(fast / floor = {result['fast_over_floor']:.2f})"),
        ("Drake path, s per ascent", "skipped" if result["drake_s_per_ascent"] is None else
         f"{result['drake_s_per_ascent']:.2f}  ({result['drake_us_per_step']:.0f} us/step)"),
        (f"batch of {result['batch_size']}, ascents per s", f"{result['batch_ascents_per_s']:.2f} all cores, "
         f"{result['batch_one_thread_ascents_per_s']:.2f} one thread "
         f"(x{result['batch_speedup_all_cores_vs_one']:.2f}; {result['batch_cores_used']:.2f} cores used, "
         f"CPU overhead x{result['batch_cpu_overhead']:.2f})"),
        ("first ascent, fresh kernel cache / warm", "skipped" if result["cold_start_s"] is None else
         f"{result['cold_start_s']:.1f} s / {result['warm_start_s']:.1f} s (new process, import to result)"),
        ("450,000-ascent campaign, projected", f"{result['campaign_450k_hours_projected']:.1f} h"),
        ("cores / load average (1 min, before, after)", f"{result['cores']} / {result['load_average'][0]:.2f}, "
                                                         f"{result['load_average'][1]:.2f}"),
    ]
    width = max(len(r[0]) for r in rows)
    return "\n".join(f"{name:<{width}}  {value}" for name, value in rows)


def main(argv=None):
    parser = argparse.ArgumentParser(prog="python -m nasp_drake.benchmarks", description=__doc__.split("\n\n")[0])
    parser.add_argument("--json", action="store_true", help="print one JSON object (progress goes to stderr)")
    parser.add_argument("--batch", type=int, default=16, help="batch size for the all-cores figure (default 16, about "
                        "a minute in all; docs/speed.md measures --batch 64)")
    parser.add_argument("--repeats", type=int, default=3, help="repeats of the fast-path and floor timings (min; default 3)")
    parser.add_argument("--skip-drake", action="store_true", help="skip the Drake-path ascent")
    parser.add_argument("--skip-cold-start", action="store_true", help="skip the first ascent with a fresh kernel "
                        "cache (about a minute of compilation)")
    parser.add_argument("--tables", default=None, help="directory of the vehicle tables")
    parser.add_argument("--quiet", action="store_true", help="no progress lines")
    args = parser.parse_args(argv)
    if args.batch < 1 or args.repeats < 1:
        parser.exit(2, "error: --batch and --repeats must be positive integers\n")
    stream = sys.stderr if args.json else sys.stdout

    def say(text):
        if not args.quiet:
            print(text, file=stream, flush=True)

    result = run(batch=args.batch, repeats=args.repeats, skip_drake=args.skip_drake, table_dir=args.tables, say=say,
                 skip_cold_start=args.skip_cold_start)
    print(json.dumps(result) if args.json else _table(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
