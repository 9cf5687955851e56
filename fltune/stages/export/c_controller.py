"""A controller with the Python interface of :mod:`fltune.control`, backed by the exported C runtime.

``reset(theta)``, ``step(theta_d, theta, strain) -> torque`` (N m), ``signals``, ``set_payload`` and
``state`` behave as the Python reference's: every step calls ``fltune_step`` of the library that
:mod:`fltune.stages.export.c_build` compiled from the export's own files. The simulator hands the controller
the strain in m/m; the firmware reads the raw signal, so the adapter turns one into the other
(``raw = offset + sign * strain * signal_per_strain``; exact for the default unit strain) and the C code
removes the offset and the sign as on the bench.
"""

from __future__ import annotations

import ctypes
import math

from fltune.control.base import Controller, check_reset_angle

__all__ = ["CRuntimeController", "c_runtime_controller"]

_LIBS: dict = {}      # library path -> loaded CDLL (one load per process)


class CRuntimeController(Controller):
    """The exported C runtime of one controller variant as a :class:`fltune.control.base.Controller`.

    Parameters
    ----------
    lib : ctypes.CDLL
        From :func:`fltune.stages.export.c_build.load_runtime_library`.
    params : fltune.params.ControllerParams
        The effective parameters (for ``.params``, the strain signal conversion).
    name : str
        Variant name.
    precision : {"double", "float"}
    """

    def __init__(self, lib, params, name: str, precision: str):
        from fltune.stages.export.c_build import N_SHIM_SIGNALS, SHIM_SIGNALS
        super().__init__(params, name)
        self.precision = precision
        self.runtime = "c"
        self._lib = lib
        self._mem = ctypes.create_string_buffer(int(lib.fltune_shim_sizeof()))
        self._c = ctypes.cast(self._mem, ctypes.c_void_p)
        self._out = (ctypes.c_double * N_SHIM_SIGNALS)()
        self._names = SHIM_SIGNALS
        self._sps = float(params.strain_signal_per_strain)
        self._off = float(params.strain_signal_offset)
        self._sign = float(params.strain_signal_sign)
        lib.fltune_shim_init(self._c)
        self.reset(0.0)

    def reset(self, theta: float) -> None:
        """``fltune_reset`` at the measured angle (InputError for a non-finite one, as Python)."""
        th = check_reset_angle(theta)
        self._lib.fltune_shim_reset(self._c, th)
        tgc = float(self.params.gravity_compensation_nm) * math.cos(th)
        self.signals = {"proxy_angle": th, "proxy_velocity": 0.0, "sliding_velocity": 0.0,
                        "coupling_error": 0.0, "integral": 0.0, "v_c": 0.0,
                        "theta_d_compensated": math.nan, "torque_star": 0.0, "torque_vb": 0.0,
                        "torque_gc": tgc, "torque_unclamped": tgc, "saturated": False,
                        "actuator_saturated": False, "fault": 0, "fault_now": 0}

    def set_payload(self, mass_kg: float) -> bool:
        """``fltune_set_payload``: True when the deflection map changed."""
        return bool(self._lib.fltune_shim_set_payload(self._c, float(mass_kg)))

    def step(self, theta_d: float, theta: float, strain: float) -> float:
        """One ``fltune_step``; ``strain`` in m/m (converted to the raw signal the firmware reads)."""
        raw = self._off + self._sign * (float(strain) * self._sps)
        tau = self._lib.fltune_shim_step(self._c, float(theta_d), float(theta), raw, self._out)
        o = self._out
        sig = dict(zip(self._names, o))
        for k in ("saturated", "actuator_saturated"):
            sig[k] = bool(sig[k])
        sig["fault"], sig["fault_now"] = int(o[13]), int(o[14])
        self.signals = sig
        return float(tau)

    def state(self) -> tuple:
        """The raw bytes of ``fltune_controller`` (opaque; for equality tests only)."""
        return (self._mem.raw,)


def c_runtime_controller(params: dict, name: str, controller_params=None, precision: str = "double"):
    """The C-runtime controller of variant ``name`` of a design parameter set.

    Parameters
    ----------
    params : dict
        Design parameter set (PARAMS.yaml content).
    name : str
        Controller variant (:data:`fltune.control.factory.CONTROLLER_NAMES`).
    controller_params : fltune.params.ControllerParams, optional
        The full parameter set with a scenario's overrides applied (default: parsed from ``params``).
    precision : {"double", "float"}

    Returns
    -------
    CRuntimeController
        Reset at theta = 0.
    """
    from fltune.control import variant_params
    from fltune.stages.export.c_build import build_runtime_library, load_runtime_library
    from fltune.stages.export.c_header import render_c_files
    from fltune.stages.export.runtime_file import runtime_data
    from fltune.params import ControllerParams

    full = controller_params if controller_params is not None else ControllerParams.from_design_dict(params)
    data = runtime_data(params, controller=name, controller_params=full)
    path = build_runtime_library(render_c_files(data, precision=precision), precision)
    key = str(path)
    if key not in _LIBS:
        _LIBS[key] = load_runtime_library(path)
    return CRuntimeController(_LIBS[key], variant_params(name, full), name, precision)
