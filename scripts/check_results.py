"""A second, independent computation of the comparison's headline figures (issue 9).

Reads a ``metrics.json`` written by ``sidestick compare`` and recomputes, without MuJoCo, the
simulator or ``experiments/bounds.py``:

* the plant as python-control's ZOH discretisation of ``1 / (J s^2 + B s)`` (J, B from the
  file's assumptions table and the scenario's inertia scale), the delay as a shift register;
* LQR with the exact predictor: K from python-control's ``dlqr`` with the weights the file
  records, the prediction written out here (G^d x + sum G^{j-1} H u(k-j));
* the adaptive SMC runs (the controller objects themselves, on this linear plant with the
  scenario's load): recovery time and error 1 s after the load;
* the dead-time bound in closed form sqrt(t_d / T), and the torque-limited bound by projected
  gradient (FISTA) on the bounded least squares built from python-control's impulse response.

Each figure is printed beside the file's with their relative difference and whether it is
within the stated tolerance (the linear plant omits the current loop, the torque ripple and the
physics step, so the RMS and recovery figures agree to a few per cent, not exactly).

    python scripts/check_results.py results/metrics.json
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import control
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import controllers  # noqa: E402

TOL = {"rms": 0.05, "bound": 0.005, "recovery": 0.10, "dead_time": 0.001}


def assumption(data: dict, name: str) -> float:
    return float(next(r["value"] for r in data["assumptions"] if r["name"] == name))


def plant(J: float, B: float, dt: float):
    sys_d = control.c2d(control.ss([[0, 1], [0, -B / J]], [[0], [1 / J]], [[1, 0]], [[0]]),
                        dt, "zoh")
    return np.asarray(sys_d.A), np.asarray(sys_d.B)[:, 0]


def simulate(G, H, d, n, law, load=None):
    """Closed loop on the linear plant, input delay d, load w(k) on the input side."""
    x, queue, ys, us = np.zeros(2), [0.0] * d, [], []
    for k in range(n):
        ys.append(x[0])
        u = law(k, x)
        us.append(u)
        queue.append(u)
        w = 0.0 if load is None else load(k)
        x = G @ x + H * (queue.pop(0) - w)
    return np.array(ys), np.array(us)


def lqr_exact(G, H, d, K, limit, ref):
    """u = -K (x_hat(k+d) - x_ref), x_hat = G^d x + sum_{j=1}^{d} G^{j-1} H u(k-j)."""
    past: list[float] = [0.0] * d
    powers = [np.linalg.matrix_power(G, j) for j in range(d + 1)]

    def law(k, x):
        xh = powers[d] @ x + sum(powers[j - 1] @ H * past[-j] for j in range(1, d + 1))
        u = float(-(K @ (xh - np.array([ref, 0.0]))))
        u = max(-limit, min(limit, u))
        past.append(u)
        past.pop(0)
        return u
    return law


def policy_law(name, model, ref, limit):
    policy = controllers.make(name)
    policy.reset(model)

    def law(k, x):
        u = float(policy(np.array([x[0], x[1], ref, 0.0]))[0])
        return max(-limit, min(limit, u))
    return law


def settle(t, err, band, start):
    mask = t >= start - 1e-12
    out = np.nonzero(np.abs(err[mask]) > band)[0]
    if out.size == 0:
        return 0.0
    if out[-1] == mask.sum() - 1:
        return None
    return float(t[mask][out[-1] + 1] - start)


def fista_bound(G, H, d, n, h, ref, limit, iters=20000, shift=0):
    """min ||M u - r||^2, |u| <= limit, by accelerated projected gradient; M from
    python-control's impulse response of (G, H) (area-1 discrete impulse: times T_s)."""
    sys_d = control.ss(G, H[:, None], [[1.0, 0.0]], [[0.0]], True)
    _, imp = control.impulse_response(sys_d, T=np.arange(h))
    imp = np.concatenate([np.zeros(d), np.asarray(imp).ravel()])[:h]
    M = np.array([np.concatenate([imp[i::-1], np.zeros(h - i - 1)]) for i in range(h)])
    r = np.where(np.arange(h) >= shift, ref, 0.0)   # the step, or r(t - t_d) with shift d
    step = 1.0 / (2 * np.linalg.norm(M, 2) ** 2)
    u = y = np.zeros(h)
    t = 1.0
    for _ in range(iters):
        u_next = np.clip(y - step * 2 * M.T @ (M @ y - r), -limit, limit)
        t_next = (1 + math.sqrt(1 + 4 * t * t)) / 2
        y = u_next + (t - 1) / t_next * (u_next - u)
        u, t = u_next, t_next
    e = M @ u - r
    return 100 / ref * math.sqrt(float(e @ e) / n)


