"""The numeric contract and both models: imports nothing from the rest of the package.

  spec       the machine-readable numeric specification (spec.json) and everything derived from it
  quant      Eq. 9/10 codes, the point grid (per-axis steps, never clipping), grid health
  update     UpdateParam (paper Alg. 1/2 lines 15-20), shared by the models and the PS
  float_ref  float64 reference of Algorithm 3 (K-means then EM), metres
  fixed      bit-exact integer model of the IP: for every pass, the integers it writes to DDR
  layout     DDR images of the point buffer, the parameter block and the statistics block
  regmap     the AXI-Lite register map (read from rtl/kmem_regs.rdl), for the RTL header, the docs and the PS driver
  fitting    one map from a cloud with the float reference or the fixed-point model (fit_map)
"""
