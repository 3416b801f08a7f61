"""Benchmark: a Monte Carlo sweep of ``random`` 1 s episodes with LQR, against its physics floor
and against episodes run one by one, in one run.

* floor: the physics of the sweep alone, two ``mj_step`` per period on one model, times the
  periods of all episodes (CPU, measured here);
* peer: ``run_episode`` + ``metrics.compute`` one episode after another (the scalar engine;
  ``--peer`` episodes, scaled to the sweep);
* the sweep (``sidestick sweep``'s engine) serial, batches of ``--batch``, MuJoCo in this
  thread and on a pool of the machine's cores (the default), and on a Dask ``LocalCluster``
  of ``--workers`` processes (wall, the cluster's start included).

Goal (issue 15): 1000 episodes in <= 10 s wall on this 2-core machine.

    python scripts/bench_sweep.py [--episodes 1000] [--batch 250] [--workers 2] [--peer 50]
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import mujoco

import controllers
import sidestick_env
from sidestick_env import run_episode
from sidestick_env.experiments import metrics, sweep


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--episodes", type=int, default=1000)
    ap.add_argument("--batch", type=int, default=250)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--peer", type=int, default=50)
    ap.add_argument("--controller", default="lqr")
    args = ap.parse_args()
    n, name = args.episodes, args.controller

    env = gym.make("sidestick_env:Sidestick-v0", scenario="random")
    env.reset(seed=0)
    plant = env.unwrapped.plant
    periods = env.unwrapped.sim.n_steps
    c0 = time.process_time()
    for _ in range(periods * 20):
        mujoco.mj_step(plant.model, plant.data, plant.n_sub)
    floor = (time.process_time() - c0) / 20 * n   # the sweep's physics, CPU s

    policy = controllers.make(name)
    run_episode(env, policy, seed=0)   # designs cached, imports done
    w0, c0 = time.perf_counter(), time.process_time()
    for seed in range(args.peer):
        metrics.compute(run_episode(env, policy, seed=seed))
    peer_wall = (time.perf_counter() - w0) / args.peer * n
    peer_cpu = (time.process_time() - c0) / args.peer * n

    sweep.run_batch("random", name, [0])   # warm
    w0, c0 = time.perf_counter(), time.process_time()
    serial = sweep.sweep("random", [name], n, batch=args.batch, progress=False, threads=0)
    serial_wall, serial_cpu = time.perf_counter() - w0, time.process_time() - c0
    w0 = time.perf_counter()
    pooled = sweep.sweep("random", [name], n, batch=args.batch, progress=False)
    pooled_wall = time.perf_counter() - w0
    w0 = time.perf_counter()
    dask = sweep.sweep("random", [name], n, batch=args.batch, workers=args.workers,
                       progress=False)
    dask_wall = time.perf_counter() - w0
    same = serial["controllers"] == dask["controllers"] == pooled["controllers"]

    print(f"{n} 'random' {periods / 1000:g} s episodes with {name}:")
    print(f"  physics floor (2 mj_step per period, CPU)      {floor:7.2f} s")
    print(f"  peer: run_episode one by one (scaled from {args.peer})   {peer_wall:7.2f} s wall, "
          f"{peer_cpu:7.2f} s CPU  {peer_cpu / floor:5.2f} x floor")
    print(f"  sweep, serial, batches of {args.batch}                {serial_wall:7.2f} s wall, "
          f"{serial_cpu:7.2f} s CPU  {serial_cpu / floor:5.2f} x floor  "
          f"{serial_wall / peer_wall:5.3f} x peer (wall)")
    print(f"  sweep, serial, MuJoCo pool of the cores          {pooled_wall:7.2f} s wall"
          f"{'':21s}{pooled_wall / peer_wall:5.3f} x peer (wall)  {pooled_wall / serial_wall:5.2f}"
          f" x serial")
    print(f"  sweep, Dask LocalCluster x{args.workers} (start included)  {dask_wall:7.2f} s wall"
          f"{'':21s}{dask_wall / peer_wall:5.3f} x peer (wall)  {dask_wall / serial_wall:5.2f}"
          f" x serial; identical results: {same}")
    print("  goal: <= 10 s wall for 1000 episodes")


if __name__ == "__main__":
    main()
