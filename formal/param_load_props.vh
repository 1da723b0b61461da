// Formal properties of rtl/param_load.v (the parameter block's beats to the core's parameter
// write port), included at the end of the module under `ifdef FORMAL_PARAM_LOAD (the module is
// then the top of the proof; formal/param_load.sby).
//
// Assumed (the beat source and the driver): reset in the first cycle, free after; s_axis_tvalid
// held with s_axis_tdata stable until s_axis_tready; start loads 1 <= k <= K_MAX (the header's rule).
// Asserted:
//   P1 no parameter write in the cycle after a reset;
//   P2 no record lost or duplicated, and each the right one: for an arbitrary component index
//      f_idx < k, the f_idx-th write is to component f_idx, with the record in lane f_idx mod RPB
//      of beat f_idx / RPB (mu, rstd and w the low bits of elements 0-2, 3-5 and 6: docs/numerics.md
//      section 9); the writes never outnumber the records taken, nor the records taken k;
//   P3 a load ends (busy falls) only after k writes and ceil(k / RPB) beats taken.
// Covers: a load of more than one beat ending, the tracked write of a component other than 0.

reg f_past_valid = 1'b0;
always @(posedge clk) f_past_valid <= 1'b1;

reg f_rst_d = 1'b1, f_in_stall_d = 1'b0;
reg [DATA_WIDTH-1:0] f_in_data_d = 0;
always @(posedge clk) begin
    f_rst_d <= rst;
    f_in_stall_d <= s_axis_tvalid && !s_axis_tready;
    f_in_data_d <= s_axis_tdata;
end

always @(*) begin
    if (!f_past_valid) begin
        assume(rst);
    end
    if (f_past_valid && !rst && !f_rst_d && f_in_stall_d) begin
        assume(s_axis_tvalid && s_axis_tdata == f_in_data_d);
    end
    if (start && !busy) begin
        assume(k != 0 && k <= KW'(K_MAX));
    end
end

localparam FW = KW + 1;
(* anyconst *) reg [KW-1:0] f_idx;

reg f_active = 1'b0;
reg [KW-1:0] f_k = 0;
reg [FW-1:0] f_taken = 0;            // records taken
reg [FW-1:0] f_wr = 0;               // writes issued
reg [FW-1:0] f_beats = 0;            // beats taken
reg f_have = 1'b0;
reg [RW-1:0] f_expect = 0;           // the tracked record

wire f_start = start && !busy;
wire f_in_hs = s_axis_tvalid && s_axis_tready;
wire [FW-1:0] f_idx_beat = FW'(f_idx) / FW'(RPB);
wire [FW-1:0] f_idx_lane = FW'(f_idx) % FW'(RPB);
wire [RW-1:0] f_rec = s_axis_tdata[f_idx_lane * RW +: RW];
wire [RW-1:0] f_rec_d = f_in_data_d[f_idx_lane * RW +: RW];

always @(posedge clk) begin
    if (take) f_taken <= f_taken + 1'b1;
    if (param_wr_en) f_wr <= f_wr + 1'b1;
    if (f_in_hs) f_beats <= f_beats + 1'b1;
    if (f_active && !f_have && s_axis_tvalid && f_beats == f_idx_beat && f_idx < f_k) begin
        f_have <= 1'b1;
        f_expect <= f_rec;
    end
    if (f_active && !busy) begin
        f_active <= 1'b0;
    end
    if (f_start) begin
        f_active <= 1'b1;
        f_k <= k;
        f_taken <= 0;
        f_wr <= 0;
        f_beats <= 0;
        f_have <= 1'b0;
    end
    if (rst) begin
        f_active <= 1'b0;
        f_taken <= 0;
        f_wr <= 0;
        f_beats <= 0;
        f_have <= 1'b0;
    end
end

always @(*) begin
    if (f_past_valid && f_rst_d) begin
        assert(!param_wr_en);                                                            // P1
    end
    if (f_past_valid && !rst && f_active) begin
        // P2: the books (also what makes the induction close)
        assert(f_wr + FW'(wr_en_reg) == f_taken);
        assert(f_taken + FW'(left_reg) == FW'(f_k));
        assert(left_nz_reg == (left_reg != 0) && left_one_reg == (left_reg == 1));  // the registered flags
        assert(FW'(idx_reg) == f_taken);  // idx_reg does not wrap at this job's K_MAX = 5 (KIW = 3)
        assert(FW'(lane_reg) == (left_reg == 0 ? FW'(0) : f_taken % FW'(RPB)));
        assert(f_beats == (left_reg != 0 ? f_taken / FW'(RPB) : (f_taken + FW'(RPB) - 1) / FW'(RPB)));
        if (param_wr_en) begin
            assert(FW'(param_wr_k) == f_wr);
        end
        if (f_idx < f_k && (f_taken > FW'(f_idx) || f_beats > f_idx_beat)) begin
            assert(f_have);
        end
        if (f_idx < f_k && f_have && f_beats == f_idx_beat) begin
            assert(f_in_stall_d && f_expect == f_rec_d);
        end
        if (f_idx < f_k && f_have && f_taken <= FW'(f_idx)) begin
            assert(f_beats == f_idx_beat);
        end
        if (f_idx < f_k && param_wr_en && f_wr == FW'(f_idx)) begin                      // P2
            assert(param_wr_k == KIW'(f_idx));
            assert(param_wr_mu == {f_expect[2*EW +: BW_MU], f_expect[EW +: BW_MU], f_expect[0 +: BW_MU]});
            assert(param_wr_rstd == {f_expect[5*EW +: BW_RSTD], f_expect[4*EW +: BW_RSTD], f_expect[3*EW +: BW_RSTD]});
            assert(param_wr_w == f_expect[6*EW +: BW_PI]);
        end
        if (!busy) begin                                                                 // P3
            assert(f_wr == FW'(f_k) && f_beats == (FW'(f_k) + FW'(RPB) - 1) / FW'(RPB));
        end
    end
    if (f_past_valid && !rst && !f_active) begin
        assert(!busy);
    end
end

always @(posedge clk) begin
    if (f_past_valid && !rst && !f_rst_d) begin
        cover(f_active && !busy && f_beats > 1);
        cover(param_wr_en && f_wr == FW'(f_idx) && f_idx != 0);
    end
end
