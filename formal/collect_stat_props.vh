// Formal properties of CollectStat's stream ports (rtl/collect_stat.v), included at the end of the
// module under `ifdef FORMAL_COLLECT_STAT (the module is then the top of formal/collect_stat.sby).
//
// Assumed: reset in the first cycle, free after; from the first point of a pass taken to its last
// statistics word taken, 1 <= k_active <= K_MAX and stable (the core's contract, which the
// sequencer's proof shows kmem_top keeps: C1 and S8); free between passes. Nothing of the two sources (either TVALID may
// fall without TREADY) or of the sink.
// Asserted:
//   J1 the join: a responsibility word is taken exactly when a point is (the two streams stay
//      paired word for word);
//   J2 after a reset cycle m_axis_tvalid is low; m_axis_tvalid, once high, stays high with
//      tdata/tlast stable until the transfer;
//   J3 the phases: no statistics word before the pass's tlast point is taken, and no point taken
//      from then until the block's last word is taken;
//   J4 the block: words leave in order, exactly (k_active + 1) * 8 of them, tlast on the last and
//      only there;
//   J5 its trailer: the dropped word equals the points taken with tuser set and the points word
//      the points taken, both counted here from the handshakes (modulo 2^CNT_WIDTH), the trailer's
//      other six words and word 7 of every record zero;
//   J6 the accumulators are cleared (last word taken) only with no point in the accumulation
//      pipeline (the header's clear contract, a simulation $fatal elsewhere), and the first word
//      is presented only once it has drained;
//   J7 the readout's registered decode (rec0_reg, trailer_reg, left_reg, left1_reg, fsel_reg,
//      tsel_reg, done_reg) equals the decode of idx_reg, the index of the next word, throughout the readout,
//      and armed_reg is readout_reg && pipe_reg == 0 && !done_reg in every cycle
//      (an invariant the induction needs, and the reason the words can be checked through idx_reg).
// Covers: a whole block out with a stall on the output; a block of k_active < K_MAX records; a
// trailer counting three points, one dropped; a point taken in the cycle after the last word.

reg f_past_valid = 1'b0;
always @(posedge clk) f_past_valid <= 1'b1;

wire f_r_hs = s_r_axis_tvalid && s_r_axis_tready;
wire f_z_hs = s_z_axis_tvalid && s_z_axis_tready;
wire f_m_hs = m_axis_tvalid && m_axis_tready;

reg f_in_pass = 1'b0;      // from the first point taken to the last word taken
reg f_out_phase = 1'b0;    // the tlast point taken, the block not yet out
reg [KW-1:0] f_k_reg = {KW{1'b0}};
reg [CNT_WIDTH-1:0] f_points = {CNT_WIDTH{1'b0}};
reg [CNT_WIDTH-1:0] f_dropped = {CNT_WIDTH{1'b0}};
reg [IW-1:0] f_words = {IW{1'b0}};  // words of the block taken so far
wire f_finish = f_m_hs && m_axis_tlast;

always @(posedge clk) begin
    f_k_reg <= k_active;
    if (f_r_hs) begin
        f_in_pass <= 1'b1;
        f_points <= f_points + 1'b1;
        f_dropped <= f_dropped + CNT_WIDTH'(s_r_axis_tuser);
        if (s_r_axis_tlast) begin
            f_out_phase <= 1'b1;
        end
    end
    if (f_m_hs) begin
        f_words <= f_words + 1'b1;
    end
    if (f_finish) begin
        f_in_pass <= 1'b0;
        f_out_phase <= 1'b0;
        f_points <= {CNT_WIDTH{1'b0}};
        f_dropped <= {CNT_WIDTH{1'b0}};
        f_words <= {IW{1'b0}};
    end
    if (rst) begin
        f_in_pass <= 1'b0;
        f_out_phase <= 1'b0;
        f_points <= {CNT_WIDTH{1'b0}};
        f_dropped <= {CNT_WIDTH{1'b0}};
        f_words <= {IW{1'b0}};
    end
end

always @(*) begin
    if (!f_past_valid) begin
        assume(rst);
    end
    if (f_in_pass || f_r_hs) begin
        assume(k_active != {KW{1'b0}} && k_active <= KW'(K_MAX));
    end
    if (f_past_valid && f_in_pass && !rst) begin
        assume(k_active == f_k_reg);
    end
end

// the block's last word, the index of the word in the output register, and the trailer's first
wire [IW-1:0] last_idx = {1'b0, k_active, 3'b111};  // (k_active + 1) * 8 - 1
wire [IW-1:0] f_out_idx = idx_reg - 1'b1;
wire [IW-1:0] f_trailer = {1'b0, k_active, 3'b000};

always @(posedge clk) begin
    if (f_past_valid) begin
        if ($past(rst)) begin
            assert(!m_axis_tvalid);                                              // J2
        end else if (!rst && $past(m_axis_tvalid && !m_axis_tready)) begin
            assert(m_axis_tvalid);                                               // J2
            assert(m_axis_tdata == $past(m_axis_tdata));
            assert(m_axis_tlast == $past(m_axis_tlast));
        end
    end
end

always @(*) begin
    if (f_past_valid && !rst) begin
        assert(f_r_hs == f_z_hs);                                                // J1
        assert(readout_reg == f_out_phase);                                      // J3
        assert(armed_reg == (readout_reg && pipe_reg == 5'd0 && !done_reg));     // J7
        assert(f_out_phase || !m_axis_tvalid);
        assert(!f_out_phase || (!s_r_axis_tready && !s_z_axis_tready));
        assert(f_in_pass || !f_out_phase);
        assert(points_reg == f_points);                                          // J5
        assert(dropped_reg == f_dropped);
        if (f_out_phase) begin                                                   // J4
            assert(idx_reg == f_words + IW'(m_valid_reg));
            assert(idx_reg <= last_idx + 1'b1);
            assert(idx_reg != last_idx + 1'b1 || m_valid_reg);
            assert(done_reg == (idx_reg > last_idx));                           // J7
            if (!done_reg) begin
                assert(rec0_reg == (rec == {KW{1'b0}}));
                assert(trailer_reg == (rec == k_active));
                assert(left_reg == k_active - rec);
                assert(left1_reg == (left_reg == KW'(1)));
                assert(fsel_reg == (rec != k_active && field != 3'd7 ? 7'd1 << field : 7'd0));
                assert(tsel_reg == (rec == k_active && field < 3'd2 ? 2'd1 << field : 2'd0));
            end
        end else begin
            assert(f_words == {IW{1'b0}});
        end
        if (m_axis_tvalid) begin
            assert(m_axis_tlast == (f_out_idx == last_idx));                     // J4
            if (f_out_idx == f_trailer) begin                                    // J5
                assert(m_axis_tdata == 64'(f_dropped));
            end else if (f_out_idx == f_trailer + 1'b1) begin
                assert(m_axis_tdata == 64'(f_points));
            end else if (f_out_idx > f_trailer || f_out_idx[2:0] == 3'd7) begin
                assert(m_axis_tdata == 64'd0);
            end
        end
        if (finish || emit) begin
            assert(pipe_reg == 5'd0);                                            // J6
        end
    end
end

always @(posedge clk) begin
    if (f_past_valid && !rst && !$past(rst)) begin
        cover(f_finish && $past(m_axis_tvalid && !m_axis_tready));
        cover(f_finish && k_active < KW'(K_MAX));
        cover(m_axis_tvalid && f_out_idx == f_trailer + 1'b1 && f_points == 3 && f_dropped == 1);
        cover($past(f_finish) && f_r_hs);
    end
end
