// Formal properties of the core's stream ports (rtl/kmem_core.v), included at the end of the module
// under `ifdef FORMAL_KMEM_CORE (the module is then the top of formal/kmem_core.sby). They are the
// promises that formal/kmem_core_abs.v, the core's stand-in in the sequencer's proof, makes for
// the real core: with them shown here, what formal/kmem_top.sby proves of kmem_top holds with the
// real core in its place.
//
// Assumed (what the sequencer's proof shows kmem_top does: C1 and S7 of formal/kmem_top_props.vh):
// reset in the first cycle, free after; from the first point of a pass taken to its last
// statistics word taken 1 <= k_active <= K_MAX, the settings hold and no parameter is written; no
// parameter written in a cycle a point is offered (the K records come before the first point).
// Points and parameters otherwise free (points may be offered while the block goes out), the sink
// free.
// Asserted:
//   K1 after a reset cycle m_axis_tvalid is low; m_axis_tvalid, once high, stays high with
//      tdata/tlast stable until the transfer;
//   K2 no statistics word before the pass's tlast point is taken;
//   K3 the block: exactly (k_active + 1) * 8 words, tlast on the last and only there;
//   K4 the trailer's points word equals the points the core took in the pass (counted here from
//      its input handshakes): no point lost or duplicated on the way through CalProb, the point
//      FIFO, AllocateResp and CollectStat, and none left behind for the next pass;
//   K5 one point per clock: outside the block phase the core never refuses a point (s_axis_tready
//      high), whatever the sink does (the sink can only stall the block); in the block phase it
//      takes none (the next pass's points wait for the block);
//   K6 CalProb's header contracts (asserted in rtl/calprob.v under this job's define): no
//      parameter written while a point is in CalProb's pipeline or entering it, and each delayed
//      A written before any point has passed the stage that reads it;
//   K7 the free-running pipeline's premise (rtl/kmem_core.v header): CollectStat can take every
//      responsibility word in the cycle AllocateResp presents it.
// Covers: a whole pass of two points, its block out with a stall on the output; a point taken in
// the cycle after the block's last word; a point taken in the cycle after a parameter write (the
// case K6's A rule is about).

reg f_past_valid = 1'b0;
always @(posedge clk) f_past_valid <= 1'b1;

wire f_s_hs = s_axis_tvalid && s_axis_tready;
wire f_m_hs = m_axis_tvalid && m_axis_tready;
wire f_finish = f_m_hs && m_axis_tlast;

reg f_in_pass = 1'b0;      // from the first point taken to the last word taken
reg f_out_phase = 1'b0;    // the tlast point taken, the block not yet out
reg [KW+18:0] f_settings_reg = 0;
reg [7:0] f_points = 8'd0;
reg [KW+3:0] f_words = 0;  // words of the block taken so far
wire [KW+18:0] f_settings = {alg, k_active, g_shift, a_shift, km_shift};
wire [KW+3:0] f_last_word = {1'b0, k_active, 3'b111};

always @(posedge clk) begin
    f_settings_reg <= f_settings;
    if (f_s_hs) begin
        f_in_pass <= 1'b1;
        f_points <= f_points + 1'b1;
        if (s_axis_tlast) begin
            f_out_phase <= 1'b1;
        end
    end
    if (f_m_hs) begin
        f_words <= f_words + 1'b1;
    end
    if (f_finish || rst) begin
        f_in_pass <= 1'b0;
        f_out_phase <= 1'b0;
        f_points <= 8'd0;
        f_words <= 0;
    end
end

always @(*) begin
    if (!f_past_valid) begin
        assume(rst);
    end
    if (f_in_pass || f_s_hs) begin
        assume(k_active != {KW{1'b0}} && k_active <= KW'(K_MAX));
    end
    if (f_past_valid && f_in_pass && !rst) begin
        assume(f_settings == f_settings_reg);
        assume(!param_wr_en);
    end
    if (param_wr_en) begin
        assume(!s_axis_tvalid);
    end
end

always @(posedge clk) begin
    if (f_past_valid) begin
        if ($past(rst)) begin
            assert(!m_axis_tvalid);                                              // K1
        end else if (!rst && $past(m_axis_tvalid && !m_axis_tready)) begin
            assert(m_axis_tvalid);                                               // K1
            assert(m_axis_tdata == $past(m_axis_tdata));
            assert(m_axis_tlast == $past(m_axis_tlast));
        end
    end
end

always @(*) begin
    if (f_past_valid && !rst) begin
        assert(f_out_phase || !m_axis_tvalid);                                   // K2
        assert(f_out_phase || s_axis_tready);                                    // K5
        assert(!f_out_phase || !s_axis_tready);
        assert(!ar_valid || cs_r_ready);                                         // K7
        if (m_axis_tvalid) begin
            assert(f_words <= f_last_word);                                      // K3
            assert(m_axis_tlast == (f_words == f_last_word));
            if (f_words == f_last_word - 3'd6) begin                             // K4
                assert(m_axis_tdata == 64'(f_points));
            end
        end
    end
end

always @(posedge clk) begin
    if (f_past_valid && !rst && !$past(rst)) begin
        cover(f_finish && f_points == 8'd2 && $past(m_axis_tvalid && !m_axis_tready));
        cover($past(f_finish) && f_s_hs);
        cover($past(param_wr_en) && f_s_hs);
    end
end
