# `make sim [SIM=icarus|verilator] [WAVES=1]` in this folder runs this module's testbench.
SIM ?= icarus

.PHONY: sim
sim:
	$(MAKE) -C ../.. sim MODULE=$(notdir $(CURDIR)) SIM=$(SIM)
