// Formal properties of rtl/rnd_shift.v, included inside the module under
// `ifdef FORMAL_RND_SHIFT (the module is then the top of the proof;
// formal/rnd_shift.sby proves it at the widths of its three instances).
//
// Nothing is assumed: x, shift and en are free in every cycle.
// Asserted:
//   R1 once an edge with en high has been seen, out equals the specification of
//      docs/numerics.md section 3 for the x and shift of the last such edge,
//      computed here in the direct way, with a rounding adder in front of a
//      shift in IN_WIDTH + 2 bits: sat(floor((x + 2^(shift-1)) / 2^shift), OUT_WIDTH),
//      rnd(x, 0) = x. (The module has no adder in front of its shifter and splits
//      the shift at its register: this is the check that both are exact.)
// Covers: a saturated result from the coarse step's high flag alone, one from the
//   register's high bits alone, one where the rounding carries into them, an exact
//   result of a shift by 0, and an unsaturated one from the largest fine step
//   with a non-zero coarse step.

localparam F_W = IN_WIDTH + 2;

wire [F_W-1:0] f_half = shift == 0 ? {F_W{1'b0}} : F_W'(1) << (shift - 1);
wire [F_W-1:0] f_rnd = (F_W'(x) + f_half) >> shift;
wire [OUT_WIDTH-1:0] f_spec = |(f_rnd >> OUT_WIDTH) ? {OUT_WIDTH{1'b1}} : f_rnd[OUT_WIDTH-1:0];

reg f_loaded = 1'b0;
reg [OUT_WIDTH-1:0] f_spec_reg;
reg [SHIFT_WIDTH-1:0] f_shift_reg;

always @(posedge clk) begin
    if (en) begin
        f_loaded <= 1'b1;
        f_spec_reg <= f_spec;
        f_shift_reg <= shift;
    end
end

always @(*) begin
    if (f_loaded) begin
        assert(out == f_spec_reg);                                   // R1
    end
end

always @(*) begin
    cover(f_loaded && hi_reg && !(|v[TW-1:OUT_WIDTH]));
    cover(f_loaded && !hi_reg && |v[TW-1:OUT_WIDTH]);
    cover(f_loaded && !hi_reg && v[TW-1:OUT_WIDTH] == 1 && v[OUT_WIDTH-1:0] == 0);  // exactly 2^OUT_WIDTH
    cover(f_loaded && f_shift_reg == 0 && out != 0 && out != {OUT_WIDTH{1'b1}});
    cover(f_loaded && !sat && f_reg == FINE'((1 << FINE) - 1) && f_shift_reg >= SHIFT_WIDTH'(1 << FINE)
          && out != 0 && out != {OUT_WIDTH{1'b1}});
end
