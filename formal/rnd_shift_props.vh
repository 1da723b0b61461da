// Formal properties of rtl/rnd_shift.v, included inside the module under
// `ifdef FORMAL_RND_SHIFT (the module is then the top of the proof;
// formal/rnd_shift.sby proves it at the widths of its three instances).
//
// Nothing is assumed: x, shift and en are free in every cycle.
// Asserted:
//   R1 once two edges with en high have been seen, out equals the specification of
//      docs/numerics.md section 3 for the x and shift of the last but one such edge,
//      computed here in the direct way, with a rounding adder in front of a
//      shift in IN_WIDTH + 2 bits: sat(floor((x + 2^(shift-1)) / 2^shift), OUT_WIDTH),
//      rnd(x, 0) = x. (The module has no adder in front of its shifter and splits
//      the shift over its two registers: this is the check that both are exact.)
//   R0 once an edge with en high has been seen, stage 1 holds the coarse step of the
//      x and shift of the last such edge (the invariant that lets induction reach a
//      stage 1 that en has held for any number of cycles).
// Covers: a saturated result from the coarse step's high flag alone, one from the
//   register's high bits alone, one where the rounding carries into them, an exact
//   result of a shift by 0, and an unsaturated one from the largest fine step
//   with a non-zero coarse step.

localparam F_W = IN_WIDTH + 2;

reg [1:0] f_loaded = 2'b00;
reg [IN_WIDTH-1:0] f_x1_reg;
reg [SHIFT_WIDTH-1:0] f_shift1_reg;
reg [OUT_WIDTH-1:0] f_spec_reg;
reg [SHIFT_WIDTH-1:0] f_shift_reg;

always @(posedge clk) begin
    if (en) begin
        f_loaded <= {f_loaded[0], 1'b1};
        f_x1_reg <= x;
        f_shift1_reg <= shift;
        f_spec_reg <= f_spec1;
        f_shift_reg <= f_shift1_reg;
    end
end

wire [SHIFT_WIDTH-1:0] f_shift1_hi = f_shift1_reg & ~SHIFT_WIDTH'((1 << FINE) - 1);
wire [XW-1:0] f_t1 = (XW'(f_x1_reg) << 1) >> f_shift1_hi;
// the specification, of the x and shift stage 1 took
wire [F_W-1:0] f_half1 = f_shift1_reg == 0 ? {F_W{1'b0}} : F_W'(1) << (f_shift1_reg - 1);
wire [F_W-1:0] f_rnd1 = (F_W'(f_x1_reg) + f_half1) >> f_shift1_reg;
wire [OUT_WIDTH-1:0] f_spec1 = |(f_rnd1 >> OUT_WIDTH) ? {OUT_WIDTH{1'b1}} : f_rnd1[OUT_WIDTH-1:0];

always @(*) begin
    if (f_loaded[0]) begin
        assert(t_reg == f_t1[TW-1:0] && t_hi_reg == |f_t1[XW-1:TW]
               && t_f_reg == FINE'(f_shift1_reg));                   // R0
    end
    if (f_loaded[1]) begin
        assert(out == f_spec_reg);                                   // R1
    end
end

always @(*) begin
    cover(f_loaded[1] && hi_reg && !(|v[TW-1:OUT_WIDTH]));
    cover(f_loaded[1] && !hi_reg && |v[TW-1:OUT_WIDTH]);
    cover(f_loaded[1] && !hi_reg && v[TW-1:OUT_WIDTH] == 1 && v[OUT_WIDTH-1:0] == 0);  // exactly 2^OUT_WIDTH
    cover(f_loaded[1] && f_shift_reg == 0 && out != 0 && out != {OUT_WIDTH{1'b1}});
    cover(f_loaded[1] && !sat && f_reg == FINE'((1 << FINE) - 1) && f_shift_reg >= SHIFT_WIDTH'(1 << FINE)
          && out != 0 && out != {OUT_WIDTH{1'b1}});
end
