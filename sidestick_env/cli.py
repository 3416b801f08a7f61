"""The ``sidestick`` command line: the top layer (may import every other layer and controllers)."""

from __future__ import annotations

import argparse
import ast
import json
import sys
from pathlib import Path
from typing import Any, Sequence


def _options(pairs: Sequence[str]) -> dict[str, Any]:
    out = {}
    for pair in pairs:
        key, sep, value = pair.partition("=")
        if not sep or not key:
            raise SystemExit(f"--opt {pair!r}: expected KEY=VALUE")
        try:
            out[key] = ast.literal_eval(value)
        except (ValueError, SyntaxError):
            out[key] = value
    return out


def _check_writable(path: Path, what: str) -> None:
    """Fail before any simulation runs if ``path`` cannot be written."""
    from .base.files import check_writable

    try:
        check_writable(path, what)
    except OSError as exc:
        raise ValueError(str(exc)) from None  # main() prints it and exits with status 2


def cmd_scenarios(args: argparse.Namespace) -> int:
    from sidestick_env.scenarios import SCENARIOS

    from .base.tables import table

    print(table(["scenario", "duration s", "axes", "source", "description"],
                [[s.name, f"{s.duration:g}", ",".join(s.axes), s.source, s.description]
                 for s in SCENARIOS.values()]))
    return 0


def cmd_run(args: argparse.Namespace) -> int:
    import gymnasium as gym

    import controllers

    from .base.tables import assumptions_table
    from .experiments import metrics
    from .experiments.episode import run_episode
    from .scenarios import get_scenario

    scenario = get_scenario(args.scenario)
    options = _options(args.opt)
    if args.predictor:
        options["predictor"] = args.predictor
    policy = controllers.make(args.controller, **options)
    if args.json:
        _check_writable(Path(args.json), "--json")
    if args.rrd:
        _check_writable(Path(args.rrd), "--rrd")
    env = gym.make("sidestick_env:Sidestick-v0", scenario=scenario, delay=args.delay)
    traj = run_episode(env, policy, seed=args.seed)
    results = {axis: metrics.compute(traj, axis) for axis in traj.axes}
    print(f"scenario {scenario.name}: {scenario.description}")
    print(f"controller {args.controller}: {json.dumps(traj.meta['policy_params'])}")
    print()
    print(metrics.metrics_table({f"{args.controller} ({axis})": m
                                 for axis, m in results.items()}))
    print()
    print("Figures that shaped these results (source: paper, design notes, or assumed):")
    print(assumptions_table(traj.meta["assumptions"]))
    if args.json:
        from .base.files import write

        write(args.json, traj.to_dict() | {"metrics": results})
        print(f"\nwrote {args.json}")
    if args.rrd:
        from .experiments.recording import record

        name = f"{args.controller}_{args.predictor}" if args.predictor else args.controller
        record(args.rrd, {(scenario.name, name): traj}, name=f"sidestick run {name}")
        print(f"\nwrote {args.rrd} (open with: rerun {args.rrd})")
    return 0


def cmd_compare(args: argparse.Namespace) -> int:
    from .base.tables import assumptions_table, table
    from .experiments import compare, plots
    from .experiments.metrics import metrics_table

    if args.rrd:
        _check_writable(Path(args.rrd), "--rrd")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    _check_writable(out / "metrics.json", "--out")
    show = compare.progress_printer()
    comp = compare.run(args.scenarios, args.controllers, sweep=args.sweep, seed=args.seed,
                       progress=show)
    found = compare.claims(comp)
    offsets = compare.smith_offset() if args.offset else None
    for s in comp.scenarios:
        print(f"\n== {s}: {comp.runs[(s, comp.controllers[0])].scenario.description}")
        print(metrics_table(comp.metrics[s]))
    print("\n== The paper's claims (§4) against this simulation")
    print(table(["claim", "scenario", "paper", "ours", "verdict"],
                [[c.claim, c.scenario, c.paper, c.ours, c.verdict] for c in found]))
    for c in found:
        if c.reason:
            print(f"  - {c.claim} ({c.scenario}): {c.verdict}: {c.reason}")
    if offsets:
        print("\n== Steady offset under a constant load (constant_load scenario, "
              f"w = {next(iter(offsets.values()))['load']:g} N m)")
        print(table(["controller", "predictor", "demand at rest (N m)",
                     "measured r - theta (rad)", "theory (rad)", "t_d w / B (rad)"],
                    [[n, o["predictor"], o["demand_at_rest"], o["offset_measured"],
                      o["offset_theory"], o["t_d_w_over_B"]] for n, o in offsets.items()]))
    if comp.sweep:
        print(f"\n== Robustness: {args.sweep} seeded random episodes per controller")
        print(table(["controller", "mean RMS %", "worst RMS %", "mean RMS vs r(t-t_d) %",
                     "worst RMS vs r(t-t_d) %"],
                    [[c, v["rms_mean"], v["rms_worst"], v["rms_delayed_mean"],
                      v["rms_delayed_worst"]] for c, v in comp.sweep.items()]))
    first = next(iter(comp.runs.values()))
    print("\nFigures that shaped these results (source: paper, design notes, or assumed):")
    print(assumptions_table(first.meta["assumptions"]))
    written = [compare.save(comp, out, found, offsets)] + plots.write_figures(comp, out)
    if args.rrd:
        from .experiments.recording import record

        record(args.rrd, comp.runs, name="sidestick compare")
        written.append(Path(args.rrd))
    print(f"\n{len(comp.runs)} runs in {comp.elapsed:.2f} s; wrote:")
    for path in written:
        print(f"  {path}")
    return 0


