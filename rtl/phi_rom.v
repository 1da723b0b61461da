`resetall
`timescale 1ns / 1ps
`default_nettype none

/*
 * The phi table of CalProb (docs/numerics.md section 3) as a dual-port ROM
 * with synchronous, enabled, registered reads: on a clock edge with en high
 * the array is read (PHI[addr_x]) and the word read at the previous such edge
 * moves to data_x; held otherwise. One block RAM (RAMB18, 512 x 16 in true
 * dual-port mode, its output register in use: DOA_REG / DOB_REG, ECP5's
 * OUTREG) serves two look-ups per point; CalProb shares each ROM between two
 * of its look-ups that are in block RAM (its PHI_LOGIC parameter: the others
 * read rtl/phi_rom_lut.v, the same table in logic). Without the output register
 * a block RAM's clock-to-out alone takes most of a 4 ns cycle.
 * The contents, PHI_SIZE, PHI_BW and PHI_AW come from rtl/phi_lut.vh, which
 * `game spec --phi-vh` generates from pymodel/core/spec.json; the port widths are
 * parameters so that instantiating modules can declare them, and must equal
 * the table's.
 * Latency: 2 cycles (two edges with en high).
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

(* rom_style = "block" *)
reg [DATA_WIDTH-1:0] phi_mem [0:(1 << ADDR_WIDTH)-1];

`include "phi_lut.vh"

initial begin
    if (ADDR_WIDTH != PHI_AW || DATA_WIDTH != PHI_BW || PHI_SIZE != 2**PHI_AW) begin
        $error("phi_rom ports (%0d, %0d) differ from rtl/phi_lut.vh (instance %m)", ADDR_WIDTH, DATA_WIDTH);
        $finish;
    end
end

reg [DATA_WIDTH-1:0] read_a_reg, read_b_reg;

always @(posedge clk) begin
    if (en) begin
        read_a_reg <= phi_mem[addr_a];
        read_b_reg <= phi_mem[addr_b];
        data_a <= read_a_reg;
        data_b <= read_b_reg;
    end
end

endmodule

`resetall
