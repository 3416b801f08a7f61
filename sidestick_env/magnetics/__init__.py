"""Magnetics: actuator geometry -> Halbach field -> torque map (paper §2, DESIGN §3); the rotor's
mass properties, the FEM iron correction and the two-node thermal network."""

from .design import ActuatorDesign, Carrier, Materials
from .thermal import ThermalNetwork, ThermalParameters, ThermalState
from .torque_map import TorqueMap

__all__ = ["ActuatorDesign", "Carrier", "Materials", "ThermalNetwork", "ThermalParameters",
           "ThermalState", "TorqueMap"]