def cmd_feel(args: argparse.Namespace) -> int:
    from .base.tables import assumptions_table, fmt, table
    from .experiments import feel, plots

    if args.rrd:
        _check_writable(Path(args.rrd), "--rrd")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    _check_writable(out / "feel.json", "--out")
    result = feel.run(maps=args.map, progress=lambda text: print(f"  running {text}",
                                                                  file=sys.stderr))
    runs = result.pop("_runs")
    deg = "\N{DEGREE SIGN}"

    def pair(d):
        return f"{fmt(d['measured'])} / {fmt(d['law'])}"

    print("\n== Static feel: the slow sweep against the law (outside the breakout region, "
          "within the travel; acceptance +-10 %)")
    print(table(["sweep", "max error %", f"at {deg}", "p99 %", "within +-10 %",
                 "breakout + (meas / law, N m)", "breakout -", "hysteresis N m"],
                [[k, v["max_error_percent"], v["max_error_at_deg"], v["p99_error_percent"],
                  str(v["within_acceptance"]), pair(v["breakout_N_m"]["positive"]),
                  pair(v["breakout_N_m"]["negative"]), v["hysteresis_N_m"]]
                 for k, v in result["static"].items()]))
    print("\n== Stick-free return after release (measured / linear model of the main gradient "
          "with the loop latency)")
    print(table(["run", "from deg", "frequency Hz", "damping ratio",
                 "first overshoot %", f"swings > {feel.SETTLE_BAND / feel.DEG:g}{deg}",
                 f"limit cycle {deg} p-p", "settled"],
                [[k, v["release_deg"], f"{fmt(v['frequency_Hz'])} / "
                  f"{fmt(v['linear_model']['frequency_Hz'])}",
                  f"{fmt(v['damping_ratio'])} / {fmt(v['linear_model']['damping_ratio'])}",
                  f"{fmt(v['overshoot_percent'])} / {fmt(v['linear_model']['overshoot_percent'])}",
                  f"{v['swings_beyond_band']} / {v['linear_model']['swings_beyond_band']}",
                  v["limit_cycle_deg"], str(v["settled"])]
                 for k, v in result["release"].items() if "linear_model" in v]))
    slow = result["release"]["release (50 ms path)"]
    print(f"  the same law through the 50 ms path (as a policy): reaches "
          f"{slow['max_angle_deg']:.1f}{deg}, still swinging {slow['final_swing_deg']:.1f}{deg} "
          f"peak to peak at the end")
    print("\n== Energy the device generated (G: offline, with the mechanism's damping) and the "
          "local loop's observer E (its own, without it), J")
    print(table(["run", "max G", "max E"], [[k, v["max_generated_energy_J"], v["observer_max_J"]]
                                           for k, v in result["energy"].items()]))
    b = result["backdrive"]
    o = b["override"]
    print(f"\n== Back-drive to {b['command_deg']:g}{deg} (hands-off): max error "
          f"{b['tracking_max_error_deg']:.2f}{deg}, RMS {b['tracking_rms_error_deg']:.2f}{deg}, "
          f"overshoot {b['overshoot_percent']:.0f} %")
    print(f"   override (> {o['threshold_N_m']:g} N m for {o['persistence_s']:g} s): pull from "
          f"{fmt(o['pull_starts_s'])} s, threshold crossed {fmt(o['threshold_crossed_s'])} s, "
          f"detected {fmt(o['detected_s'])} s: latency {fmt(o['latency_from_pull_s'])} s from "
          f"the pull, {fmt(o['latency_from_crossing_s'])} s from the crossing")
    written = []
    if args.map:
        print("\n== Passive boundary: stiffest spring measured passive against the bound "
              "b > K (T/2 + t_loop) (ripple-compensated drive)")
        print(table(["t_loop ms", "b N m s/rad", "pilot", "stiffest passive", "softest not",
                     "theory"],
                    [[r["latency"] * 1e3, r["damping"], "relaxed" if r["pilot"] else "hands-off",
                      fmt(r["stiffest_passive"]), fmt(r["softest_not_passive"]),
                      r["theory_bound"]] for r in result["boundaries"]]))
        written.append(plots.stability_map(result["stability_map"], out / "stability_map.png"))
    first = runs["feel_sweep"]
    print("\nFigures that shaped these results (source: paper, design notes, or assumed):")
    print(assumptions_table(first.meta["assumptions"]))
    from .base.files import write

    result["scenarios"] = {k: t.scenario.to_dict() for k, t in runs.items()}
    result["assumptions"] = first.meta["assumptions"]
    written.insert(0, write(out / "feel.json", result, indent=1))
    written.insert(1, plots.force_feel(runs, out / "fig3_force_feel.png"))
    if args.rrd:
        from .experiments.recording import record

        record(args.rrd, {(k, "local loop"): runs[k] for k in feel.HAPTIC}
               | {("release", "50 ms path"): runs["release (50 ms path)"]},
               name="sidestick feel")
        written.append(Path(args.rrd))
    print(f"\n{len(runs)} haptic runs{' and the stability map' if args.map else ''} in "
          f"{result['elapsed_s']:.1f} s; wrote:")
    for path in written:
        print(f"  {path}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    from .base.params import Timing
    from .magnetics.cli import add_commands

    ap = argparse.ArgumentParser(prog="sidestick", description="Active sidestick simulator")
    sub = ap.add_subparsers(dest="command", required=True)

    sp = sub.add_parser("scenarios", help="list the scenarios")
    sp.set_defaults(func=cmd_scenarios)

    rp = sub.add_parser("run", help="run one episode and print its metrics")
    rp.add_argument("--scenario", default="nominal_step")
    rp.add_argument("--controller", default="lqr")
    rp.add_argument("--predictor", default=None, help="exact, smith or filtered_smith")
    rp.add_argument("--opt", action="append", default=[], metavar="KEY=VALUE",
                    help="controller option, e.g. --opt r=2.0 (repeatable)")
    rp.add_argument("--delay", type=float, default=Timing.delay,
                    help=f"input delay t_d, s (default {Timing.delay:g})")
    rp.add_argument("--seed", type=int, default=0)
    rp.add_argument("--json", default=None, help="write trajectory and metrics here")
    rp.add_argument("--rrd", default=None, help="write a rerun recording (.rrd) here")
    rp.set_defaults(func=cmd_run)

    from .experiments.compare import DEFAULT_CONTROLLERS, DEFAULT_SCENARIOS

    cp = sub.add_parser("compare", help="the paper's controller comparison, claims and figures")
    cp.add_argument("--scenarios", nargs="+", default=list(DEFAULT_SCENARIOS))
    cp.add_argument("--controllers", nargs="+", default=list(DEFAULT_CONTROLLERS))
    cp.add_argument("--out", default="results", help="folder for metrics.json and figures")
    cp.add_argument("--sweep", type=int, default=0, metavar="N",
                    help="also N seeded random episodes per controller")
    cp.add_argument("--no-offset", dest="offset", action="store_false",
                    help="skip the Smith predictor offset study")
    cp.add_argument("--seed", type=int, default=0)
    cp.add_argument("--rrd", default=None, help="also write a rerun recording of every run here")
    cp.set_defaults(func=cmd_compare)

    fp = sub.add_parser("feel", help="the haptics: force feel, release, back-drive, passivity")
    fp.add_argument("--out", default="results", help="folder for feel.json and figures")
    fp.add_argument("--rrd", default=None, help="also write a rerun recording of the runs here")
    fp.add_argument("--no-map", dest="map", action="store_false",
                    help="skip the stability map")
    fp.set_defaults(func=cmd_feel)

    add_commands(sub)
    return ap


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except (ValueError, FileNotFoundError) as exc:
        print(f"sidestick: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
