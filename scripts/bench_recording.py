"""Benchmark: what rerun recording adds, measured against the bare simulation in the same run.

* ``RerunRecorder`` per step: a ``Sidestick-v0`` episode replaying LQR's actions, bare and
  wrapped (to a file, flushes at ``flush_every`` and at reset included), median over blocks;
  the added cost per step (goal < 20 us). Closing the file is reported apart (once per file).
* A multi-run set (default 2 scenarios x 3 LQR predictors): simulating it (``gym.make`` +
  ``run_episode`` per run) against writing its recording, in the same round (goal < 20 % of
  the simulation time; the median of the rounds' shares, since this machine's speed drifts
  between rounds), two ways: ``record`` once all runs are done, and ``RunRecording.add`` as
  each run finishes (rerun then encodes in the background while the next run simulates; what
  that adds is the round's time less the plain simulation's).
  The real ``sidestick compare`` also computes metrics and tables: there the share is smaller.
* Importing rerun-sdk, once per process (in a fresh interpreter, after ``sidestick_env``):
  a command that writes a recording pays it on top.
* With ``--compare``: the whole default ``sidestick compare`` command, in fresh processes,
  without and with ``--rrd`` (alternating, median of the repeats): what ``--rrd`` adds to its
  run time (goal < 20 %).

    python scripts/bench_recording.py [--repeats 7] [--scenarios nominal_step disturbed] [--compare]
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
from sidestick_env.experiments.recording import RunRecording, record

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
    def simulate_all(rrd: RunRecording | None = None) -> dict:
        runs = {}
        for scenario in scenarios:
            env = gym.make("sidestick_env:Sidestick-v0", scenario=scenario)
            for p in PREDICTORS:
                key = (scenario, "lqr" if p == "exact" else f"lqr_{p}")
                runs[key] = run_episode(env, controllers.LQR(predictor=p), seed=0)
                if rrd is not None:
                    rrd.add(*key, runs[key])
        return runs

    sims, after, streamed = [], [], []
    for i in range(repeats + 1):   # the first round warms up (imports, model builds)
        t0 = time.perf_counter()
        runs = simulate_all()
        t1 = time.perf_counter()
        record(folder / "runs.rrd", runs)
        t2 = time.perf_counter()
        with RunRecording(folder / "streamed.rrd") as rrd:
            simulate_all(rrd)
        t3 = time.perf_counter()
        if i:
            sims.append(t1 - t0)
            after.append(t2 - t1)
            streamed.append(t3 - t2 - (t1 - t0))   # what streaming added to the simulation
    size = (folder / "runs.rrd").stat().st_size
    sim = statistics.median(sims)
    print(f"Recording {len(runs)} runs ({len(scenarios)} scenarios x 3 LQR predictors, "
          f"{sum(len(t) for t in runs.values())} samples, file {size / 1e6:.2f} MB); "
          f"simulating them (make + run) {sim * 1e3:.1f} ms")
    for label, added in (("record() once the runs are done", after),
                         ("RunRecording.add() as each run finishes", streamed)):
        share = statistics.median(a / s for a, s in zip(added, sims))   # per round: same load
        print(f"  {label:42s} adds {statistics.median(added) * 1e3:6.1f} ms = "
              f"{100 * share:5.1f} % of the run time (goal < 20 %)")


def bench_import(repeats: int) -> None:
    code = ("import time, sidestick_env; t = time.perf_counter(); import rerun; "
            "print(time.perf_counter() - t)")
    times = [float(subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                                  check=True).stdout) for _ in range(repeats)]
    print(f"import rerun (once per process, after sidestick_env) "
          f"{statistics.median(times) * 1e3:.0f} ms")


def bench_compare(repeats: int, folder: Path) -> None:
    exe = Path(sys.executable).with_name("sidestick")
    base = [str(exe), "compare", "--out", str(folder / "cmp")]
    plain, recorded = [], []
    for _ in range(repeats):
        for times, extra in ((plain, []), (recorded, ["--rrd", str(folder / "cmp.rrd")])):
            t0 = time.perf_counter()
            subprocess.run(base + extra, check=True, capture_output=True)
            times.append(time.perf_counter() - t0)
    a, b = statistics.median(plain), statistics.median(recorded)
    print(f"sidestick compare (defaults), whole command in a fresh process, median of {repeats}:")
    print(f"  without --rrd {a:6.2f} s, with --rrd {b:6.2f} s: adds {b - a:5.2f} s = "
          f"{100 * (b - a) / a:.1f} % (goal < 20 %)")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--scenario", default="nominal_step", help="for the wrapper")
    ap.add_argument("--scenarios", nargs="+", default=["nominal_step", "disturbed"])
    ap.add_argument("--flush-every", type=int, default=1000)
    ap.add_argument("--compare", action="store_true",
                    help="also time the whole sidestick compare command with and without --rrd")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        bench_wrapper(args.scenario, args.repeats, args.flush_every, Path(folder))
        bench_record(args.scenarios, args.repeats, Path(folder))
        if args.compare:
            bench_compare(max(3, args.repeats // 2), Path(folder))
    bench_import(3)


if __name__ == "__main__":
    main()
