"""PNG figures of the magnetics (matplotlib, headless): the airgap field, Kt over the travel, the
per-phase torque functions and the torque/efficiency trade-off. Angles are plotted in degrees;
everything else in SI units."""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import numpy as np

from ..base import files
from .design import DEG, ActuatorDesign
from .torque_map import TorqueMap


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path: str | Path) -> Path:
    path = Path(path)
    fig.tight_layout()
    files.save_figure(fig, path, dpi=120)
    _pyplot().close(fig)
    return path


def airgap_field(design: ActuatorDesign, path: str | Path, n: int = 721) -> Path:
    """B_r along the airgap at the winding's mean radius, mid-length (z = 0), in the rotor frame:
    inner arc, outer arc and both, closed form (dashed) against 3D magpylib (solid)."""
    from . import closed_form, field3d

    plt = _pyplot()
    edge = design.stator_arc / 2
    psi = np.linspace(-edge, edge, n)
    r = design.winding_radius
    fig, ax = plt.subplots(figsize=(9, 4.5))
    for arcs, colour in (("inner", "tab:blue"), ("outer", "tab:orange"), ("both", "k")):
        ax.plot(psi / DEG, field3d.airgap_field(design, psi, arcs=arcs), color=colour,
                label=f"{arcs}: 3D magpylib")
        ax.plot(psi / DEG, closed_form.field(design, np.full_like(psi, r), psi, arcs),
                color=colour, ls="--", lw=1, label=f"{arcs}: closed form")
    for x in (-design.rotor_arc / 2, design.rotor_arc / 2):
        ax.axvline(x / DEG, color="grey", lw=0.8, ls=":")
    ax.set_xlabel("rotor-frame angle psi (deg); dotted: ends of the rotor arc")
    ax.set_ylabel("radial flux density B_r (T)")
    ax.set_title(f"B_r along the airgap, r = {r * 1e3:.1f} mm, z = 0")
    ax.legend(ncol=3, fontsize=8)
    ax.grid(alpha=0.3)
    return _save(fig, path)


def kt_over_travel(maps: dict[str, TorqueMap], path: str | Path) -> Path:
    """Kt(theta) = T(theta, i_rated) / i_rated over the travel, one line per map."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(8, 4))
    for label, tm in maps.items():
        th = np.linspace(-tm.travel, tm.travel, 601)
        ax.plot(th / DEG, tm.kt(th), label=f"{label}: mean {tm.kt_nominal:.4f} N m/A, "
                                             f"ripple +-{100 * tm.ripple:.2f} %")
    ax.set_xlabel("rotor angle theta (deg)")
    ax.set_ylabel("torque constant Kt at rated current (N m/A)")
    ax.set_title("Kt over the travel (field orientation, i_d = 0)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return _save(fig, path)


def phase_torques(theta: np.ndarray, curves: dict[str, np.ndarray], path: str | Path) -> Path:
    """Per-phase torque functions (N m/A) against the rotor angle; ``curves`` maps a model name
    to an array (len(theta), 3); the first is drawn solid, the others dashed."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(9, 4.5))
    colours = ("tab:red", "tab:green", "tab:blue")
    for n, (label, k) in enumerate(curves.items()):
        for j, c in enumerate(colours):
            ax.plot(theta / DEG, k[:, j], color=c, ls="-" if n == 0 else "--",
                    lw=1.5 if n == 0 else 1, label=f"phase {'ABC'[j]}, {label}")
    ax.set_xlabel("rotor angle theta (deg)")
    ax.set_ylabel("torque per ampere in the phase (N m/A)")
    ax.set_title("Per-phase torque functions")
    ax.legend(ncol=2, fontsize=8)
    ax.grid(alpha=0.3)
    return _save(fig, path)


def tradeoff(weights: Sequence[float], torque: Sequence[float], efficiency: Sequence[float],
             path: str | Path, speed: float) -> Path:
    """Optimum torque (N m) against efficiency over a sweep of gamma_1 (gamma_2 = 1 - gamma_1);
    ``speed`` (rad/s) is that of the efficiency figure."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    ax.plot(efficiency, torque, "o-")
    for n, (g, e, t) in enumerate(zip(weights, efficiency, torque)):
        ax.annotate(f"gamma_1 = {g:.2f}", (e, t), textcoords="offset points",
                    xytext=(6, 6 if n % 2 else -12), fontsize=8)
    ax.set_xlabel(f"efficiency eq. 10 at {speed / DEG:g} deg/s and rated current")
    ax.set_ylabel("torque at rated current (N m)")
    ax.set_title("Torque / efficiency trade-off (closed-form optima)")
    ax.grid(alpha=0.3)
    return _save(fig, path)


def fem_section(section, path: str | Path) -> Path:
    """|B| over the FEM half section (element means, T), drawn developed: rotor-frame angle psi
    (deg) against radius (mm); the yokes' local peak marked."""
    plt = _pyplot()
    x, y = section.points
    psi, r = np.degrees(np.arctan2(y, x)), np.hypot(x, y) * 1e3
    d = section.design
    fig, ax = plt.subplots(figsize=(11, 4.2))
    tpc = ax.tripcolor(psi, r, section.triangles.T, facecolors=section.element_b,
                       cmap="viridis", vmin=0.0, vmax=max(2.4, float(section.element_b.max())))
    fig.colorbar(tpc, ax=ax, label="|B| (T), element mean", pad=0.01)
    if section.iron:
        rp, pp = section.yoke_peak_at
        ax.plot(np.degrees(pp), rp * 1e3, "r+", ms=12,
                label=f"local peak {section.yoke_peak:.2f} T (grows with the mesh); through "
                      f"the {section.yoke_flux_at[0]} yoke's thickness "
                      f"{section.yoke_flux:.2f} T at most")
        ax.legend(loc="lower right", fontsize=8)
    kind = (f"FeCo yokes, magnet mu_r {section.magnet_mu_r:.2f}" if section.iron
            else "all air")
    ax.set_title(f"2D FEM half section, {kind}: p = {d.pole_pairs}, {d.poles} poles, "
                 f"{d.segments_per_pole} segments per pole")
    ax.set_xlabel("rotor-frame angle psi (deg); the arc ends at "
                  f"{np.degrees(d.rotor_arc / 2):g} deg")
    ax.set_ylabel("radius r (mm)")
    ax.set_xlim(0, np.degrees(d.rotor_arc / 2) + 8)
    ax.set_ylim(d.bore_radius * 1e3 - 4, d.outer_radius * 1e3 + 4)
    return _save(fig, path)
