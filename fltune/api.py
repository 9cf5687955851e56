"""The Python API: the pipeline's four steps as functions with typed results, for notebooks and scripts.

``fltune.identify``, ``fltune.design``, ``fltune.verify`` and ``fltune.export`` are these functions
(resolved lazily by ``fltune.__getattr__``, so ``import fltune`` stays light). The command line is a
thin shell over the same library calls; each result has ``to_dict()`` (the JSON the matching command
prints with ``--json``) and, where a step draws something, ``figures()`` returning matplotlib figures.

Examples
--------
>>> import fltune
>>> model = fltune.identify("recipes/paper-al-beam.yaml").model        # doctest: +SKIP
>>> d = fltune.design(model)                                          # doctest: +SKIP
>>> d.params["strain_feedback"]["gain"]        # K_s, (rad/s) per m/m  # doctest: +SKIP
>>> v = fltune.verify(d, scenarios=["free_motion"], time_scale=0.3)   # doctest: +SKIP
>>> v.passed, v.verdict                                               # doctest: +SKIP
>>> files = fltune.export(d, "c").files                                # doctest: +SKIP
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

__all__ = ["identify", "design", "verify", "export", "IdentifyResult", "ExportResult"]


# --------------------------------------------------------------------------------------------- inputs
def _robot_of(robot):
    """Robot, robot-file path or robot dict -> :class:`fltune.robot.Robot`."""
    from fltune.robot import Robot, load_robot, robot_from_dict
    if isinstance(robot, Robot):
        return robot
    if isinstance(robot, Mapping):
        return robot_from_dict(dict(robot), source="<dict>")
    return load_robot(robot)


def _model_of(model):
    """Model, IdentifyResult, Robot, or a model/robot file path -> :class:`fltune.model.Model`."""
    from fltune.model import Model, build_model, load_model
    from fltune.robot import Robot
    if isinstance(model, IdentifyResult):
        return model.model
    if isinstance(model, Model):
        return model
    if isinstance(model, (Robot, Mapping)):
        return build_model(_robot_of(model))
    return load_model(model)


def _params_of(params) -> dict:
    """Parameter-set dict, DesignResult or PARAMS file path -> the validated PARAMS dict."""
    from fltune.params import load_params, validate_params
    if isinstance(params, Mapping):
        validate_params(dict(params), "<params>")
        return dict(params)
    p = getattr(params, "params", None)
    if isinstance(p, Mapping):
        return dict(p)
    return load_params(params)


# --------------------------------------------------------------------------------------------- identify
@dataclass
class IdentifyResult:
    """Outcome of :func:`identify`.

    Attributes
    ----------
    model : fltune.model.Model
        The modal model (SI units: Hz, kg m^2, N m, m, rad; docs/theory-modal-model.md).
    identification : dict or None
        The fits to measured logs (frequencies, damping, inertia, friction with confidence
        intervals), when logs were given.
    """

    model: Any
    identification: dict | None = None

    def to_dict(self) -> dict[str, Any]:
        """The model dict (schema ``fltune-model/1``), with ``identification`` when logs were fitted."""
        from fltune.fileio import to_plain
        d = self.model.to_dict()
        if self.identification is not None and "identification" not in d:
            d["identification"] = to_plain(self.identification)
        return d


def identify(robot, *, n_modes: int = 3, strain_log=None, motor_log=None, microstrain: bool = False,
             accept_poor_fit: bool = False) -> IdentifyResult:
    """Robot description (and measured logs) -> modal model (``fltune identify``).

    Parameters
    ----------
    robot : fltune.robot.Robot, dict or path
        The robot description (docs/robot-description.md).
    n_modes : int
        Number of flexible modes (1-10) of the assumed-mode model, eq. (2).
    strain_log, motor_log : path, optional
        Measured strain ring-down (strain in m/m, time in s) and motor log (angle in rad, torque in
        N m, joint side); see docs/identification.md.
    microstrain : bool
        The strain log is in microstrain (1e-6 m/m).
    accept_poor_fit : bool
        Keep a fit that fails its quality gate (R^2, confidence interval, physical range).

    Returns
    -------
    IdentifyResult
    """
    from fltune.model import build_model
    rob = _robot_of(robot)
    model = build_model(rob, n_modes)
    report = None
    if strain_log or motor_log:
        from fltune.ident import identify_from_logs
        model, report = identify_from_logs(rob, model, strain_log=strain_log, motor_log=motor_log,
                                           microstrain=microstrain, n_modes=n_modes,
                                           accept_poor_fit=accept_poor_fit)
    return IdentifyResult(model=model, identification=report)


# --------------------------------------------------------------------------------------------- design
def design(model, **options):
    """Model -> FL-VB-PSMC parameter set (``fltune design``).

    Band-pass around the first flexible mode (eq. 32), strain gain K_s (root locus and optimisation,
    small-gain bound eqs. 33-35), joint gains, deflection map (eq. 15) and VB-PSMC checks.

    Parameters
    ----------
    model : fltune.model.Model, IdentifyResult, Robot, or a model/robot file path
    **options
        Design options (``fltune.stages.design.DEFAULT_OPTIONS``), e.g. ``certified=True``,
        ``pid="auto"``, ``keep_strain_gain=True``, ``payload_points=5``.

    Returns
    -------
    fltune.stages.design.DesignResult
        ``.params`` is the PARAMS dict (K_s in (rad/s) per m/m and in the signal's unit), ``.to_dict()``
        the same, ``.figures()`` the design plots as matplotlib figures.
    """
    from fltune.stages.design import design as _design
    return _design(_model_of(model), **options)


# --------------------------------------------------------------------------------------------- verify
def verify(params, *, scenarios=None, monte_carlo: int | None = None, seed: int = 0,
           time_scale: float = 1.0, requirements: Mapping[str, Any] | None = None, jobs: int = 1,
           report_dir=None, **options):
    """Parameter set -> verdict (``fltune verify``): linear checks and the paper's scenarios in
    nonlinear simulation, against PSMC and torque-limited PD.

    Parameters
    ----------
    params : dict, DesignResult or PARAMS file path
    scenarios : list of str, optional
        ``free_motion``, ``collision``, ``human_push``, ``robustness`` (default: all).
    monte_carlo : int, optional
        Monte Carlo samples beside the uncertainty corners (default: the shared CLI default).
    seed : int
        Seed of the samples and push positions.
    time_scale : float
        Scale of the hold, contact and recovery durations (short runs for quick checks).
    requirements : mapping, optional
        Requirement overrides (docs/verify.md keys; None disables a check).
    jobs : int
        Local Dask workers for the simulations.
    report_dir : path, optional
        Also write report.html, metrics.json and the PNG plots there.
    **options
        Further keyword arguments of ``fltune.stages.verify.run_verify``.

    Returns
    -------
    fltune.stages.verify.VerifyResult
        ``.passed``, ``.checks`` (each with ``kind``, value, limit), ``.to_dict()`` (the ``--json``
        contract).
    """
    from fltune.stages.verify import run_verify
    if monte_carlo is None:
        monte_carlo = _default_monte_carlo()
    return run_verify(_params_of(params), scenarios=list(scenarios) if scenarios else None,
                      monte_carlo=int(monte_carlo), jobs=jobs, seed=seed, report_dir=report_dir,
                      time_scale=time_scale, requirements=dict(requirements or {}), **options)


def _default_monte_carlo() -> int:
    try:
        from fltune.cli.common import MONTE_CARLO_DEFAULT
        return int(MONTE_CARLO_DEFAULT)
    except ImportError:   # pragma: no cover - older CLI module
        return 0


# --------------------------------------------------------------------------------------------- export
@dataclass
class ExportResult:
    """Outcome of :func:`export`: the rendered files in memory.

    Attributes
    ----------
    files : dict of str to str
        Relative file name -> text (C files under ``c/``), byte-identical to what ``fltune export``
        writes; every value in SI units (gains in N m/rad, N m s/rad; F in N m; V in rad/s; H in s;
        band edges in Hz; K_s in (rad/s) per signal unit).
    verification : dict
        The ``verification`` block every format carries (``passed`` false without a record).
    """

    files: dict[str, str]
    verification: dict = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """``{"files": {name: text}, "verification": {...}}``."""
        return {"files": dict(self.files), "verification": dict(self.verification)}

    def write(self, out_dir) -> list[Path]:
        """Write every file under ``out_dir`` atomically; returns the paths."""
        from fltune.fileio import atomic_write_text
        out = Path(out_dir)
        paths = []
        for rel, text in self.files.items():
            atomic_write_text(out / rel, text)
            paths.append(out / rel)
        return paths


def export(params, format: str = "c", *, precision: str = "float", controller: str = "fl-vb-psmc",
           verified_by=None, params_file=None) -> ExportResult:
    """Parameter set -> firmware files (``fltune export``), every value in SI units (gains in N m/rad and
    N m s/rad, F in N m, V in rad/s, H in s, band edges in Hz, K_s in (rad/s) per signal unit).

    Parameters
    ----------
    params : dict, DesignResult or PARAMS file path
    format : {"yaml", "json", "ros2", "c"}
        Output format; "c" gives the header, the parameter source and the C99 reference runtime.
    precision : {"float", "double"}
        Default ``fltune_real`` of the C header.
    controller : str
        Controller variant (default the designed ``fl-vb-psmc``).
    verified_by : path, optional
        A verification record (``fltune verify --record``). Its ``params_sha256`` must match the bytes
        of ``params`` (a path, or ``params_file``) and its verdict must be a pass; otherwise
        :class:`fltune.errors.InputError`. Without it the export is marked unverified.
    params_file : path, optional
        The PARAMS file whose bytes the record judged, when ``params`` is a dict.

    Returns
    -------
    ExportResult
    """
    from fltune.stages.export import render_exports
    from fltune.stages.verify.record import verification_block, sha256_hex
    src = params if isinstance(params, (str, Path)) else params_file
    p = _params_of(params)
    if verified_by is not None:
        from fltune.stages.verify.record import accept_record
        if src is None:
            from fltune.errors import InputError
            raise InputError("needs the PARAMS file the record judged (pass a path or params_file=)",
                             field="verified_by")
        _, block = accept_record(Path(verified_by).read_bytes(), Path(src).read_bytes(),
                                 record_source=str(verified_by), params_source=str(src))
    else:
        block = verification_block(sha256_hex(Path(src).read_bytes()) if src is not None else None)
    files = render_exports(p, (format,), precision, controller=controller, verification=block,
                           source=str(src or "<params>"))
    return ExportResult(files=files, verification=dict(block))
