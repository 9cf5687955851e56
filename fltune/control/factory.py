"""Build any controller variant of the paper from ONE parameter set (identical gains for ablations).

=====================  =========================================================================
name                   effective parameters
=====================  =========================================================================
fl-vb-psmc             as given (strain feedback K_s, deflection compensation as configured)
vb-psmc-no-deflection  deflection_mode = "off"
vb-psmc                strain_gain = 0, deflection_mode = "off"
psmc                   velocity_limit = inf, strain_gain = 0, deflection_mode = "off"
pd-sat                 torque-limited PD (kp, kd, F); strain_gain = 0, deflection_mode = "off"
pid                    velocity_limit = torque_limit = inf, strain_gain = 0, deflection "off";
                       the proxy starts on the reference after a reset (textbook discrete PID)
=====================  =========================================================================

Rigid gravity compensation and the actuator clamp stay in every variant.
"""

from __future__ import annotations

import math

from fltune.control.base import Controller
from fltune.errors import InputError

__all__ = ["CONTROLLER_NAMES", "make_controller", "variant_params"]

CONTROLLER_NAMES = ("fl-vb-psmc", "vb-psmc-no-deflection", "vb-psmc", "psmc", "pd-sat", "pid")



def variant_params(name: str, params):
    """The effective :class:`~fltune.params.ControllerParams` of variant ``name`` (table above).

    Parameters
    ----------
    name : str
        One of :data:`CONTROLLER_NAMES`.
    params : fltune.params.ControllerParams
        The full (FL-VB-PSMC) parameter set.
    """
    import numpy as np

    off = dict(strain_gain=0.0, filter_sos=np.zeros((0, 6)), deflection_mode="off")
    if name == "fl-vb-psmc":
        return params
    if name == "vb-psmc-no-deflection":
        return params.replace(deflection_mode="off")
    if name in ("vb-psmc", "pd-sat"):
        return params.replace(**off)
    if name == "psmc":
        return params.replace(velocity_limit_rad_s=math.inf, **off)
    if name == "pid":
        return params.replace(velocity_limit_rad_s=math.inf, torque_limit_nm=math.inf, **off)
    raise InputError(f"unknown controller {name!r}; expected one of {', '.join(CONTROLLER_NAMES)}",
                     field="controller")


def make_controller(name: str, params) -> Controller:
    """Controller variant ``name`` built from the full parameter set ``params``.

    Parameters
    ----------
    name : str
        One of :data:`CONTROLLER_NAMES`.
    params : fltune.params.ControllerParams

    Returns
    -------
    Controller
        Reset at theta = 0; call ``reset(theta0)`` before use.

    Examples
    --------
    >>> from fltune.params import ControllerParams
    >>> p = ControllerParams(1000.0, 50.0, 10.0, 1.0, 2.0, 1.0, 0.1)
    >>> [make_controller(n, p).name for n in CONTROLLER_NAMES][:2]
    ['fl-vb-psmc', 'vb-psmc-no-deflection']
    """
    from fltune.control.baselines import PDSat
    from fltune.control.vbpsmc import PROXY_START_REFERENCE, VBPSMC

    eff = variant_params(name, params)
    if name == "pd-sat":
        return PDSat(eff, name=name)
    if name == "pid":
        return VBPSMC(eff, name=name, proxy_start=PROXY_START_REFERENCE)
    return VBPSMC(eff, name=name)
