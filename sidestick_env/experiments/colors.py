"""One colour per controller, shared by the figures and the rerun recordings.

The known controllers come in families (LQR blues, Camacho reds, adaptive SMC greens); any other
name gets a stable hue from its CRC-32 (not Python's per-process ``hash``), so a controller keeps
its colour in every figure, view and run.
"""

from __future__ import annotations

import colorsys
import zlib

PALETTE: dict[str, tuple[int, int, int]] = {
    "lqr": (31, 119, 180), "lqr_smith": (107, 174, 214),
    "camacho": (214, 39, 40), "camacho_fopdt": (255, 152, 150),
    "aosmc": (44, 160, 44), "aosmc_smith": (152, 223, 138),
    "aosmc_exact": (23, 190, 207), "aosmc_oracle": (188, 189, 34),
    "lqr_pc": (8, 48, 107), "camacho_2000": (255, 127, 14), "camacho_load": (140, 45, 4),
    "aosmc_pc": (0, 90, 50), "aosmc_bound": (148, 103, 189),
}


def controller_color(name: str) -> tuple[int, int, int]:
    """The controller's colour, RGB 0-255."""
    if name in PALETTE:
        return PALETTE[name]
    hue = (zlib.crc32(name.encode()) % 360) / 360.0
    return tuple(int(round(255 * c)) for c in colorsys.hsv_to_rgb(hue, 0.75, 0.8))


def hex_color(name: str) -> str:
    """The controller's colour as ``#rrggbb`` (matplotlib)."""
    return "#{:02x}{:02x}{:02x}".format(*controller_color(name))
