"""Speed of the endurance scenario: 300 s of ``endurance_5min`` (``faults.ENDURANCE_CONTROLLER``,
lane monitor, from the hot soak) in the full simulation, against baselines in the same run: the same 300 s without
the monitor, and the quasi-static equivalent (:func:`sidestick_env.experiments.faults.
quasi_static`). Goal: the full 300 s in under a minute on this machine.

    python scripts/bench_endurance.py [--duration 300]
"""

from __future__ import annotations

import argparse
import os
import time

os.environ.setdefault("MUJOCO_GL", "egl")

import gymnasium as gym  # noqa: E402

import controllers  # noqa: E402
import sidestick_env  # noqa: E402,F401
from sidestick_env import run_episode  # noqa: E402
from sidestick_env.base.params import Drive  # noqa: E402
from sidestick_env.experiments import faults  # noqa: E402
from sidestick_env.scenarios import SCENARIOS  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=300.0, help="simulated seconds")
    args = ap.parse_args()
    import dataclasses

    scenario = dataclasses.replace(SCENARIOS["endurance_5min"], duration=args.duration)
    hot = Drive(ambient_temperature=faults.HOT_SOAK)
    times = {}
    for label, monitor in (("full simulation, lane monitor", controllers.LaneMonitor()),
                           ("full simulation, no monitor", None)):
        env = gym.make("sidestick_env:Sidestick-v0", scenario=scenario, drive=hot)
        t0 = time.perf_counter()
        traj = run_episode(env, controllers.make(faults.ENDURANCE_CONTROLLER), seed=0,
                           monitor=monitor)
        times[label] = time.perf_counter() - t0
        print(f"{label:34s} {times[label]:6.1f} s for {args.duration:g} s simulated "
              f"({args.duration / times[label]:.1f}x real time); winding peak "
              f"{traj['temperature'][:, 0].max():.2f} degC")
    t0 = time.perf_counter()
    qs = faults.quasi_static(args.duration, faults.HOT_SOAK)
    times["quasi-static"] = time.perf_counter() - t0
    print(f"{'quasi-static equivalent':34s} {times['quasi-static']:6.3f} s; winding peak "
          f"{qs['winding'].max():.2f} degC")
    full = times["full simulation, lane monitor"]
    print(f"monitor cost: x{full / times['full simulation, no monitor']:.2f}; "
          f"goal (300 s in < 60 s): {'met' if full * 300 / args.duration < 60 else 'NOT met'}")


if __name__ == "__main__":
    main()
