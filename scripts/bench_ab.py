"""Benchmark: ``env.step`` of this checkout against another revision, in the same run.

The other revision is exported with ``git archive`` to a temporary folder; each round runs one
child process per tree (alternating, so both see the same machine load) that replays the LQR's
actions of ``nominal_step`` through ``gymnasium.make`` and measures the CPU time per step
(``time.process_time``, the median over blocks). The result: the median over rounds of each
tree, their ratio, the median of the per-round ratios (robust to a load that drifts) and the
ratio of the fastest rounds.

    python scripts/bench_ab.py [--base main] [--rounds 7] [--scenario nominal_step]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

CHILD = r"""
import json, statistics, sys, time
import gymnasium as gym, numpy as np
import controllers, sidestick_env
from sidestick_env import run_episode
assert sidestick_env.__file__.startswith(sys.argv[1]), sidestick_env.__file__
env = gym.make("sidestick_env:Sidestick-v0", scenario=sys.argv[2])
actions = [np.array(u) for u in run_episode(env, controllers.LQR(), seed=0)["demand"]]
times = []
for _ in range(int(sys.argv[3])):
    env.reset(seed=0)
    t0 = time.process_time()
    for a in actions:
        env.step(a)
    times.append((time.process_time() - t0) / len(actions))
print(json.dumps(statistics.median(times)))
"""


def measure(tree: Path, scenario: str, blocks: int) -> float:
    env = dict(os.environ, PYTHONPATH=str(tree), OPENBLAS_NUM_THREADS="1")
    env.setdefault("MUJOCO_GL", "egl")
    out = subprocess.run([sys.executable, "-c", CHILD, str(tree), scenario, str(blocks)],
                         capture_output=True, text=True, check=True, env=env, cwd=tree)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--base", default="main", help="git revision to compare against")
    ap.add_argument("--rounds", type=int, default=7)
    ap.add_argument("--blocks", type=int, default=9, help="timed episodes per child")
    ap.add_argument("--scenario", default="nominal_step")
    ap.add_argument("--this", default=None, help="git revision to measure instead of the "
                    "working tree (so that edits made meanwhile do not mix in)")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        def export(rev: str) -> Path:
            tree = Path(tmp) / rev.replace("/", "_")
            tree.mkdir()
            archive = subprocess.run(["git", "-C", str(ROOT), "archive", rev],
                                     capture_output=True, check=True).stdout
            subprocess.run(["tar", "-x", "-C", str(tree)], input=archive, check=True)
            return tree

        this = ROOT if args.this is None else export(args.this)
        trees = {"this checkout": this, args.base: export(args.base)}
        results: dict[str, list[float]] = {name: [] for name in trees}
        for _ in range(args.rounds):
            for name, tree in trees.items():
                results[name].append(measure(tree, args.scenario, args.blocks))
    us = {name: 1e6 * statistics.median(v) for name, v in results.items()}
    for name, v in us.items():
        spread = ", ".join(f"{1e6 * x:.2f}" for x in results[name])
        print(f"{name:<16} env.step {v:7.2f} us CPU (median of {args.rounds} rounds: {spread})")
    mine, theirs = us["this checkout"], us[args.base]
    print(f"ratio this / {args.base}: {mine / theirs:.3f} ({100 * (mine / theirs - 1):+.1f} %) "
          f"of the medians")
    # each round measures both trees back to back: their ratio cancels most of the machine's
    # load, which drifts over minutes; the fastest runs are the least disturbed
    pairs = statistics.median(a / b for a, b in zip(results["this checkout"], results[args.base]))
    fastest = min(results["this checkout"]) / min(results[args.base])
    print(f"median of the per-round ratios {pairs:.3f} ({100 * (pairs - 1):+.1f} %), ratio of "
          f"the fastest rounds {fastest:.3f} ({100 * (fastest - 1):+.1f} %)")


if __name__ == "__main__":
    main()
