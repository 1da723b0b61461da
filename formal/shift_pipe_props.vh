// Formal properties of a datapath pipeline with AXI4-Stream ports (calprob, recip_unit,
// allocate_resp): a chain of registers that a word passes one by one, each loading from the one
// before it (stage 0 from the input) when its enable says so, its data transformed on the way, a
// sideband (tlast, tuser) carried unchanged. Included inside the module under the module's own
// define (FORMAL_CALPROB, FORMAL_RECIP_UNIT, FORMAL_ALLOCATE_RESP); the module is then the top of
// the proof (formal/<module>.sby). The module declares, before the include:
//   localparam F_STAGES                    registers on the way, input side first; the last one is
//                                          the output register (its valid is m_axis_tvalid)
//   localparam F_TAG_W                     bits of the sideband tracked (carried unchanged)
//   localparam F_PAY_W                     bits of the output payload (tdata, tlast, tuser)
//   wire [F_STAGES-1:0] f_stage_valid      each stage holds a word
//   wire [F_STAGES-1:0] f_stage_load       stage i takes stage i - 1's word (stage 0: the input's)
//                                          on this edge, valid or not
//   wire [F_STAGES*F_TAG_W-1:0] f_stage_tag  each stage's sideband, stage i at [i*F_TAG_W +: F_TAG_W]
//   wire [F_TAG_W-1:0] f_in_tag            the input's sideband
//   wire [F_PAY_W-1:0] f_out_payload       the output's payload
//
// Assumed: reset in the first cycle, free after. Nothing of the source (its TVALID may fall
// without TREADY: the pipeline's rules hold for any source), nothing of the settings.
// Asserted:
//   Q1 after a reset cycle no stage holds a word (so m_axis_tvalid is low); m_axis_tvalid is the
//      last stage's valid and s_axis_tready is stage 0's load;
//   Q2 m_axis_tvalid, once high, stays high with the payload stable until the transfer (a stalled
//      word is never dropped or changed);
//   Q3 words in flight (accepted minus delivered, counted here) equal the stages holding a word,
//      never more than F_STAGES;
//   Q4 the tracked word: one input transfer, chosen by the solver (f_track, free), sits in stage
//      f_pos with its sideband, moves one stage on each load of the next, and leaves as the
//      output transfer after exactly the words that entered before it (the stages holding a word
//      ahead of it are the words owed before it): no word lost, duplicated or reordered, its
//      sideband unchanged (so a word leaves after exactly F_STAGES loads of the stages it passes:
//      the latency, counted in cycles that move it).
// Covers: the output stalled; every stage full; the tracked word delivered right after a stall;
// words taken and delivered in the same cycle.

(* anyseq *) reg f_track;

localparam F_PW = $clog2(F_STAGES + 1);

reg f_past_valid = 1'b0;
always @(posedge clk) f_past_valid <= 1'b1;

always @(*) begin
    if (!f_past_valid) begin
        assume(rst);
    end
end

wire f_s_hs = s_axis_tvalid && s_axis_tready;
wire f_m_hs = m_axis_tvalid && m_axis_tready;

// the stages holding a word: all of them, and those after stage f_pos (ahead of the tracked word)
function automatic [F_PW-1:0] f_count(input [F_STAGES-1:0] v, input integer from);
    integer i;
    begin
        f_count = {F_PW{1'b0}};
        for (i = 0; i < F_STAGES; i = i + 1) begin
            if (i >= from && v[i]) f_count = f_count + 1'b1;
        end
    end
endfunction

reg [7:0] f_in_flight = 8'd0;
reg f_tracking = 1'b0;
reg f_delivered = 1'b0;
reg [F_PW-1:0] f_pos = {F_PW{1'b0}};
reg [7:0] f_ahead = 8'd0;
reg [F_TAG_W-1:0] f_tracked = {F_TAG_W{1'b0}};

wire f_at_out = f_pos == F_PW'(F_STAGES - 1);
wire f_moves = !f_at_out && f_stage_load[f_at_out ? 0 : f_pos + 1'b1];

always @(posedge clk) begin
    f_in_flight <= f_in_flight + 8'(f_s_hs) - 8'(f_m_hs);
    if (f_tracking) begin
        if (f_at_out && f_m_hs) begin
            f_tracking <= 1'b0;
            f_delivered <= 1'b1;
        end
        if (f_moves) begin
            f_pos <= f_pos + 1'b1;
        end
        if (f_m_hs && f_ahead != 8'd0) begin
            f_ahead <= f_ahead - 1'b1;
        end
    end
    if (!f_tracking && !f_delivered && f_track && f_s_hs) begin
        f_tracking <= 1'b1;
        f_tracked <= f_in_tag;
        f_pos <= {F_PW{1'b0}};
        f_ahead <= f_in_flight - 8'(f_m_hs);  // the words before it, less one leaving now
    end
    if (rst) begin
        f_in_flight <= 8'd0;
        f_tracking <= 1'b0;
        f_delivered <= 1'b0;
    end
end

always @(posedge clk) begin
    if (f_past_valid) begin
        if ($past(rst)) begin
            assert(f_stage_valid == {F_STAGES{1'b0}});                          // Q1
        end else if (!rst && $past(m_axis_tvalid && !m_axis_tready)) begin
            assert(m_axis_tvalid);                                              // Q2
            assert(f_out_payload == $past(f_out_payload));
        end
    end
end

always @(*) begin
    if (f_past_valid && !rst) begin
        assert(m_axis_tvalid == f_stage_valid[F_STAGES-1]);                     // Q1
        assert(s_axis_tready == f_stage_load[0]);
        assert(f_in_flight == 8'(f_count(f_stage_valid, 0)));                   // Q3
        if (f_tracking) begin
            assert(f_pos < F_PW'(F_STAGES));                                    // Q4
            assert(f_stage_valid[f_pos]);
            assert(f_stage_tag[f_pos*F_TAG_W +: F_TAG_W] == f_tracked);
            assert(f_ahead == 8'(f_count(f_stage_valid, f_pos + 1)));
        end
    end
end

always @(posedge clk) begin
    if (f_past_valid && !rst && !$past(rst)) begin
        cover(m_axis_tvalid && !m_axis_tready);
        cover(f_stage_valid == {F_STAGES{1'b1}});
        cover(f_tracking && f_at_out && f_m_hs && $past(m_axis_tvalid && !m_axis_tready));
        cover(f_s_hs && f_m_hs);
    end
end
