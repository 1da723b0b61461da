// Formal properties of rtl/point_unpack.v (GetData's beat-to-point converter), included at the
// end of the module under `ifdef FORMAL_POINT_UNPACK (the module is then the top of the proof;
// formal/point_unpack.sby).
//
// Assumed (the beat source and the driver): reset in the first cycle, free after; s_axis_tvalid
// held with s_axis_tdata stable until s_axis_tready; start loads n >= 1 (the header's rule).
// Asserted:
//   U1 no m_axis_tvalid in the cycle after a reset;
//   U2 m_axis_tvalid held with m_axis_tdata and m_axis_tlast stable until m_axis_tready;
//   U3 no point lost or duplicated, and each the right one: for an arbitrary point index f_idx of
//      the transfer, the f_idx-th point out is lane f_idx mod PPB of beat f_idx / PPB, its x, y
//      and z the low BW_Z bits of the record's bytes 0, EB and 2 EB (docs/numerics.md section 9),
//      with TLAST exactly on the n-th; the points out never outnumber those taken, nor the
//      points taken n;
//   U4 a transfer ends (busy falls) only after n points out and ceil(n / PPB) beats taken.
// Covers: a transfer of more than one beat ending, a stalled output word, the tracked point out.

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
        assume(n != 0);
    end
end

(* anyconst *) reg [N_WIDTH-1:0] f_idx;

reg f_active = 1'b0;                 // a transfer was started and has not ended
reg [N_WIDTH-1:0] f_n = 0;           // its n
reg [N_WIDTH:0] f_taken = 0;         // points taken into the output register
reg [N_WIDTH:0] f_out = 0;           // points handed out
reg [N_WIDTH:0] f_beats = 0;         // beats taken
reg f_have = 1'b0;                   // the tracked point's record seen
reg [3*BW_Z-1:0] f_expect = 0;

wire f_start = start && !busy;
wire f_in_hs = s_axis_tvalid && s_axis_tready;
wire f_out_hs = m_axis_tvalid && m_axis_tready;
wire [N_WIDTH:0] f_idx_beat = (N_WIDTH+1)'(f_idx) / (N_WIDTH+1)'(PPB);
wire [N_WIDTH:0] f_idx_lane = (N_WIDTH+1)'(f_idx) % (N_WIDTH+1)'(PPB);
wire [RW-1:0] f_rec = s_axis_tdata[f_idx_lane * RW +: RW];
wire [RW-1:0] f_rec_d = f_in_data_d[f_idx_lane * RW +: RW];

always @(posedge clk) begin
    if (take) f_taken <= f_taken + 1'b1;
    if (f_out_hs) f_out <= f_out + 1'b1;
    if (f_in_hs) f_beats <= f_beats + 1'b1;
    // the tracked beat is the one presented while f_idx_beat beats have been taken
    if (f_active && !f_have && s_axis_tvalid && f_beats == f_idx_beat && f_idx < f_n) begin
        f_have <= 1'b1;
        f_expect <= {f_rec[2*8*EB +: BW_Z], f_rec[8*EB +: BW_Z], f_rec[0 +: BW_Z]};
    end
    if (f_active && !busy) begin
        f_active <= 1'b0;
    end
    if (f_start) begin
        f_active <= 1'b1;
        f_n <= n;
        f_taken <= 0;
        f_out <= 0;
        f_beats <= 0;
        f_have <= 1'b0;
    end
    if (rst) begin
        f_active <= 1'b0;
        f_taken <= 0;
        f_out <= 0;
        f_beats <= 0;
        f_have <= 1'b0;
    end
end

// the previous cycle's output, for U2
reg f_out_stall_d = 1'b0;
reg [3*BW_Z-1:0] f_out_data_d = 0;
reg f_out_last_d = 1'b0;
always @(posedge clk) begin
    f_out_stall_d <= m_axis_tvalid && !m_axis_tready;
    f_out_data_d <= m_axis_tdata;
    f_out_last_d <= m_axis_tlast;
end

always @(*) begin
    if (f_past_valid && f_rst_d) begin
        assert(!m_axis_tvalid);                                                          // U1
    end
    if (f_past_valid && !rst && !f_rst_d && f_out_stall_d) begin
        assert(m_axis_tvalid && m_axis_tdata == f_out_data_d && m_axis_tlast == f_out_last_d);  // U2
    end
    if (f_past_valid && !rst) begin
        assert(left_nz_reg == (left_reg != 0) && left_one_reg == (left_reg == 1));  // the count's flags
    end
    if (f_past_valid && !rst && f_active) begin
        // U3: the books (also what makes the induction close)
        assert(f_out + (N_WIDTH+1)'(m_valid_reg) == f_taken);
        assert(f_taken + (N_WIDTH+1)'(left_reg) == (N_WIDTH+1)'(f_n));
        assert(f_taken <= (N_WIDTH+1)'(f_n));
        assert((N_WIDTH+1)'(lane_reg) == (left_reg == 0 ? (N_WIDTH+1)'(0) : f_taken % (N_WIDTH+1)'(PPB)));
        // a beat is taken with its last lane, or with the transfer's last point
        assert(f_beats == (left_reg != 0 ? f_taken / (N_WIDTH+1)'(PPB)
                                         : (f_taken + (N_WIDTH+1)'(PPB) - 1) / (N_WIDTH+1)'(PPB)));
        if (m_axis_tvalid) begin
            assert(m_axis_tlast == (f_taken == (N_WIDTH+1)'(f_n)));
        end
        if (f_idx < f_n && (f_taken > (N_WIDTH+1)'(f_idx) || f_beats > f_idx_beat)) begin
            assert(f_have);
        end
        if (f_idx < f_n && f_have && f_beats == f_idx_beat) begin
            // the tracked beat is still presented, held since it was seen
            assert(f_in_stall_d && f_expect == {f_rec_d[2*8*EB +: BW_Z], f_rec_d[8*EB +: BW_Z], f_rec_d[0 +: BW_Z]});
        end
        if (f_idx < f_n && f_have && f_taken <= (N_WIDTH+1)'(f_idx)) begin
            assert(f_beats == f_idx_beat);
        end
        if (f_idx < f_n && m_axis_tvalid && f_out == (N_WIDTH+1)'(f_idx)) begin
            assert(m_axis_tdata == f_expect);                                            // U3
        end
        if (!busy) begin                                                                 // U4
            assert(f_out == (N_WIDTH+1)'(f_n) && f_beats == ((N_WIDTH+1)'(f_n) + (N_WIDTH+1)'(PPB) - 1)
                   / (N_WIDTH+1)'(PPB));
        end
    end
    if (f_past_valid && !rst && !f_active) begin
        assert(!busy);
    end
end

always @(posedge clk) begin
    if (f_past_valid && !rst && !f_rst_d) begin
        cover(f_active && !busy && f_beats > 1);
        cover(f_out_stall_d);
        cover(f_out_hs && f_out == (N_WIDTH+1)'(f_idx) && f_idx != 0);
    end
end
