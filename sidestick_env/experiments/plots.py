"""PNG figures of a comparison: the paper's Fig. 9 (nominal tracking), Fig. 10 (sliding
surfaces) and Fig. 11 (disturbed), plus the torques. Headless (Agg)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..base import files  # noqa: E402
from ..base.units import DEG  # noqa: E402
from .colors import hex_color  # noqa: E402


def _position(ax, comp, scenario: str, title: str) -> None:
    """Angle of the first controlled axis of each run against the realized reference."""
    first = comp.runs[(scenario, comp.controllers[0])]
    sc, axis = first.scenario, first.axes[0]
    t = first.time
    ref = first["reference"][:, 0]
    delayed, _ = sc.references[axis].sample(t - first.meta["delay"])
    ax.plot(t, ref / DEG, "k-", lw=1.0, label="reference r(t)")
    ax.plot(t, delayed / DEG, "k:", lw=1.0, label="r(t - t_d)")
    for c in comp.controllers:
        traj = comp.runs[(scenario, c)]
        ax.plot(traj.time, traj["angle"][:, 0] / DEG, color=hex_color(c), lw=1.4, label=c)
    load = sc.loads.get(axis)
    if load is not None:
        ax.axvline(load.time, color="0.5", ls="--", lw=0.8)
        ax.text(load.time, ax.get_ylim()[0], f" load {load.magnitude:g} N m", color="0.4",
                va="bottom", fontsize=8)
    ax.set_xlabel("time t (s)")
    ax.set_ylabel(f"{axis} angle (deg)")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, ncol=2)


def _torque(ax, comp, scenario: str) -> None:
    for c in comp.controllers:
        traj = comp.runs[(scenario, c)]
        ax.plot(traj.time, traj["delivered_torque"][:, 0], color=hex_color(c), lw=1.0, label=c)
    ax.set_xlabel("time t (s)")
    ax.set_ylabel(f"{comp.runs[(scenario, comp.controllers[0])].axes[0]} delivered torque "
                  f"(N m)")
    ax.grid(alpha=0.3)


def tracking(comp, scenario: str, path: Path, title: str) -> Path:
    fig, (a, b) = plt.subplots(2, 1, figsize=(8, 7), sharex=True,
                               gridspec_kw={"height_ratios": [2, 1]})
    _position(a, comp, scenario, title)
    a.set_xlabel("")
    _torque(b, comp, scenario)
    fig.tight_layout()
    files.save_figure(fig, path, dpi=110)
    plt.close(fig)
    return path


def sliding_surfaces(comp, scenario: str, path: Path) -> Path:
    """sigma(t) of every controller that has a surface, each on its own axis (its units)."""
    names = [c for c in comp.controllers if "sigma" in comp.runs[(scenario, c)].telemetry]
    fig, axes = plt.subplots(len(names) or 1, 1, figsize=(8, 2.2 * max(1, len(names))),
                             sharex=True, squeeze=False)
    for ax, c in zip(axes[:, 0], names):
        traj = comp.runs[(scenario, c)]
        unit = traj.signal("sigma").unit
        ax.plot(traj.time, traj.telemetry["sigma"], color=hex_color(c), lw=1.2)
        ax.axhline(0.0, color="k", lw=0.6)
        ax.set_ylabel(f"sigma ({unit})")
        ax.set_title(f"{c}: sliding surface", fontsize=9)
        ax.grid(alpha=0.3)
    axes[-1, 0].set_xlabel("time t (s)")
    fig.suptitle(f"Sliding surfaces, {scenario} (paper Fig. 10)")
    fig.tight_layout()
    files.save_figure(fig, path, dpi=110)
    plt.close(fig)
    return path


def write_figures(comp, out: Path) -> list[Path]:
    paths = []
    if "nominal_step" in comp.scenarios:
        paths.append(tracking(comp, "nominal_step", out / "fig9_position_nominal.png",
                              "Position tracking, nominal (paper Fig. 9)"))
        paths.append(sliding_surfaces(comp, "nominal_step", out / "fig10_sliding_surface.png"))
    if "disturbed" in comp.scenarios:
        paths.append(tracking(comp, "disturbed", out / "fig11_position_disturbed.png",
                              "Position control, disturbed (paper Fig. 11)"))
    for s in comp.scenarios:
        if s not in ("nominal_step", "disturbed"):
            paths.append(tracking(comp, s, out / f"position_{s}.png", f"Position, {s}"))
    return paths
