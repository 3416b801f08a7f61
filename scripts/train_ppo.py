"""Train PPO (stable-baselines3, the ``[rl]`` extra) on the learning task ``SidestickStep-v0``
and evaluate it beside LQR on ``nominal_step``.

The task (``sidestick_env.env.STEP_TASK``): nominal_step, normalised spaces, the pending
torques observed, 10 ms steps (``frame_skip`` 10), the stop penalised, a little effort and
input rate penalised. PPO sees the observations and rewards standardised by ``VecNormalize`` (its
running observation statistics go into the policy file). Every ``--eval-every`` seconds the deterministic policy is exported to
numpy and run at 1 kHz on ``nominal_step`` (``controllers.LearnedPolicy``, as ``sidestick
compare`` runs it); the best is kept: one that settles before one that does not, then the lowest RMS (the task is
that one deterministic episode, so the policy is selected on it: say so when you quote it). Writes into ``--out``:
``policy.npz`` (the kept policy, numpy), ``ppo.zip`` (SB3's last model) and ``metrics.json``
(the training record, PPO's and LQR's metrics, whether PPO settles).

    python scripts/train_ppo.py [--minutes 13] [--seed 0] [--out results/ppo]

Then: ``sidestick compare --scenarios nominal_step --controllers lqr ppo=results/ppo/policy.npz``.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

SETTLE = 0.05   # settled: the final error within 5 % of the step, and not on a stop


def layers_of(model) -> list[tuple[np.ndarray, np.ndarray]]:
    """The deterministic actor of an SB3 MlpPolicy as numpy layers (W, b)."""
    import torch

    linear = [m for m in model.policy.mlp_extractor.policy_net if isinstance(m, torch.nn.Linear)]
    linear.append(model.policy.action_net)
    return [(m.weight.detach().cpu().numpy().copy(), m.bias.detach().cpu().numpy().copy())
            for m in linear]


def evaluate(policy, scenario: str = "nominal_step") -> dict:
    """Metrics of ``policy`` on ``scenario`` at 1 kHz, and whether it settles."""
    import gymnasium as gym

    from sidestick_env import run_episode
    from sidestick_env.experiments import metrics

    traj = run_episode(gym.make("sidestick_env:Sidestick-v0", scenario=scenario), policy, seed=0)
    m = metrics.compute(traj)
    step = traj.scenario.references["pitch"].scale
    final = float(traj["reference"][-1, 0] - traj["angle"][-1, 0])
    at_stop = bool(traj["at_stop"][-1, 0])
    m |= {"final_error_rad": final, "final_error_percent": 100 * abs(final) / step,
          "final_at_stop": at_stop, "periods_at_stop": int(np.sum(traj["at_stop"][:, 0])),
          "settles": abs(final) <= SETTLE * step and not at_stop}
    return m


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--minutes", type=float, default=13.0, help="wall-clock budget of training")
    ap.add_argument("--steps", type=int, default=5_000_000, help="env steps at most")
    ap.add_argument("--envs", type=int, default=4, help="envs in the (single-process) vector env")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--eval-every", type=float, default=45.0, help="seconds between evaluations")
    ap.add_argument("--out", default=str(ROOT / "results" / "ppo"))
    args = ap.parse_args(argv)
    try:
        import torch
        from stable_baselines3 import PPO
        from stable_baselines3.common.callbacks import BaseCallback
        from stable_baselines3.common.monitor import Monitor
        from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize
    except ImportError:
        print("train_ppo.py needs stable-baselines3: pip install 'sidestick_env[rl]'",
              file=sys.stderr)
        return 2
    from tqdm import tqdm

    import controllers
    from controllers import learned
    from sidestick_env.base import files
    from sidestick_env.base.task import discount_for
    from sidestick_env.env import STEP_TASK, SidestickEnv

    torch.set_num_threads(1)
    out = files.check_folder(args.out, "--out")
    probe = SidestickEnv(**STEP_TASK)
    model_1 = probe.nominal_model()
    gamma = discount_for(0.5, probe.timing.control_period, probe.task.frame_skip)
    meta = {"scales": probe.scales.to_dict(), "frame_skip": probe.task.frame_skip,
            "activation": "tanh", "dt": model_1.dt, "delay": model_1.delay,
            "torque_limit": model_1.torque_limit, "task": STEP_TASK}
    venv = VecNormalize(DummyVecEnv([lambda: Monitor(SidestickEnv(**STEP_TASK))
                                     for _ in range(args.envs)]),
                        norm_obs=True, norm_reward=True, gamma=gamma)
    venv.seed(args.seed)
    hyper = {"gamma": gamma, "n_steps": 512, "batch_size": 256, "n_epochs": 10,
             "learning_rate": 3e-4, "gae_lambda": 0.95, "clip_range": 0.2, "ent_coef": 0.0,
             "policy_kwargs": {"net_arch": [64, 64], "activation_fn": torch.nn.Tanh,
                               "log_std_init": -1.0}}
    model = PPO("MlpPolicy", venv, seed=args.seed, device="cpu", verbose=0, **hyper)
    budget = 60 * args.minutes
    t0 = time.perf_counter()
    best = {"rms": math.inf}
    history = []

    def checkpoint(steps: int) -> None:
        layers = layers_of(model)
        stats = {"obs_mean": venv.obs_rms.mean.tolist(), "obs_var": venv.obs_rms.var.tolist(),
                 "obs_clip": venv.clip_obs}
        path = out / "candidate.npz"
        learned.save(path, layers, meta | stats)
        m = evaluate(learned.LearnedPolicy(path, name="ppo"))
        row = {"steps": steps, "wall_s": round(time.perf_counter() - t0, 1), "rms": m["rms"],
               "settles": m["settles"], "final_error_percent": m["final_error_percent"]}
        history.append(row)
        bar.write(f"  {row}")
        if (m["settles"], -m["rms"]) > (best.get("settles", False), -best["rms"]):
            best.update(m, steps=steps, layers=layers, stats=stats)
        path.unlink()

    class Budget(BaseCallback):
        def __init__(self):
            super().__init__()
            self.last = 0.0

        def _on_step(self) -> bool:
            wall = time.perf_counter() - t0
            if int(wall) > bar.n:
                bar.update(min(int(wall), int(budget)) - bar.n)
            if wall - self.last >= args.eval_every:
                self.last = wall
                checkpoint(self.num_timesteps)
            return wall < budget

    with tqdm(total=int(budget), unit="s", desc="PPO on SidestickStep-v0") as bar:
        model.learn(total_timesteps=args.steps, callback=Budget())
        checkpoint(model.num_timesteps)
    wall = time.perf_counter() - t0
    model.save(out / "ppo.zip")
    layers, stats = best.pop("layers"), best.pop("stats")
    steps_kept = best.pop("steps")
    training = {"algorithm": "PPO (stable-baselines3)", "env": "SidestickStep-v0",
                "env_steps": int(model.num_timesteps), "kept_at_steps": steps_kept,
                "wall_s": wall, "seed": args.seed, "n_envs": args.envs,
                "hyperparameters": {k: v for k, v in hyper.items() if k != "policy_kwargs"}
                | {"net_arch": [64, 64], "activation": "tanh", "log_std_init": -1.0},
                "command": "python scripts/train_ppo.py " + " ".join(argv or sys.argv[1:])}
    policy_path = learned.save(out / "policy.npz", layers, meta | stats | {"training": training})
    ppo = evaluate(learned.LearnedPolicy(policy_path, name="ppo"))
    lqr = evaluate(controllers.make("lqr"))
    ratio = ppo["rms"] / lqr["rms"]
    payload = {"training": training, "history": history, "ppo": ppo, "lqr": lqr,
               "rms_ratio_ppo_over_lqr": ratio, "within_1_25_of_lqr": ratio <= 1.25,
               "settle_rule": f"final |r - theta| <= {100 * SETTLE:g} % of the step, not at a stop"}
    files.write(out / "metrics.json", payload, indent=1)
    print(f"PPO: RMS {ppo['rms']:.2f} % (LQR {lqr['rms']:.2f} %, ratio {ratio:.2f}; dead-time "
          f"bound {lqr['rms_bound']:.2f} %), final error {ppo['final_error_percent']:.2f} % of "
          f"the step, settles: {ppo['settles']}; {training['env_steps']} env steps in "
          f"{wall:.0f} s\nwrote {policy_path}, {out / 'ppo.zip'}, {out / 'metrics.json'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
