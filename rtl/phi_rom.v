`resetall
`timescale 1ns / 1ps
`default_nettype none

/*
 * The phi table of CalProb (docs/numerics.md section 3) as a dual-port ROM
 * with synchronous, enabled reads: data_x <= PHI[addr_x] on a clock edge with
 * en high, held otherwise. One block RAM (RAMB18, 512 x 16 in true dual-port
 * mode) serves two look-ups per point; CalProb shares each ROM between two
 * of its 3 * K_MAX look-ups.
 * The contents, PHI_SIZE, PHI_BW and PHI_AW come from rtl/phi_lut.vh, which
 * `game spec --phi-vh` generates from pymodel/core/spec.json; the port widths are
 * parameters so that instantiating modules can declare them, and must equal
 * the table's.
 * Latency: 1 cycle.
 */
module phi_rom #
(
    parameter ADDR_WIDTH = 9,
    parameter DATA_WIDTH = 16
)
(
    input  wire                   clk,
    input  wire                   en,
    input  wire [ADDR_WIDTH-1:0]  addr_a,
    input  wire [ADDR_WIDTH-1:0]  addr_b,
    output reg  [DATA_WIDTH-1:0]  data_a,
    output reg  [DATA_WIDTH-1:0]  data_b
);

`include "phi_lut.vh"

initial begin
    if (ADDR_WIDTH != PHI_AW || DATA_WIDTH != PHI_BW || PHI_SIZE != 2**PHI_AW) begin
        $error("phi_rom ports (%0d, %0d) differ from rtl/phi_lut.vh (instance %m)", ADDR_WIDTH, DATA_WIDTH);
        $finish;
    end
end

always @(posedge clk) begin
    if (en) begin
        data_a <= phi_mem[addr_a];
        data_b <= phi_mem[addr_b];
    end
end

endmodule

`resetall
