import os

os.environ.setdefault("MUJOCO_GL", "egl")

import gymnasium as gym  # noqa: E402
import pytest  # noqa: E402

import sidestick_env  # noqa: E402,F401


@pytest.fixture
def make_env():
    def make(scenario="nominal_step", **kw):
        return gym.make("sidestick_env:Sidestick-v0", scenario=scenario, **kw)

    return make
