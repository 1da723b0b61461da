"""GAME: Gaussian-mixture mapping engine -- the Python side (docs, layering: pymodel/README.md).

  core/   the numeric contract and both models (imports nothing above it)
  apps/   the paper's applications, loaders, scenes, plots (never imports hw)
  hw/     simulators, co-simulation, synthesis, regression, benchmark
  paths   where the repository and ../shared/data are
  paper   the paper's reference figures, one table for every comparison
  api     the Python API: fit(points, k, ...) -> GaussianMap (the CLI calls it)
  cli     the `game` command
"""

__version__ = "0.1.0"


def __getattr__(name: str):
    """``from pymodel import fit, GaussianMap`` without importing the models on ``import pymodel``."""
    if name in ("fit", "GaussianMap"):
        from . import api

        return getattr(api, name)
    raise AttributeError(f"module 'pymodel' has no attribute {name!r}")
