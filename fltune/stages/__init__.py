"""The pipeline's stages as packages: :mod:`fltune.stages.design` (model -> parameter set),
:mod:`fltune.stages.verify` (parameter set -> verdict) and :mod:`fltune.stages.export` (parameter set ->
firmware files). The top-level names ``fltune.design``, ``fltune.verify`` and ``fltune.export`` are the
Python API functions of :mod:`fltune.api`, which call into these packages."""
