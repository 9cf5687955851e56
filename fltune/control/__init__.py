"""Discrete-time controllers: the FL-VB-PSMC family and the paper's baselines (Python reference).

``make_controller(name, params)`` builds any of :data:`CONTROLLER_NAMES` from one
:class:`fltune.params.ControllerParams`. Interface: ``name``, ``params``, ``reset(theta)``,
``step(theta_d, theta, strain) -> torque``, ``signals``, ``state()``. Theory and fault semantics:
docs/theory-controllers.md.
"""

from fltune.control.bandpass import BiquadCascade
from fltune.control.base import (FAULT_NAMES, FAULT_NUMERIC, FAULT_REFERENCE, FAULT_STRAIN, FAULT_THETA,
                                 SIGNAL_NAMES, Controller, fault_names)
from fltune.control.baselines import PDSat
from fltune.control.deflection import DeflectionCompensator, table_offset
from fltune.control.factory import CONTROLLER_NAMES, make_controller, variant_params
from fltune.control.vbpsmc import PROXY_START_MEASUREMENT, PROXY_START_REFERENCE, VBPSMC

__all__ = ["CONTROLLER_NAMES", "make_controller", "variant_params", "Controller", "VBPSMC", "PDSat",
           "BiquadCascade", "DeflectionCompensator", "table_offset", "FAULT_THETA", "FAULT_STRAIN",
           "FAULT_REFERENCE", "FAULT_NUMERIC", "FAULT_NAMES", "SIGNAL_NAMES", "fault_names",
           "PROXY_START_MEASUREMENT", "PROXY_START_REFERENCE"]
