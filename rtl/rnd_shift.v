`resetall
`timescale 1ns / 1ps
`default_nettype none

/*
 * Rounded, saturated right shift (docs/numerics.md section 3):
 *   out = sat(rnd(x, shift), OUT_WIDTH) = min(floor((x + 2^(shift-1)) / 2^shift), 2^OUT_WIDTH - 1)
 * (rnd(x, 0) = x), in one register stage and a short combinational tail,
 * without a full-width rounding adder in front of the shifter: with y = floor(2x / 2^shift),
 *   rnd(x, shift) = floor((y + 1) / 2) = y[OUT_WIDTH:1] + y[0]
 * for every shift >= 0 (for shift >= 1, y = floor(x / 2^(shift-1)), and adding
 * 2^(shift-1) before the shift only carries into that bit), and the result
 * saturates exactly when y >= 2^(OUT_WIDTH+1) - 1.
 *
 * The shift is split over two registers, so that no stage holds a barrel
 * shifter in front of an adder or an adder in front of one (make timing's logic
 * levels and ECP5 paths: the coarse step and the rounding carry in one cycle
 * were CalProb's and AllocateResp's worst stage).
 * With shift = 2^FINE c + f (0 <= f < 2^FINE) and t = floor(2x / 2^(2^FINE c)),
 * y = floor(t / 2^f), so (floors of integer divisions compose)
 *   rnd(x, shift) = floor((y + 1) / 2) = floor((t + 2^f) / 2^(f+1)).
 *   Stage 1 (t_reg): the coarse step by c (an 8-way multiplexer for FINE = 3);
 *     the register takes the coarse result's low TW = OUT_WIDTH + 2^FINE bits t',
 *     whether any higher bit of t is set, and f.
 *   Stage 2 (u_reg): u = t' + 2^f (a carry chain); the register takes u >> 1
 *     (TW bits), the high flag and f.
 *   After it: out = u[OUT_WIDTH + f : f + 1] (a 2^FINE-way multiplexer), or all
 *     ones when the high flag or a bit of u from OUT_WIDTH + f + 1 up is set
 *     (those are exactly the results of 2^OUT_WIDTH or more: u < 2^(TW+1) and
 *     f + 1 <= 2^FINE, and t >= 2^TW alone gives a result >= 2^(TW - 2^FINE)).
 * On an edge with en high both registers move (stage 1 takes the new x and
 * shift, stage 2 the result of stage 1): the instantiating pipeline's enable; out
 * is combinational from stage 2, so the pipeline registers it in its next stage
 * (CalProb's g and A, AllocateResp's r).
 * Latency: 2 cycles (edges with en high) to stage 2; out is combinational from it.
 * formal/rnd_shift.sby proves out equal to the direct formula at the widths of
 * the three instances.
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

// the shift's low bits f: the rounding bit's place in stage 2, the fine step after it
localparam FINE = SHIFT_WIDTH < 3 ? SHIFT_WIDTH : 3;
// bits of the coarse result kept in stage 1
localparam TW = OUT_WIDTH + (1 << FINE);
// width of the coarse result: 2x, and at least TW + 1 so that its high part is never empty
localparam XW = IN_WIDTH + 1 > TW ? IN_WIDTH + 1 : TW + 1;

initial begin
    if (IN_WIDTH < OUT_WIDTH) begin
        $error("IN_WIDTH (%0d) must be at least OUT_WIDTH (%0d) (instance %m)", IN_WIDTH, OUT_WIDTH);
        $finish;
    end
end

wire [FINE-1:0] f = FINE'(shift);
wire [SHIFT_WIDTH-1:0] shift_hi = shift & ~SHIFT_WIDTH'((1 << FINE) - 1);
wire [XW-1:0] t = (XW'(x) << 1) >> shift_hi;

// stage 1: the coarse result's low bits, whether a higher one is set, the fine step
reg [TW-1:0] t_reg;
reg t_hi_reg;
reg [FINE-1:0] t_f_reg;

// stage 2: u's bit 0 is never needed (the result is u >> (f + 1))
// verilator lint_off UNUSED
wire [TW:0] u = (TW+1)'(t_reg) + ((TW+1)'(1) << t_f_reg);
// verilator lint_on UNUSED

reg [TW-1:0] u_reg;  // u >> 1
reg hi_reg;
reg [FINE-1:0] f_reg;

always @(posedge clk) begin
    if (en) begin
        t_reg <= t[TW-1:0];
        t_hi_reg <= |t[XW-1:TW];
        t_f_reg <= f;
        u_reg <= u[TW:1];
        hi_reg <= t_hi_reg;
        f_reg <= t_f_reg;
    end
end

// u >> (f + 1): its low OUT_WIDTH bits are the result, the rest must be 0
wire [TW-1:0] v = u_reg >> f_reg;
wire sat = hi_reg || |v[TW-1:OUT_WIDTH];
assign out = sat ? {OUT_WIDTH{1'b1}} : v[OUT_WIDTH-1:0];

`ifdef FORMAL_RND_SHIFT
`include "rnd_shift_props.vh"
`endif

endmodule

`resetall
