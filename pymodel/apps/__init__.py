"""The paper's applications and the tools around a map: never import the hardware harness.

  io           point-cloud loaders (open3d), the .gmm map format, atomic writes
  scenes       synthetic scenes (depth-camera room, blobs) and the real ones of ../shared/data
  plot         map figures (three projections with 2-sigma ellipses)
  calibrate    the design studies behind spec.json (g shift rules, grid, floor, RStd range)
  register     D2D registration of two maps (Tabib et al.)
  experiments  Table I: registration error of bunny maps per preset
  odometry     Fig. 4: frame-to-frame odometry on TUM fr3
  navigate     Fig. 5: paths planned on a map's density gradient
"""
