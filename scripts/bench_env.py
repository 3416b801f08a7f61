"""Benchmark: the cost of one Sidestick-v0 step against its own physics and a gymnasium peer.

Measured in one run, each as the median over repeated blocks of this process's CPU time
(``time.process_time``: steadier than the wall clock when other work shares the machine):

* ``Sidestick-v0`` ``env.step`` through ``gymnasium.make`` (1 kHz control, PMSM actuators,
  delay), replaying the LQR's actions on ``nominal_step`` so the stick moves as in use;
* the raw ``mj_step`` calls one such step contains, on the same model;
* gymnasium's ``InvertedPendulum-v5`` ``env.step`` (the peer; needs ``gymnasium[mujoco]``);
* a whole ``nominal_step`` episode with LQR through ``run_episode``, against real time;
* a haptic step (``force_pulse``: a pilot's hand at the grip every physics step, the local loop
  rendering the feel on both axes) against a position-control step (one axis and two axes
  driven by LQR's recorded actions).

Goals (issue 2): Sidestick step <= 0.5 x InvertedPendulum step; episode >= 100 x real time;
(issue 11) haptic step <= 1.2 x position-control step.

    python scripts/bench_env.py [--repeats 15]
"""

from __future__ import annotations

import argparse
import statistics
import time

import gymnasium as gym
import mujoco
import numpy as np

import controllers
import sidestick_env
from sidestick_env import run_episode


def median_per_call(fn, calls: int, repeats: int, setup=lambda: None) -> float:
    """Median over ``repeats`` blocks of the mean cost of one call, in seconds."""
    times = []
    for _ in range(repeats):
        setup()
        t0 = time.process_time()
        fn(calls)
        times.append((time.process_time() - t0) / calls)
    return statistics.median(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=15)
    ap.add_argument("--scenario", default="nominal_step")
    args = ap.parse_args()

    env = gym.make("sidestick_env:Sidestick-v0", scenario=args.scenario)
    base = env.unwrapped
    traj = run_episode(env, controllers.LQR(), seed=0)
    actions = [np.array(u) for u in traj["demand"]]
    n = len(actions)

    def sidestick(_calls):
        for a in actions:
            env.step(a)

    t_side = median_per_call(sidestick, n, args.repeats, lambda: env.reset(seed=0))

    plant = base.plant
    m, d, nsub = plant.model, plant.data, plant.n_sub

    def raw(_calls):
        for _ in range(n):
            mujoco.mj_step(m, d, nsub)

    t_raw = median_per_call(raw, n, args.repeats, lambda: env.reset(seed=0))

    try:
        peer = gym.make("InvertedPendulum-v5")
    except Exception as exc:  # gymnasium[mujoco] not installed
        peer = None
        print(f"InvertedPendulum-v5 unavailable ({exc}); pip install 'gymnasium[mujoco]'")
    t_peer = float("nan")
    if peer is not None:
        zero = np.zeros(peer.action_space.shape, dtype=peer.action_space.dtype)

        def pendulum(calls):
            for _ in range(calls):
                _, _, term, trunc, _ = peer.step(zero)
                if term or trunc:
                    peer.reset()

        t_peer = median_per_call(pendulum, 1000, args.repeats, lambda: peer.reset(seed=0))

    policy = controllers.LQR()
    episodes = []
    for _ in range(max(3, args.repeats // 3)):
        t0 = time.process_time()
        run_episode(env, policy, seed=0)
        episodes.append(time.process_time() - t0)
    t_episode = statistics.median(episodes)
    sim_time = n * base.timing.control_period

    def replay(scenario, actions):
        e = gym.make("sidestick_env:Sidestick-v0", scenario=scenario).unwrapped

        def steps(_calls):
            for a in actions:
                e.step(a)

        return median_per_call(steps, len(actions), args.repeats, lambda: e.reset(seed=0))

    two = run_episode(gym.make("sidestick_env:Sidestick-v0", scenario="two_axis"),
                      controllers.LQR(), seed=0)
    t_pos1 = replay("nominal_step", actions)
    t_pos2 = replay("two_axis", [np.array(u) for u in two["demand"]])
    t_haptic = replay("force_pulse", [np.zeros(1)] * 1999)

    us = 1e6
    print(f"scenario {args.scenario}: T_s {base.timing.control_period * 1e3:g} ms, "
          f"physics dt {base.timing.physics_dt * 1e3:g} ms ({nsub} mj_step per env step), "
          f"t_d {base.timing.delay * 1e3:g} ms")
    print(f"  Sidestick-v0 env.step (gymnasium.make) {t_side * us:8.2f} us")
    print(f"  raw mj_step x{nsub} on the same model     {t_raw * us:8.2f} us "
          f"({t_raw / t_side:.2f} of the step)")
    print(f"  InvertedPendulum-v5 env.step (peer)     {t_peer * us:8.2f} us")
    print(f"  ratio Sidestick / InvertedPendulum      {t_side / t_peer:8.3f}   (goal <= 0.5)")
    print(f"  haptic step (force_pulse)               {t_haptic * us:8.2f} us: "
          f"{t_haptic / t_pos1:.2f} x a one-axis LQR step ({t_pos1 * us:.2f} us), "
          f"{t_haptic / t_pos2:.2f} x a two-axis one ({t_pos2 * us:.2f} us)   (goal <= 1.2)")
    print(f"  nominal_step episode with LQR           {t_episode * 1e3:8.2f} ms for "
          f"{sim_time:g} s simulated: {sim_time / t_episode:.0f} x real time (goal >= 100)")


if __name__ == "__main__":
    main()
