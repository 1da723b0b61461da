// Formal properties of an AXI4-Stream pipe (axis_fifo, axis_register), included
// inside the module under `ifdef FORMAL_AXIS_PIPE (the module is then the top of
// the proof; formal/axis_*.sby). The module declares, before the include:
//   localparam F_CAPACITY            words it can hold
//   wire [7:0] f_occupancy           words it holds now (from its own state)
//   wire [DATA_WIDTH:0] f_queue_word {tlast, tdata} of the word f_ahead places
//                                    from the output (0 = the output register),
//                                    assigned after the include
//
// Assumed (the source, AXI4-Stream rules): tvalid, once high, stays high with
// tdata and tlast stable until the transfer; reset in the first cycle, free after.
// Asserted:
//   A1 after a reset cycle m_axis_tvalid is low;
//   A2 m_axis_tvalid, once high, stays high with tdata/tlast stable until the
//      transfer (a stalled word is never dropped or changed);
//   A3 words in flight (accepted minus delivered, counted here) equal the
//      module's own occupancy and never exceed F_CAPACITY; tvalid implies one;
//   A4 the tracked word: one word, chosen by the solver (f_track, free), leaves
//      after exactly the words that entered before it, with its tdata and tlast
//      (no word lost, duplicated, reordered or changed); while inside it sits
//      f_ahead places from the output.
// Covers: the output stalled, the pipe full, the tracked word delivered right
// after a stall, transfers on both sides in two cycles running.

(* anyseq *) reg f_track;

reg f_past_valid = 1'b0;
always @(posedge clk) f_past_valid <= 1'b1;

wire f_s_hs = s_axis_tvalid && s_axis_tready;
wire f_m_hs = m_axis_tvalid && m_axis_tready;

always @(*) begin
    if (!f_past_valid) begin
        assume(rst);
    end
end

always @(posedge clk) begin
    if (f_past_valid && !$past(rst) && $past(s_axis_tvalid && !s_axis_tready) && !rst) begin
        assume(s_axis_tvalid);
        assume(s_axis_tdata == $past(s_axis_tdata));
        assume(s_axis_tlast == $past(s_axis_tlast));
    end
end

reg [7:0] f_in_flight = 8'd0;
reg f_tracking = 1'b0;
reg f_delivered = 1'b0;
reg [7:0] f_ahead = 8'd0;
reg [DATA_WIDTH:0] f_tracked = {DATA_WIDTH+1{1'b0}};

always @(posedge clk) begin
    f_in_flight <= f_in_flight + f_s_hs - f_m_hs;
    if (f_tracking && f_m_hs) begin
        if (f_ahead == 8'd0) begin
            f_tracking <= 1'b0;
            f_delivered <= 1'b1;
        end else begin
            f_ahead <= f_ahead - 1'b1;
        end
    end
    if (!f_tracking && !f_delivered && f_track && f_s_hs) begin
        f_tracking <= 1'b1;
        f_tracked <= {s_axis_tlast, s_axis_tdata};
        f_ahead <= f_in_flight - f_m_hs;  // the words before it, less one leaving now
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
            assert(!m_axis_tvalid);                                       // A1
        end else if (!rst && $past(m_axis_tvalid && !m_axis_tready)) begin
            assert(m_axis_tvalid);                                        // A2
            assert(m_axis_tdata == $past(m_axis_tdata));
            assert(m_axis_tlast == $past(m_axis_tlast));
        end
    end
end

always @(*) begin
    if (f_past_valid && !rst) begin
        assert(f_in_flight == f_occupancy);                               // A3
        assert(f_in_flight <= F_CAPACITY);
        assert(!m_axis_tvalid || f_in_flight != 8'd0);
        if (f_tracking) begin
            assert(f_ahead < f_in_flight);                                // A4
            assert(f_queue_word == f_tracked);
        end
    end
end

always @(posedge clk) begin
    if (f_past_valid && !rst && !$past(rst)) begin
        cover(m_axis_tvalid && !m_axis_tready);
        cover(f_in_flight == F_CAPACITY);
        cover(f_tracking && f_ahead == 8'd0 && f_m_hs && $past(m_axis_tvalid && !m_axis_tready));
        cover($past(f_s_hs && f_m_hs) && f_s_hs && f_m_hs);
    end
end
