`resetall
`timescale 1ns / 1ps
`default_nettype none

/*
 * The phi table of CalProb (docs/numerics.md section 3) as a single-port ROM
 * built from logic (LUTs) instead of a block RAM, for the look-ups CalProb
 * does not serve from rtl/phi_rom.v (its PHI_LOGIC parameter). One port of
 * phi_rom, cycle for cycle: on a clock edge with en high the address is
 * registered and the word at the address registered at the previous such edge
 * moves to data; held otherwise. Latency: 2 cycles (two edges with en high).
 * The address register stands where a block RAM has its read register, so the
 * table's logic sits alone between two registers: a function of the 9 address
 * bits per output bit, on UltraScale+ a LUT6 and the slice's MUXF7, MUXF8 and
 * MUXF9 (about 80 LUTs for the 512 x 16 table: phi is smooth, and Yosys folds
 * it; docs/synthesis.md).
 * The attribute asks for logic in each tool's word: Vivado's "distributed" (its
 * distributed ROM is LUT logic), Yosys' "logic" (Yosys has no distributed-RAM
 * mapping for this ROM and stops on "distributed").
 * The contents, PHI_SIZE, PHI_BW and PHI_AW come from rtl/phi_lut.vh, as for
 * phi_rom; the port widths must equal the table's.
 */
module phi_rom_lut #
(
    parameter ADDR_WIDTH = 9,
    parameter DATA_WIDTH = 16
)
(
    input  wire                   clk,
    input  wire                   en,
    input  wire [ADDR_WIDTH-1:0]  addr,
    output reg  [DATA_WIDTH-1:0]  data
);

`ifdef YOSYS
(* rom_style = "logic" *)
`else
(* rom_style = "distributed" *)
`endif
reg [DATA_WIDTH-1:0] phi_mem [0:(1 << ADDR_WIDTH)-1];

`include "phi_lut.vh"

initial begin
    if (ADDR_WIDTH != PHI_AW || DATA_WIDTH != PHI_BW || PHI_SIZE != 2**PHI_AW) begin
        $error("phi_rom_lut ports (%0d, %0d) differ from rtl/phi_lut.vh (instance %m)", ADDR_WIDTH, DATA_WIDTH);
        $finish;
    end
end

reg [ADDR_WIDTH-1:0] addr_reg;

always @(posedge clk) begin
    if (en) begin
        addr_reg <= addr;
        data <= phi_mem[addr_reg];
    end
end

endmodule

`resetall
