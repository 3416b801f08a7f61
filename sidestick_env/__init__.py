"""sidestick_env: a physics-simulation haptic environment of an aircraft active sidestick.

Layers: magnetics (geometry -> torque map) -> actuator (PMSM) -> plant (MuJoCo + actuators +
delay) -> scenarios -> env (gymnasium) -> controllers (policies, a separate package) ->
experiments (runs, metrics, plots, recordings, the ``sidestick`` command).

Importing the package registers ``Sidestick-v0`` with gymnasium.
"""

import os
import sys

# Headless rendering by default (must be set before mujoco is imported).
if sys.platform.startswith("linux") and not os.environ.get("DISPLAY") \
        and not os.environ.get("WAYLAND_DISPLAY"):
    os.environ.setdefault("MUJOCO_GL", "egl")

import gymnasium  # noqa: E402

__version__ = "0.1.0"

from .env import SidestickEnv  # noqa: E402
from .episode import Trajectory, run_episode  # noqa: E402
from .model import PlantModel  # noqa: E402
from .scenarios import SCENARIOS, Scenario, get_scenario  # noqa: E402

if "Sidestick-v0" not in gymnasium.registry:
    # The env enforces reset-before-step itself and passes gymnasium's check_env (tests), so
    # make() need not wrap it in OrderEnforcing and PassiveEnvChecker at every step.
    gymnasium.register(id="Sidestick-v0", entry_point="sidestick_env.env:SidestickEnv",
                       order_enforce=False, disable_env_checker=True)

__all__ = ["SidestickEnv", "Trajectory", "run_episode", "PlantModel", "SCENARIOS", "Scenario",
           "get_scenario", "RerunRecorder", "__version__"]


def __getattr__(name: str):
    # RerunRecorder imports rerun (~0.6 s): only when asked for
    if name == "RerunRecorder":
        from .recorder import RerunRecorder
        return RerunRecorder
    raise AttributeError(f"module 'sidestick_env' has no attribute {name!r}")
