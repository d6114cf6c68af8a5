"""The first-run compile time of two source trees measured side by side, one on each core, at the same moment.

    python -m nasp_drake.measure.cold_start_pair --against ../other_checkout                # 4 rounds, about 5 min
    python -m nasp_drake.measure.cold_start_pair --against ../other_checkout --rounds 6 --json pair.json

On a machine whose speed moves from one minute to the next (docs/speed.md), timing two trees one after the other
cannot tell them apart. Here both first ascents start together, each pinned to a core of its own (``taskset``), and
the cores are swapped from one round to the next, so both see the same machine. Each child is the ``cold_start``
child of ``benchmarks`` (a new process, a new empty kernel cache of its own, import, vehicle, the example ascent),
run with ``PYTHONPATH`` set to its tree. Reported per round: each child's wall time, its own CPU time (user +
system: what the compile costs), the ratio of the two and whether both flew the same final state. Needs two
cores and ``taskset``; the other tree may be any checkout of this package (its layout before the layers too).
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

THIS_TREE = Path(__file__).resolve().parents[2]


def schedule(rounds: int) -> list[tuple[str, str]]:
    """Which tree runs on core 0 and which on core 1, round by round: swapped every round."""
    return [("this", "other") if r % 2 == 0 else ("other", "this") for r in range(rounds)]


def one_round(trees: dict, order: tuple[str, str], python=sys.executable) -> dict:
    """Both trees' first ascents at once, ``order[k]`` on core k; {name: {wall_s, cpu_s, first_ascent_s, ...}}."""
    from ..runtime.kernel_cache import CACHE_ENV
    from .benchmarks import _FIRST_ASCENT_CHILD

    started = {}
    folders = []
    try:
        for core, name in enumerate(order):
            folder = tempfile.mkdtemp(prefix=f"nasp_drake_pair_{name}_")
            folders.append(folder)
            env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
            env[CACHE_ENV] = folder
            env["PYTHONPATH"] = str(trees[name])
            # output to files: the children are reaped with os.wait4 (for their own CPU time), not read while they run
            stdout = open(os.path.join(folder, "stdout.txt"), "w")
            stderr = open(os.path.join(folder, "stderr.txt"), "w")
            proc = subprocess.Popen(["taskset", "-c", str(core), python, "-c", _FIRST_ASCENT_CHILD], env=env,
                                    stdout=stdout, stderr=stderr, cwd=folder)
            stdout.close()
            stderr.close()
            started[proc.pid] = (name, core, time.perf_counter(), proc)
        out = {}
        while started:
            pid, status, usage = os.wait4(-1, 0)
            if pid not in started:
                continue
            name, core, t, proc = started.pop(pid)
            wall = time.perf_counter() - t
            folder = folders[core]
            stdout = Path(folder, "stdout.txt").read_text()
            stderr = Path(folder, "stderr.txt").read_text()
            proc.returncode = os.waitstatus_to_exitcode(status)
            if proc.returncode != 0:
                raise RuntimeError(f"the first ascent of {trees[name]} failed: {stderr.strip().splitlines()[-1:]}")
            child = json.loads(stdout.strip().splitlines()[-1])
            out[name] = {"core": core, "wall_s": wall, "cpu_s": usage.ru_utime + usage.ru_stime,
                         "first_ascent_s": child["first_ascent_s"], "package": child["package"],
                         "reason": child["reason"], "final_state": child["final_state"]}
        return out
    finally:
        for folder in folders:
            shutil.rmtree(folder, ignore_errors=True)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m nasp_drake.measure.cold_start_pair",
                                     description="First-run compile time of this tree and another, side by side.")
    parser.add_argument("--against", required=True, type=Path, help="the other source tree (a checkout's root)")
    parser.add_argument("--rounds", type=int, default=4, help="rounds, cores swapped each round (default 4, 2-20)")
    parser.add_argument("--json", default=None, help="write every round's numbers to this file")
    args = parser.parse_args(argv)
    if not 2 <= args.rounds <= 20:
        parser.error(f"--rounds must lie in [2, 20], got {args.rounds}")
    if not (args.against / "nasp_drake" / "__init__.py").is_file():
        parser.error(f"--against {args.against}: not a source tree of this package (no nasp_drake/__init__.py in it)")
    if shutil.which("taskset") is None or (os.cpu_count() or 1) < 2:
        parser.error("needs two cores and taskset (util-linux): each tree runs on a core of its own")
    trees = {"this": THIS_TREE, "other": args.against.resolve()}
    rows = []
    print(f"this tree {trees['this']}, other tree {trees['other']}; load average {os.getloadavg()[0]:.2f}")
    for r, order in enumerate(schedule(args.rounds), start=1):
        res = one_round(trees, order)
        same = res["this"]["final_state"] == res["other"]["final_state"]
        ratio = res["this"]["cpu_s"] / res["other"]["cpu_s"]
        rows.append({"round": r, "cores": list(order), "ratio_cpu_this_over_other": ratio, "same_final_state": same,
                     "load_average": os.getloadavg()[0], **{f"{k}_{n}": v for n in res for k, v in res[n].items()
                                                            if k != "final_state"}})
        print(f"round {r} (core 0: {order[0]}): CPU this {res['this']['cpu_s']:.1f} s, other "
              f"{res['other']['cpu_s']:.1f} s, this / other {ratio:.3f}; wall {res['this']['wall_s']:.1f} / "
              f"{res['other']['wall_s']:.1f} s; same final state: {same}")
    ratios = sorted(row["ratio_cpu_this_over_other"] for row in rows)
    print(f"this / other, CPU: {ratios[0]:.3f} - {ratios[-1]:.3f} over {len(rows)} rounds")
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
