"""Magnetics: actuator geometry -> Halbach field -> torque map (paper §2, DESIGN §3)."""

from .design import ActuatorDesign, Materials
from .torque_map import TorqueMap

__all__ = ["ActuatorDesign", "Materials", "TorqueMap"]
