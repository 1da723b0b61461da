`resetall
`timescale 1ns / 1ps
`default_nettype none

/*
 * Rounded, saturated right shift (docs/numerics.md section 3):
 *   out = sat(rnd(x, shift), OUT_WIDTH) = min(floor((x + 2^(shift-1)) / 2^shift), 2^OUT_WIDTH - 1)
 * (rnd(x, 0) = x), in one register stage and a short combinational tail,
 * without a rounding adder in front of the shifter: with y = floor(2x / 2^shift),
 *   rnd(x, shift) = floor((y + 1) / 2) = y[OUT_WIDTH:1] + y[0]
 * for every shift >= 0 (for shift >= 1, y = floor(x / 2^(shift-1)), and adding
 * 2^(shift-1) before the shift only carries into that bit), and the result
 * saturates exactly when y >= 2^(OUT_WIDTH+1) - 1.
 * On an edge with en high the register takes y's low OUT_WIDTH + 1 bits and
 * whether any higher bit of y is set; out is formed from that register, so the
 * instantiating pipeline registers it in its next stage (CalProb's g and A,
 * AllocateResp's r). Each side stays within a few logic levels (make timing).
 * Latency: 1 cycle to the register; out is combinational from it.
 */
module rnd_shift #
(
    parameter IN_WIDTH = 48,
    parameter OUT_WIDTH = 16,
    parameter SHIFT_WIDTH = 6
)
(
    input  wire                    clk,
    input  wire                    en,
    input  wire [IN_WIDTH-1:0]     x,
    input  wire [SHIFT_WIDTH-1:0]  shift,
    output wire [OUT_WIDTH-1:0]    out
);

initial begin
    if (IN_WIDTH < OUT_WIDTH) begin
        $error("IN_WIDTH (%0d) must be at least OUT_WIDTH (%0d) (instance %m)", IN_WIDTH, OUT_WIDTH);
        $finish;
    end
end

wire [IN_WIDTH:0] y = {x, 1'b0} >> shift;

reg [OUT_WIDTH:0] y_reg;
reg hi_reg;

always @(posedge clk) begin
    if (en) begin
        y_reg <= y[OUT_WIDTH:0];
        hi_reg <= |(y >> (OUT_WIDTH + 1));
    end
end

// (y + 1) >> 1, which cannot overflow unless y is all ones (saturated)
wire [OUT_WIDTH-1:0] y_inc = y_reg[OUT_WIDTH:1] + OUT_WIDTH'(y_reg[0]);
assign out = hi_reg || y_reg == {(OUT_WIDTH+1){1'b1}} ? {OUT_WIDTH{1'b1}} : y_inc;

endmodule

`resetall
