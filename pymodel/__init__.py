"""GAME: Gaussian-mixture mapping engine -- Python side.

Modules:
  spec       the machine-readable numeric specification (spec.json) and what derives from it
  quant      Eq. 10 fractional-length choice, cloud normalisation into the integer grid
  float_ref  float64 reference of the paper's Algorithm 3 (K-means then EM)
  fixed      integer model, bit-exact contract for the RTL (docs/numerics.md)
  update     UpdateParam: statistics -> next parameters (shared by the models and the PS)
  scenes     synthetic scenes (depth-camera room, Gaussian blobs)
  io         point-cloud loaders (open3d), .gmm files
  cli        the `game` command
"""

__version__ = "0.1.0"
