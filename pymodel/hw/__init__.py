"""The hardware harness: simulators, the co-simulation of whole frames, synthesis, the regression
and the benchmark. Imports the core and the applications' loaders and scenes.

  simenv      the one place that wires Icarus and Verilator; the RTL source lists; cocotb runs
  jobdir      the co-simulation's job folder: the files host and simulator exchange
  cosim       whole frames on the RTL (the Python PS in the simulator), the bit-exact check, fps
  synth       `make synth`: Yosys synth_xilinx of the IP, resources and logic depth
  regression  `make regression`: whole frames over scenes x K x N x presets on the RTL and model
  bench       `make bench`: frame times of the models, scikit-learn and the co-simulation
"""
