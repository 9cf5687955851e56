"""Identification from measured logs: strain ring-down -> modal frequency/damping, motor log ->
joint inertia/friction, and calibration of the geometric model (issue 8).

Light to import: numpy only; scipy, cvxpy and matplotlib are imported inside the functions.

- :mod:`fltune.ident.logs`: CSV log format (contract) and validation;
- :mod:`fltune.ident.modal_fit`: matrix pencil + nonlinear least squares ring-down fit;
- :mod:`fltune.ident.motor_fit`: constrained least squares (cvxpy) of ``J, b, Fc``;
- :mod:`fltune.ident.calibrate`: :func:`identify_from_logs` (the contract with ``fltune identify``);
- :mod:`fltune.ident.synthetic`: closed-form synthetic logs with a known truth;
- :mod:`fltune.ident.plots`: data-vs-fit figures.
"""

from fltune.ident.calibrate import identify_from_logs, report_lines
from fltune.ident.logs import (MotorLog, StrainLog, read_motor_log, read_strain_log,
                               motor_log_from_arrays, strain_log_from_arrays)
from fltune.ident.modal_fit import ModalFit, ModeEstimate, fit_modes
from fltune.ident.motor_fit import MotorFit, fit_motor

__all__ = ["identify_from_logs", "report_lines", "StrainLog", "MotorLog", "read_strain_log",
           "read_motor_log", "strain_log_from_arrays", "motor_log_from_arrays", "fit_modes",
           "ModalFit", "ModeEstimate", "fit_motor", "MotorFit"]
