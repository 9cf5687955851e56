"""The ``fltune`` command group.

Subcommands live in one module each (``fltune/cli/<name>.py`` exposing ``command``) and are imported
only when invoked, so ``fltune --help`` and ``fltune --version`` never import numpy-heavy or
solver-heavy code.
"""

from __future__ import annotations

import importlib
import importlib.util
import os

import click

# fltune works on small dense matrices: a threaded BLAS only adds contention (measured 15-20x
# slower eigh/SVD under load on 2 cores). Set before any command imports numpy; users can override.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

from fltune import __version__

# name -> (module, one-line help shown by ``fltune --help`` without importing the module)
COMMANDS: dict[str, tuple[str, str]] = {
    "identify": ("fltune.cli.identify", "Robot description (+ measured logs) -> modal model."),
    "design": ("fltune.cli.design", "Model -> band-pass, strain gain K_s, deflection map, VB-PSMC parameters."),
    "verify": ("fltune.cli.verify", "Linear certificates and nonlinear simulation of the paper's scenarios."),
    "export": ("fltune.cli.export", "Parameters -> YAML, JSON, ROS 2, C header and C reference runtime."),
    "tune": ("fltune.cli.tune", "identify -> design -> verify -> export in one go."),
    "simulate": ("fltune.cli.simulate", "Synthetic strain/motor logs from the simulator (rehearsal, tests)."),
    "sweep": ("fltune.cli.sweep", "Design-space sweep (grid / latin hypercube) on Dask: one row per point."),
}


class LazyGroup(click.Group):
    """A click group that imports a subcommand's module only when it is run."""

    def list_commands(self, ctx):
        return [name for name, (mod, _) in COMMANDS.items() if importlib.util.find_spec(mod) is not None]

    def get_command(self, ctx, name):
        if name not in COMMANDS:
            return None
        module_name, short = COMMANDS[name]
        # Shell completion parses resiliently and needs the real options: import the module (the
        # command modules import only click at module level, ~30 ms for all of them).
        # ``fltune --help`` formats the listing: give the short help without importing.
        if ctx is not None and ctx.info_name is not None and _only_listing(ctx):
            return click.Command(name, help=short, short_help=short)
        try:
            module = importlib.import_module(module_name)
        except ModuleNotFoundError:
            return None
        return module.command


def _only_listing(ctx) -> bool:
    return getattr(ctx, "_fltune_listing", False)


class _ListingGroup(LazyGroup):
    def invoke(self, ctx):
        """Subcommand usage errors (bad option value, missing file) as one line, exit 2."""
        try:
            return super().invoke(ctx)
        except click.UsageError as exc:
            if exc.ctx is None or exc.ctx.command is self:
                raise
            from fltune.cli.common import FltuneClickError

            message = " ".join(exc.format_message().split())
            raise FltuneClickError(f"{message} (see 'fltune {exc.ctx.info_name} --help')") from None

    def format_commands(self, ctx, formatter):
        ctx._fltune_listing = True
        try:
            super().format_commands(ctx, formatter)
        finally:
            ctx._fltune_listing = False


@click.group(cls=_ListingGroup, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, "--version", prog_name="fltune")
def main():
    """fltune: control design for flexible-link robot arms.

    Turns a flexible-link description (and measured logs) into a verified FL-VB-PSMC parameter set
    ready to flash. Pipeline: identify -> design -> verify -> export (or all of it: tune).
    """


if __name__ == "__main__":  # pragma: no cover
    main()