def main(path: str) -> int:
    data = json.loads(Path(path).read_text())
    m = data["metrics"]
    dt = assumption(data, "timing.control_period")
    td = assumption(data, "timing.delay")
    J0, B = assumption(data, "nominal.pitch.J"), assumption(data, "nominal.pitch.B")
    limit = assumption(data, "torque_limit")
    d = int(round(td / dt))
    rows = []

    def check(what, kind, theirs, ours):
        if theirs is None or ours is None:
            rows.append((what, theirs, ours, None, theirs is None and ours is None))
            return
        rel = abs(ours - theirs) / max(abs(theirs), 1e-12)
        rows.append((what, theirs, ours, rel, rel <= TOL[kind]))

    ref = 0.261
    for scen in ("nominal_step", "disturbed"):
        if scen not in m:
            continue
        sc = data["scenarios"][scen]
        T = sc["duration"]
        n = int(round(T / dt))
        J = J0 * sc["plant"]["inertia_scale"]
        G, H = plant(J, B, dt)
        t = np.arange(n) * dt
        loads = sc.get("loads") or {}
        load = loads.get("pitch")
        w = (lambda k, L=load: L["magnitude"] if k * dt >= L["time"] - 1e-12 else 0.0) \
            if load else None
        check(f"{scen}: dead-time bound %", "dead_time", m[scen]["lqr"]["rms_bound"],
              100 * math.sqrt(td / T))
        check(f"{scen}: torque-limited bound vs step %", "bound",
              m[scen]["lqr"]["torque_limited_bound"],
              fista_bound(G, H, d, n, min(n, 350), ref, limit))
        check(f"{scen}: torque-limited bound vs r(t - t_d) %", "bound",
              m[scen]["lqr"]["torque_limited_bound_delayed"],
              fista_bound(G, H, d, n, min(n, 350), ref, limit, shift=d))
        if "lqr" in m[scen]:
            p = data["controllers"]["lqr"]["params"]
            G0, H0 = plant(J0, B, dt)
            K, _, _ = control.dlqr(G0, H0[:, None], np.diag(p["q"]), np.array([[p["r"]]]))
            y, _ = simulate(G, H, d, n, lqr_exact(G0, H0, d, np.asarray(K)[0], limit, ref), w)
            check(f"{scen}: lqr RMS vs step %", "rms", m[scen]["lqr"]["rms"],
                  100 / ref * math.sqrt(np.mean((ref - y) ** 2)))
        if load:
            from sidestick_env.base.linear import PlantModel

            model = PlantModel(J=J0, B=B, delay=td, dt=dt, torque_limit=limit)
            for name in ("aosmc", "aosmc_pc", "aosmc_bound"):
                if name not in m[scen]:
                    continue
                y, _ = simulate(G, H, d, n, policy_law(name, model, ref, limit), w)
                e = ref - y
                check(f"{scen}: {name} RMS vs step %", "rms", m[scen][name]["rms"],
                      100 / ref * math.sqrt(np.mean(e ** 2)))
                check(f"{scen}: {name} 2 % recovery after the load s", "recovery",
                      m[scen][name]["recovery_time"], settle(t, e, 0.02 * ref, load["time"]))
    width = max(len(r[0]) for r in rows)
    print(f"{'figure':<{width}}  {'compare':>10}  {'independent':>11}  {'rel. diff':>9}  agree")
    for what, theirs, ours, rel, ok in rows:
        f = (lambda v: "never" if v is None else f"{v:.4g}")
        print(f"{what:<{width}}  {f(theirs):>10}  {f(ours):>11}  "
              f"{'-' if rel is None else f'{rel:.2%}':>9}  {'yes' if ok else 'NO'}")
    bad = [r for r in rows if not r[4]]
    print(f"\n{len(rows) - len(bad)} of {len(rows)} figures agree within the tolerances {TOL}")
    return 1 if bad else 0


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit("usage: python scripts/check_results.py results/metrics.json")
    sys.exit(main(sys.argv[1]))
