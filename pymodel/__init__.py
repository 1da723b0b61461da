"""GAME: Gaussian-mixture mapping engine -- the Python side (docs, layering: pymodel/README.md).

  core/   the numeric contract and both models (imports nothing above it)
  apps/   the paper's applications, loaders, scenes, plots (never imports hw)
  hw/     simulators, co-simulation, synthesis, regression, benchmark
  paths   where the repository and ../shared/data are
  paper   the paper's reference figures, one table for every comparison
  cli     the `game` command
"""

__version__ = "0.1.0"
