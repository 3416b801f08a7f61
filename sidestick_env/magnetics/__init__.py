"""Magnetics: actuator geometry -> Halbach field -> torque map (paper §2, DESIGN §3).

The design (:mod:`.design`), the closed-form 2D field (:mod:`.closed_form`), the 3D magpylib
model (:mod:`.field3d`), the torque map file (:mod:`.torque_map`), performance checks
(:mod:`.performance`), the design optimisation (:mod:`.optimize`), figures (:mod:`.plots`) and
the ``sidestick design`` commands (:mod:`.cli`).

May import: base (the bottom layer; nothing above it).
"""

from .design import ActuatorDesign, Materials
from .torque_map import TorqueMap

__all__ = ["ActuatorDesign", "Materials", "TorqueMap"]
