"""fltune: control design for flexible-link robot arms (FL-VB-PSMC).

The pipeline reads as the package layout: :mod:`fltune.robot` (the robot
description) -> :mod:`fltune.modal` and :mod:`fltune.statics` (the modal model
and gravity deflection, assembled by :mod:`fltune.model`) -> design
(:mod:`fltune.linear`, :mod:`fltune.filters`, :mod:`fltune.strain_gain`,
:mod:`fltune.certify`) -> :mod:`fltune.control` and :mod:`fltune.sim` ->
:mod:`fltune.verify` -> :mod:`fltune.export`.

Importing this package is cheap: no casadi, cvxpy or matplotlib.
"""

__version__ = "0.1.0"
__all__ = ["__version__"]
