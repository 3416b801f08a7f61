"""The packaged data (``sidestick_env/assets``), found with :mod:`importlib.resources`."""

from __future__ import annotations

from importlib.resources import files
from pathlib import Path


def asset(name: str) -> Path:
    """Path of a packaged data file, e.g. ``asset("sidestick.xml")``; a clear error if the
    installation lacks it."""
    path = Path(str(files("sidestick_env") / "assets" / name))
    if not path.is_file():
        raise FileNotFoundError(f"packaged data file {name!r} is missing (looked for {path}); "
                                f"reinstall sidestick_env")
    return path


MJCF = asset("sidestick.xml")                       # stick, grip, hand, gimbal, actuators
TORQUE_MAP = asset("torque_map.json")               # default T(theta, i_q): 3D, reference design
REFERENCE_DESIGN = asset("designs/reference.json")  # the reference actuator design
