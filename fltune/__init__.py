"""fltune: control design for flexible-link robot arms (FL-VB-PSMC).

The Python API is four functions, one per step of the pipeline (:mod:`fltune.api`)::

    import fltune
    model = fltune.identify("robot.yaml").model      # modal model (eqs. 1-2, 13-15)
    d = fltune.design(model)                         # band-pass, K_s, PID, deflection map
    v = fltune.verify(d)                             # checks and the paper's scenarios
    fltune.export(d, "c").write("firmware/")         # header + C99 runtime

The pipeline's modules: :mod:`fltune.robot` (the robot description) -> :mod:`fltune.modal` and
:mod:`fltune.statics` (assembled by :mod:`fltune.model`) -> :mod:`fltune.stages.design` ->
:mod:`fltune.control` and :mod:`fltune.sim` -> :mod:`fltune.stages.verify` -> :mod:`fltune.stages.export`.

Importing this package is cheap: the API names resolve on first use (no numpy, casadi, cvxpy or
matplotlib at import time).
"""

__version__ = "0.1.0"
__all__ = ["__version__", "identify", "design", "verify", "export"]

_API = ("identify", "design", "verify", "export", "IdentifyResult", "ExportResult")


def __getattr__(name: str):
    """Resolve the API functions lazily (PEP 562), so ``import fltune`` stays light."""
    if name in _API:
        from fltune import api
        return getattr(api, name)
    raise AttributeError(f"module 'fltune' has no attribute {name!r}")


def __dir__():
    return sorted(list(globals()) + list(_API))
