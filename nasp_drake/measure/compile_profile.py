"""Where the first ascent's compile time goes: numba's compile events per dispatcher, from an empty kernel cache.

    python -m nasp_drake.measure.compile_profile            # the example ascent, the 25 largest dispatchers
    python -m nasp_drake.measure.compile_profile --top 60 --json profile.json

It measures in a child process whose ``NASP_DRAKE_CACHE`` names a new temporary folder (removed after), so nothing
comes from a cache. For each dispatcher it reports the number of compilations (one per argument-type
signature; a constant argument of a compiled caller counts as a type of its own, ``Literal[int](0)``) and the
*exclusive* time: the time of its compile events less that of the compilations nested in them (numba compiles a
callee while it types the caller). numba links the LLVM module of every callee into its caller and optimises it
there again, so a dispatcher's exclusive time includes that work on everything below it: the loop's exclusive time
grows with the whole tree. docs/speed.md, "The first run", has the measurements.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import sys
import tempfile
import time


class CompileTimes:
    """Exclusive and inclusive compile time and compilation count per dispatcher name, from nested start/end events."""

    def __init__(self, clock=time.perf_counter):
        self.clock = clock
        self.stack = []  # [name, start, time of the nested compilations]
        self.exclusive, self.inclusive, self.count = {}, {}, {}

    def start(self, name: str):
        self.stack.append([name, self.clock(), 0.0])

    def end(self):
        name, started, nested = self.stack.pop()
        elapsed = self.clock() - started
        self.exclusive[name] = self.exclusive.get(name, 0.0) + elapsed - nested
        self.inclusive[name] = self.inclusive.get(name, 0.0) + elapsed
        self.count[name] = self.count.get(name, 0) + 1
        if self.stack:
            self.stack[-1][2] += elapsed

    def rows(self) -> list[dict]:
        """One row per dispatcher, the largest exclusive time first."""
        return [{"dispatcher": n, "compilations": self.count[n], "exclusive_s": self.exclusive[n],
                 "inclusive_s": self.inclusive[n]} for n in sorted(self.exclusive, key=lambda n: -self.exclusive[n])]


def _listen(times: CompileTimes):
    from numba.core import event

    class Listener(event.Listener):
        def on_start(self, ev):
            f = ev.data["dispatcher"].py_func
            times.start(f"{f.__module__}.{f.__qualname__}")

        def on_end(self, ev):
            times.end()

    event.register("numba:compile", Listener())


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m nasp_drake.measure.compile_profile",
                                     description="Compile time per numba dispatcher of the first ascent, empty cache.")
    parser.add_argument("--top", type=int, default=25, help="dispatchers to print (default 25)")
    parser.add_argument("--json", default=None, help="write every dispatcher's row to this file")
    parser.add_argument("--child", action="store_true", help=argparse.SUPPRESS)  # the measuring process
    args = parser.parse_args(argv)
    if args.top < 1:
        parser.error(f"--top must be at least 1, got {args.top}")
    if args.child:
        return _profile(args)
    # the package points numba at its cache when it is imported: the measurement runs in a child process whose
    # environment names a new, empty cache folder from the start (as benchmarks' cold start does)
    import subprocess

    from ..runtime.kernel_cache import CACHE_ENV

    folder = tempfile.mkdtemp(prefix="nasp_drake_compile_profile_")
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    env[CACHE_ENV] = folder
    command = [sys.executable, "-m", "nasp_drake.measure.compile_profile", "--child", "--top", str(args.top)]
    if args.json:
        command += ["--json", os.path.abspath(args.json)]
    try:
        return subprocess.run(command, env=env).returncode
    finally:
        shutil.rmtree(folder, ignore_errors=True)  # the kernels compiled into it are not kept


def _profile(args) -> int:
    from numba.core import config

    from ..runtime.kernel_cache import CACHE_ENV

    folder = os.environ.get(CACHE_ENV, "")
    if not folder or not str(config.CACHE_DIR).startswith(folder):
        print(f"compile_profile: numba's cache is {config.CACHE_DIR}, not a folder under ${CACHE_ENV}", file=sys.stderr)
        return 2
    times = CompileTimes()
    _listen(times)
    t0 = time.perf_counter()
    from .benchmarks import _example_decision
    from ..model.vehicle.data import load_vehicle
    from ..simulation.evaluate import evaluate
    from ..simulation.scenario import AscentScenario

    vehicle = load_vehicle()
    t1 = time.perf_counter()
    result = evaluate(_example_decision(), AscentScenario(), vehicle)
    t2 = time.perf_counter()
    rows = times.rows()
    print(f"import and vehicle {t1 - t0:.1f} s, first ascent {t2 - t1:.1f} s ({result.termination_reason}); "
          f"{len(rows)} dispatchers, {sum(r['compilations'] for r in rows)} compilations, "
          f"{sum(r['exclusive_s'] for r in rows):.1f} s of compile events (empty cache {config.CACHE_DIR}, removed after)")
    print(f"{'exclusive [s]':>13} {'inclusive [s]':>13} {'compilations':>12}  dispatcher")
    for r in rows[:args.top]:
        print(f"{r['exclusive_s']:13.2f} {r['inclusive_s']:13.2f} {r['compilations']:12d}  {r['dispatcher']}")
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"first_ascent_s": t2 - t1, "import_s": t1 - t0, "dispatchers": rows}, f, indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
