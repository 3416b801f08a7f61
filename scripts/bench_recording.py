"""Benchmark: what rerun recording adds, measured against the bare simulation in the same run.

* ``RerunRecorder`` per step: a ``Sidestick-v0`` episode replaying LQR's actions, bare and
  wrapped (to a file, flushes at ``flush_every`` and at reset included), median over blocks;
  the added cost per step (goal < 20 us). Closing the file is reported apart (once per file).
* A multi-run set (default 2 scenarios x 3 LQR predictors): simulating it (``gym.make`` +
  ``run_episode`` per run) against writing its recording with ``record``, in the same round
  (goal < 20 % of the simulation time; the median of the rounds' shares, since this machine's
  speed drifts between rounds). The real ``sidestick compare`` also computes metrics and
  tables, so there the share is smaller.
* Importing rerun-sdk, once per process (in a fresh interpreter, after ``sidestick_env``):
  a command that writes a recording pays it on top.

    python scripts/bench_recording.py [--repeats 7] [--scenarios nominal_step disturbed]
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import gymnasium as gym
import numpy as np

import controllers
import sidestick_env  # noqa: F401  (registers Sidestick-v0)
from sidestick_env import RerunRecorder, run_episode
from sidestick_env.experiments.recording import record

PREDICTORS = ("exact", "smith", "filtered_smith")


def replay(env, actions, seed=0) -> float:
    """Seconds for one reset and the steps of ``actions``."""
    t0 = time.perf_counter()
    env.reset(seed=seed)
    for a in actions:
        env.step(a)
    return time.perf_counter() - t0


def bench_wrapper(scenario: str, repeats: int, flush_every: int, folder: Path) -> None:
    bare = gym.make("sidestick_env:Sidestick-v0", scenario=scenario)
    actions = [np.array(u) for u in run_episode(bare, controllers.LQR(), seed=0)["demand"]]
    n = len(actions)
    wrapped = RerunRecorder(gym.make("sidestick_env:Sidestick-v0", scenario=scenario),
                            folder / "wrapper.rrd", name="lqr", flush_every=flush_every)
    replay(bare, actions), replay(wrapped, actions)   # warm up both
    t_bare, t_wrapped = [], []
    for _ in range(repeats):                            # interleaved: same conditions
        t_bare.append(replay(bare, actions) / n)
        t_wrapped.append(replay(wrapped, actions) / n)
    t0 = time.perf_counter()
    wrapped.close()   # flushes the last episode, sends the blueprint, writes the footer
    t_close = time.perf_counter() - t0
    b, w = statistics.median(t_bare), statistics.median(t_wrapped)
    print(f"RerunRecorder on {scenario} ({n} steps per episode, flush every {flush_every}, "
          f"{repeats + 1} episodes recorded)")
    print(f"  bare env step            {b * 1e6:8.2f} us")
    print(f"  wrapped env step         {w * 1e6:8.2f} us")
    print(f"  added per step           {(w - b) * 1e6:8.2f} us   (goal < 20 us)")
    print(f"  close (once per file)    {t_close * 1e3:8.2f} ms")


def bench_record(scenarios: list[str], repeats: int, folder: Path) -> None:
    sims, writes = [], []
    for i in range(repeats + 1):   # the first round warms up (imports, model builds)
        t0 = time.perf_counter()
        runs = {}
        for scenario in scenarios:
            env = gym.make("sidestick_env:Sidestick-v0", scenario=scenario)
            for p in PREDICTORS:
                runs[(scenario, "lqr" if p == "exact" else f"lqr_{p}")] = run_episode(
                    env, controllers.LQR(predictor=p), seed=0)
        t1 = time.perf_counter()
        record(folder / "runs.rrd", runs)
        t2 = time.perf_counter()
        if i:
            sims.append(t1 - t0)
            writes.append(t2 - t1)
    sim, write = statistics.median(sims), statistics.median(writes)
    share = statistics.median(w / s for w, s in zip(writes, sims))   # per round: same load
    size = (folder / "runs.rrd").stat().st_size
    print(f"record() of {len(runs)} runs ({' x '.join([str(len(scenarios)), '3 LQR'])}, "
          f"{sum(len(t) for t in runs.values())} samples, file {size / 1e6:.2f} MB)")
    print(f"  simulate (make + run)    {sim * 1e3:8.1f} ms")
    print(f"  write the recording      {write * 1e3:8.1f} ms "
          f"({write / len(runs) * 1e3:.1f} ms per run, all included)")
    print(f"  share of the run time    {100 * share:8.1f} %   (goal < 20 %; median of the "
          f"{len(sims)} rounds' shares)")


def bench_import(repeats: int) -> None:
    code = ("import time, sidestick_env; t = time.perf_counter(); import rerun; "
            "print(time.perf_counter() - t)")
    times = [float(subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                                  check=True).stdout) for _ in range(repeats)]
    print(f"import rerun (once per process, after sidestick_env) "
          f"{statistics.median(times) * 1e3:.0f} ms")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--scenario", default="nominal_step", help="for the wrapper")
    ap.add_argument("--scenarios", nargs="+", default=["nominal_step", "disturbed"])
    ap.add_argument("--flush-every", type=int, default=1000)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        bench_wrapper(args.scenario, args.repeats, args.flush_every, Path(folder))
        bench_record(args.scenarios, args.repeats, Path(folder))
    bench_import(3)


if __name__ == "__main__":
    main()
