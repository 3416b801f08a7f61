"""Benchmark: Sidestick-v0 against its own physics floor and against a peer, in one run.

Every figure is printed with its ratio to the physics floor (the two ``mj_step`` of one 1 ms
period on the same model, measured in the same run) and to its peer measured in the same run:

* ``env.step`` through ``gymnasium.make`` (LQR's actions replayed on ``nominal_step``) against
  gymnasium's ``InvertedPendulum-v5`` step (needs ``gymnasium[mujoco]``);
* a whole ``nominal_step`` episode with LQR through ``run_episode``, reset included, against
  real time (goal: >= 100 x, i.e. within 1.8 x the floor of its 1000 periods);
* ``env.reset`` on an unchanged plant (goal < 0.5 ms) and on ``random`` (a new plant);
* a haptic step (``force_pulse``) against a one-axis and a two-axis position-control step;
* the native vector env at N = 64 (``make_vec(..., vectorization_mode="vector_entry_point")``)
  against gymnasium's ``SyncVectorEnv`` of 64 ``Sidestick-v0`` (goal: >= 5 x its throughput).

Times are medians over repeated blocks of this process's CPU time (``time.process_time``:
steadier than the wall clock when other work shares the machine), except the vector envs'
(wall and CPU: MuJoCo's pool may use more than this thread).

    python scripts/bench_env.py [--repeats 9] [--num-envs 64]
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
    """Median over ``repeats`` blocks of the mean cost of one call, in seconds (CPU)."""
    times = []
    for _ in range(repeats):
        setup()
        t0 = time.process_time()
        fn(calls)
        times.append((time.process_time() - t0) / calls)
    return statistics.median(times)


def line(what: str, seconds: float, floor: float, peer: float | None = None,
         peer_name: str = "", unit: float = 1e6, suffix: str = "us") -> None:
    text = f"  {what:46s} {seconds * unit:10.2f} {suffix}  {seconds / floor:6.2f} x floor"
    if peer is not None:
        text += f"  {seconds / peer:6.3f} x {peer_name}"
    print(text)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=9)
    ap.add_argument("--num-envs", type=int, default=64)
    ap.add_argument("--vector-steps", type=int, default=300)
    args = ap.parse_args()
    reps = args.repeats

    env = gym.make("sidestick_env:Sidestick-v0", scenario="nominal_step")
    base = env.unwrapped
    traj = run_episode(env, controllers.LQR(), seed=0)
    actions = [np.array(u) for u in traj["demand"]]
    n = len(actions)
    plant = base.plant
    m, d, nsub = plant.model, plant.data, plant.n_sub

    def raw(_calls):
        for _ in range(n):
            mujoco.mj_step(m, d, nsub)

    floor = median_per_call(raw, n, reps, lambda: env.reset(seed=0))   # one period's physics

    def sidestick(_calls):
        for a in actions:
            env.step(a)

    t_step = median_per_call(sidestick, n, reps, lambda: env.reset(seed=0))
    t_peer = None
    try:
        peer = gym.make("InvertedPendulum-v5")
    except Exception as exc:  # gymnasium[mujoco] not installed
        peer = None
        print(f"InvertedPendulum-v5 unavailable ({exc}); pip install 'gymnasium[mujoco]'")
    if peer is not None:
        zero = np.zeros(peer.action_space.shape, dtype=peer.action_space.dtype)

        def pendulum(calls):
            for _ in range(calls):
                _, _, term, trunc, _ = peer.step(zero)
                if term or trunc:
                    peer.reset()

        t_peer = median_per_call(pendulum, 1000, reps, lambda: peer.reset(seed=0))

    policy = controllers.LQR()
    t_episode = median_per_call(lambda c: [run_episode(env, policy, seed=0) for _ in range(c)],
                                1, max(3, reps))
    t_reset = median_per_call(lambda c: [env.reset(seed=0) for _ in range(c)], 200, reps)
    rnd = gym.make("sidestick_env:Sidestick-v0", scenario="random")
    rnd.reset(seed=0)
    t_reset_random = median_per_call(lambda c: [rnd.reset(seed=k) for k in range(c)], 20, reps)

    def replay(scenario, acts):
        e = gym.make("sidestick_env:Sidestick-v0", scenario=scenario).unwrapped

        def steps(_calls):
            for a in acts:
                e.step(a)

        return median_per_call(steps, len(acts), reps, lambda: e.reset(seed=0))

    two = run_episode(gym.make("sidestick_env:Sidestick-v0", scenario="two_axis"),
                      controllers.LQR(), seed=0)
    t_pos1 = replay("nominal_step", actions)
    t_pos2 = replay("two_axis", [np.array(u) for u in two["demand"]])
    t_haptic = replay("force_pulse", [np.zeros(1)] * 1999)

    N, steps = args.num_envs, args.vector_steps
    act = np.full((N, 1), 0.3)

    def vector_cost(mode: str, **kw) -> tuple[float, float]:
        v = gym.make_vec("sidestick_env:Sidestick-v0", num_envs=N, vectorization_mode=mode,
                         scenario="nominal_step", **kw)
        v.reset(seed=0)
        walls, cpus = [], []
        for _ in range(max(3, reps // 3)):
            w0, c0 = time.perf_counter(), time.process_time()
            for _ in range(steps):
                v.step(act)
            walls.append((time.perf_counter() - w0) / steps / N)
            cpus.append((time.process_time() - c0) / steps / N)
        v.close()
        return statistics.median(walls), statistics.median(cpus)

    sync_wall, sync_cpu = vector_cost("sync")
    native = {nt: vector_cost("vector_entry_point", nthread=nt) for nt in (0, 2)}

    sim_time = n * base.timing.control_period
    print(f"nominal_step: T_s {base.timing.control_period * 1e3:g} ms, physics dt "
          f"{base.timing.physics_dt * 1e3:g} ms; floor = {nsub} mj_step per period "
          f"= {floor * 1e6:.2f} us (CPU, this run)")
    line("Sidestick-v0 env.step (gymnasium.make)", t_step, floor, t_peer, "InvertedPendulum-v5")
    if t_peer is not None:
        line("InvertedPendulum-v5 env.step (peer)", t_peer, floor)
    line("haptic step (force_pulse)", t_haptic, floor, t_pos2, "two-axis LQR step")
    line("one-axis LQR step (nominal_step replay)", t_pos1, floor, t_pos2, "two-axis LQR step")
    line("env.reset, unchanged plant (nominal_step)", t_reset, floor)
    line("env.reset, new plant (random)", t_reset_random, floor)
    print(f"  run_episode nominal_step + lqr, reset included: {t_episode * 1e3:.2f} ms for "
          f"{sim_time:g} s = {sim_time / t_episode:.0f} x real time; "
          f"{t_episode / (n * floor):.2f} x the floor of its {n} periods (goals >= 100 x, "
          f"<= 1.8 x)")
    print(f"vector envs, {N} sub-envs, per sub-env step (wall / CPU):")
    print(f"  SyncVectorEnv (peer)                           {sync_wall * 1e6:8.2f} / "
          f"{sync_cpu * 1e6:8.2f} us  {sync_cpu / floor:6.2f} x floor")
    for nt, (wall, cpu) in native.items():
        print(f"  SidestickVectorEnv, MuJoCo pool of {nt} thread(s)  {wall * 1e6:8.2f} / "
              f"{cpu * 1e6:8.2f} us  {cpu / floor:6.2f} x floor  throughput "
              f"{sync_wall / wall:5.2f} x SyncVectorEnv (wall; goal >= 5)")


if __name__ == "__main__":
    main()
