// Formal properties of stat_writer, the AXI4 write master (formal/stat_writer.sby),
// included at the end of the module under `ifdef FORMAL_STAT_WRITER.
//
// Assumed: the slave answers one B per burst and only for a burst whose AW and whose last W
// beat it has taken (AXI4 A3.3.1); AWREADY, WREADY, BRESP are free (BREADY is always high).
// The word stream holds TVALID with TDATA stable until TREADY. A start (honoured only while
// idle) names a beat-aligned block that does not wrap the address space; start and the block
// are otherwise free. Reset in the first cycle, free after.
// Asserted:
//   W1 after a reset cycle AWVALID and WVALID are low; AWVALID, once high, stays high with
//      AWADDR/AWLEN stable until AWREADY; WVALID likewise with WDATA/WLAST;
//   W2 every burst is legal: INCR, full-width beats with full strobes, 1 .. MAX_BURST_LEN beats,
//      never across a 4 KiB boundary;
//   W3 every burst lies inside the block, the bursts are contiguous from its start, and the AW
//      beats never exceed the block's; a transfer that ends requested all of them;
//   W4 the W channel steps through the same burst sequence: WLAST on exactly the beat that ends
//      the burst the AW rule gives for that address and beats left, the W beats never exceed
//      the block's, and every W beat is announced by no more than the block's bursts;
//   W5 tracked word: the word taken n-th (n chosen by the solver) leaves in beat n / WPB, lane
//      n % WPB, unchanged (nothing lost, duplicated, reordered or altered);
//   W6 busy is high while a response is owed (a burst issued on AW and not answered) and the
//      transfer ends with every burst answered; an error response sets err, which stays set
//      until the next start.
// Covers: two bursts outstanding, a burst split at 4 KiB, a block ended with an error response,
// the skid holding the first beat of the next burst, a tracked word waiting in the skid,
// W ahead of AW.

reg f_past_valid = 1'b0;
always @(posedge clk) f_past_valid <= 1'b1;

always @(*) begin
    if (!f_past_valid) begin
        assume(rst);
    end
end

wire f_aw_hs = m_axi_awvalid && m_axi_awready;
wire f_w_hs = m_axi_wvalid && m_axi_wready;
wire f_b_hs = m_axi_bvalid && m_axi_bready;
wire f_start = start && !busy;
wire [ADDR_WIDTH:0] f_aw_bytes = (ADDR_WIDTH+1)'(m_axi_awlen + 1) << BSH;

// the transfer and what each channel has done in it
reg [ADDR_WIDTH:0] f_base = 0, f_end = 0, f_aw_next = 0, f_w_next = 0;
reg [LEN_WIDTH-1:0] f_beats = 0;
reg [LEN_WIDTH:0] f_aw_sent = 0;       // AW beats handshaken
reg [LEN_WIDTH:0] f_w_sent = 0;        // W beats handshaken
reg [LEN_WIDTH:0] f_aw_bursts = 0, f_w_bursts = 0, f_b_seen = 0;
reg [LEN_WIDTH:0] f_w_left_burst = 0;  // beats left of the block when the current W burst began
reg [ADDR_WIDTH:0] f_w_burst_addr = 0; // its address
reg [8:0] f_w_in_burst = 0;            // W beats of the current burst so far
reg [LEN_WIDTH+LW:0] f_words = 0;      // words taken
reg f_err_seen = 1'b0;
reg f_active = 1'b0;

always @(*) begin
    if (f_past_valid && !rst) begin
        if (start) begin
            assume((addr & ADDR_WIDTH'((1 << BSH) - 1)) == 0);
            assume({1'b0, addr} + ((ADDR_WIDTH+1)'(beats) << BSH) <= (ADDR_WIDTH+1)'(1) << ADDR_WIDTH);
        end
        // one response per burst, only after its AW and its last W beat
        if (m_axi_bvalid) begin
            assume(f_b_seen < f_aw_bursts && f_b_seen < f_w_bursts);
        end
    end
end

always @(posedge clk) begin
    if (f_past_valid && !$past(rst) && !rst && $past(s_axis_tvalid && !s_axis_tready)) begin
        assume(s_axis_tvalid && s_axis_tdata == $past(s_axis_tdata));
    end
end

// the tracked word
(* anyconst *) reg [LEN_WIDTH+LW-1:0] f_idx;
reg [63:0] f_word = 0;
reg f_word_in = 1'b0, f_word_out = 1'b0;
wire [LEN_WIDTH+LW:0] f_beat_of_idx = (LEN_WIDTH+LW+1)'(f_idx) >> (WPB > 1 ? LW : 0);
wire [LW-1:0] f_lane_of_idx = WPB > 1 ? LW'(f_idx) : {LW{1'b0}};

always @(posedge clk) begin
    if (f_aw_hs) begin
        f_aw_sent <= f_aw_sent + (LEN_WIDTH+1)'(m_axi_awlen) + 1'b1;
        f_aw_next <= f_aw_next + f_aw_bytes;
        f_aw_bursts <= f_aw_bursts + 1'b1;
    end
    if (f_w_hs) begin
        f_w_sent <= f_w_sent + 1'b1;
        f_w_next <= f_w_next + (ADDR_WIDTH+1)'(BYTES);
        f_w_in_burst <= m_axi_wlast ? 9'd0 : f_w_in_burst + 1'b1;
        if (m_axi_wlast) begin
            f_w_bursts <= f_w_bursts + 1'b1;
            f_w_left_burst <= f_w_left_burst - (LEN_WIDTH+1)'(f_w_in_burst + 1'b1);
            f_w_burst_addr <= f_w_next + (ADDR_WIDTH+1)'(BYTES);
        end
    end
    if (f_b_hs) begin
        f_b_seen <= f_b_seen + 1'b1;
        if (m_axi_bresp[1]) begin
            f_err_seen <= 1'b1;
        end
    end
    if (take) begin
        f_words <= f_words + 1'b1;
        if (f_words == (LEN_WIDTH+LW+1)'(f_idx)) begin
            f_word <= s_axis_tdata;
            f_word_in <= 1'b1;
        end
    end
    if (f_w_hs && (LEN_WIDTH+LW+1)'(f_w_sent) == f_beat_of_idx && f_word_in) begin
        f_word_out <= 1'b1;
    end
    if (f_active && !busy) begin
        f_active <= 1'b0;
    end
    if (f_start) begin
        f_base <= {1'b0, addr};
        f_end <= {1'b0, addr} + ((ADDR_WIDTH+1)'(beats) << BSH);
        f_aw_next <= {1'b0, addr};
        f_w_next <= {1'b0, addr};
        f_w_burst_addr <= {1'b0, addr};
        f_w_left_burst <= (LEN_WIDTH+1)'(beats);
        f_beats <= beats;
        f_aw_sent <= 0;
        f_w_sent <= 0;
        f_aw_bursts <= 0;
        f_w_bursts <= 0;
        f_b_seen <= 0;
        f_w_in_burst <= 0;
        f_words <= 0;
        f_word_in <= 1'b0;
        f_word_out <= 1'b0;
        f_err_seen <= 1'b0;
        f_active <= 1'b1;
    end
    if (rst) begin
        f_base <= 0;
        f_end <= 0;
        f_aw_next <= 0;
        f_w_next <= 0;
        f_w_burst_addr <= 0;
        f_w_left_burst <= 0;
        f_beats <= 0;
        f_aw_sent <= 0;
        f_w_sent <= 0;
        f_aw_bursts <= 0;
        f_w_bursts <= 0;
        f_b_seen <= 0;
        f_w_in_burst <= 0;
        f_words <= 0;
        f_word_in <= 1'b0;
        f_word_out <= 1'b0;
        f_err_seen <= 1'b0;
        f_active <= 1'b0;
    end
end

// the burst the AW rule gives for the current W burst
wire [BLW-1:0] f_w_expect = burst_len(f_w_burst_addr[11:BSH], LEN_WIDTH'(f_w_left_burst));

always @(posedge clk) begin
    if (f_past_valid) begin
        if ($past(rst)) begin
            assert(!m_axi_awvalid && !m_axi_wvalid);                                      // W1
        end else if (!rst) begin
            if ($past(m_axi_awvalid && !m_axi_awready)) begin
                assert(m_axi_awvalid && m_axi_awaddr == $past(m_axi_awaddr) && m_axi_awlen == $past(m_axi_awlen));
            end
            if ($past(m_axi_wvalid && !m_axi_wready)) begin
                assert(m_axi_wvalid && m_axi_wdata == $past(m_axi_wdata) && m_axi_wlast == $past(m_axi_wlast));
            end
            if ($past(f_active && !busy)) begin                                            // W3, W4
                assert($past(f_aw_sent) == (LEN_WIDTH+1)'($past(f_beats)));
                assert($past(f_w_sent) == (LEN_WIDTH+1)'($past(f_beats)));
                assert($past(f_b_seen) == $past(f_aw_bursts));
            end
            if ($past(f_err_seen) && !$past(f_start)) begin
                assert(err);                                                               // W6
            end
        end
    end
end

always @(*) begin
    if (f_past_valid && !rst) begin
        if (m_axi_awvalid) begin                                                           // W2, W3
            assert(m_axi_awburst == 2'b01 && m_axi_awsize == 3'(BSH));
            assert(32'(m_axi_awlen) + 1 <= MAX_BURST_LEN);
            assert(13'(m_axi_awaddr[11:0]) + 13'(f_aw_bytes) <= 13'h1000);
            assert({1'b0, m_axi_awaddr} == f_aw_next);
            assert({1'b0, m_axi_awaddr} >= f_base && {1'b0, m_axi_awaddr} + f_aw_bytes <= f_end);
            assert(f_aw_sent + (LEN_WIDTH+1)'(m_axi_awlen) + 1'b1 <= (LEN_WIDTH+1)'(f_beats));
        end
        if (m_axi_wvalid) begin                                                            // W4
            assert(m_axi_wstrb == {BYTES{1'b1}});
            assert(f_w_sent < (LEN_WIDTH+1)'(f_beats));
            assert(m_axi_wlast == (f_w_in_burst + 1'b1 == 9'(f_w_expect)));
            assert(f_w_next >= f_base && f_w_next + (ADDR_WIDTH+1)'(BYTES) <= f_end);
        end
        assert(f_aw_sent <= (LEN_WIDTH+1)'(f_beats) && f_w_sent <= (LEN_WIDTH+1)'(f_beats));
        assert(f_words <= (LEN_WIDTH+LW+1)'(f_beats) << (WPB > 1 ? LW : 0));
        if (f_b_seen != f_aw_bursts + (LEN_WIDTH+1)'(m_axi_awvalid)) begin
            assert(busy);                                                                  // W6
        end
        // W5: the tracked word leaves in its beat and lane, unchanged
        if (m_axi_wvalid && (LEN_WIDTH+LW+1)'(f_w_sent) == f_beat_of_idx) begin
            assert(f_word_in);
            assert(m_axi_wdata[64 * f_lane_of_idx +: 64] == f_word);
        end
        if (f_word_out) begin
            assert(f_word_in);
        end
    end
end

// the engine's own state agrees with what the bus has seen (these close the induction)
wire [LEN_WIDTH:0] f_aw_issued = f_aw_bursts + (LEN_WIDTH+1)'(m_axi_awvalid);
wire f_w_started = m_axi_wvalid || f_w_in_burst != 0;
// beats emitted and not yet on the bus: the output register's and the skid's (the skid holds one
// only behind a stalled output beat)
wire [LEN_WIDTH:0] f_w_held = (LEN_WIDTH+1)'(m_axi_wvalid) + (LEN_WIDTH+1)'(skid_valid_reg);
// the skid's beat begins the burst after the output beat's (which ends its own), and the burst
// the AW rule gives for it
wire f_skid_next = skid_valid_reg && m_axi_wlast;
wire [ADDR_WIDTH:0] f_nb_addr = f_w_burst_addr + ((ADDR_WIDTH+1)'(f_w_expect) << BSH);
wire [LEN_WIDTH:0] f_nb_left = f_w_left_burst - (LEN_WIDTH+1)'(f_w_expect);
wire [BLW-1:0] f_nb_expect = burst_len(f_nb_addr[11:BSH], LEN_WIDTH'(f_nb_left));
always @(*) begin
    if (f_past_valid && !rst) begin
        assert(f_b_seen <= f_aw_bursts && f_b_seen <= f_w_bursts);
        assert(f_aw_bursts <= f_aw_sent && f_w_bursts <= f_w_sent);  // every burst has a beat
        assert((LEN_WIDTH+1)'(b_pending_reg) == f_aw_issued - f_b_seen);
        assert(err == f_err_seen);
        assert(f_words == ((LEN_WIDTH+LW+1)'(f_w_sent + f_w_held) << (WPB > 1 ? LW : 0))
                          + (LEN_WIDTH+LW+1)'(WPB > 1 ? lane_reg : 1'b0));
        assert(f_w_next == f_w_burst_addr + ((ADDR_WIDTH+1)'(f_w_in_burst) << BSH));
        assert(f_end == f_base + ((ADDR_WIDTH+1)'(f_beats) << BSH) && f_end <= (ADDR_WIDTH+1)'(1) << ADDR_WIDTH);
        assert(f_base <= f_end && f_base[BSH-1:0] == 0);  // the block is beat-aligned (BSH >= 1: DATA_WIDTH 128 here)
        assert(f_aw_next == f_base + ((ADDR_WIDTH+1)'(f_aw_sent) << BSH));
        assert(f_w_burst_addr >= f_base && f_w_burst_addr + ((ADDR_WIDTH+1)'(f_w_left_burst) << BSH) == f_end);
        assert(f_w_left_burst <= (LEN_WIDTH+1)'(f_beats));
        assert(f_w_sent + f_w_left_burst == (LEN_WIDTH+1)'(f_beats) + (LEN_WIDTH+1)'(f_w_in_burst));
        if (f_active) begin
            assert((LEN_WIDTH+1)'(aw_left_reg) + f_aw_sent
                   + (m_axi_awvalid ? (LEN_WIDTH+1)'(m_axi_awlen) + 1'b1 : 0) == (LEN_WIDTH+1)'(f_beats));
            assert(aw_addr_reg == ADDR_WIDTH'(f_aw_next + (m_axi_awvalid ? f_aw_bytes : 0)));  // modulo: a block may end at the top
            assert(f_w_sent + f_w_held + (LEN_WIDTH+1)'(w_burst_reg) + (LEN_WIDTH+1)'(w_left_reg)
                   == (LEN_WIDTH+1)'(f_beats));
            if (f_skid_next) begin
                // the writer's counts are the next burst's, whose first beat the skid holds
                assert(9'(1) + 9'(w_burst_reg) == 9'(f_nb_expect));
                assert(w_addr_reg == ADDR_WIDTH'(f_nb_addr + ((ADDR_WIDTH+1)'(f_nb_expect) << BSH)));
                assert((LEN_WIDTH+1)'(w_left_reg) == f_nb_left - (LEN_WIDTH+1)'(f_nb_expect));
                assert(f_nb_left != 0);
            end else if (f_w_started) begin
                assert(9'(f_w_in_burst) + 9'(f_w_held) + 9'(w_burst_reg) == 9'(f_w_expect));
                assert(f_w_in_burst < 9'(f_w_expect));  // a burst begun has a beat to go
                assert(w_addr_reg == ADDR_WIDTH'(f_w_burst_addr + ((ADDR_WIDTH+1)'(f_w_expect) << BSH)));
                assert((LEN_WIDTH+1)'(w_left_reg) == f_w_left_burst - (LEN_WIDTH+1)'(f_w_expect));
            end else begin
                assert(w_burst_reg == 0);
                assert(w_addr_reg == ADDR_WIDTH'(f_w_burst_addr));
                assert((LEN_WIDTH+1)'(w_left_reg) == f_w_left_burst);
            end
            // the beat emitted last is the last of its burst exactly when the burst has no beat to go
            if (skid_valid_reg) begin
                assert(skid_last_reg == (w_burst_reg == 0));
            end else if (m_axi_wvalid) begin
                assert(m_axi_wlast == (w_burst_reg == 0));
            end
        end else begin
            assert(aw_left_reg == 0 && !m_axi_awvalid && w_left_reg == 0 && w_burst_reg == 0 && !m_axi_wvalid);
            assert(b_pending_reg == 0 && f_b_seen == f_aw_bursts);
        end
        // the registered flags are what they stand for; busy (a register) covers busy_now
        assert(w_left_nz_reg == (w_left_reg != 0) && w_burst_nz_reg == (w_burst_reg != 0));
        assert(busy_reg || !busy_now);
        assert(m_axi_wvalid || !skid_valid_reg);  // the skid fills only behind a stalled beat
        assert(f_word_in == (f_words > (LEN_WIDTH+LW+1)'(f_idx)));
        if (!f_word_in) begin
            assert(f_beat_of_idx >= (LEN_WIDTH+LW+1)'(f_w_sent + f_w_held));
        end
        // ... and waits in the skid unchanged
        if (skid_valid_reg && (LEN_WIDTH+LW+1)'(f_w_sent) + 1'b1 == f_beat_of_idx) begin
            assert(f_word_in);
            assert(skid_data_reg[64 * f_lane_of_idx +: 64] == f_word);
        end
    end
end

generate
    if (WPB == 2) begin : gen_f_two
        // a word of the beat being assembled waits in the low lane (beat_data[63:0] is the register)
        always @(*) begin
            if (f_past_valid && !rst && f_word_in
                && f_beat_of_idx == (LEN_WIDTH+LW+1)'(f_w_sent + f_w_held)) begin
                assert(f_lane_of_idx == 0 && lane_reg == 1'b1 && beat_data[63:0] == f_word);
            end
        end
    end
endgenerate

always @(posedge clk) begin
    if (f_past_valid && !rst && !$past(rst)) begin
        cover(f_aw_bursts - f_b_seen >= 2 && f_active);
        cover(f_aw_hs && 13'(m_axi_awaddr[11:0]) + 13'(f_aw_bytes) == 13'h1000 && m_axi_awlen + 1 < MAX_BURST_LEN);
        cover($past(f_active && busy) && !busy && f_err_seen);
        cover(f_w_bursts > f_aw_bursts && f_active);
        cover(f_word_out && f_lane_of_idx != 0);
        cover(f_skid_next && f_active);
        cover(skid_valid_reg && !m_axi_wlast && f_word_in && (LEN_WIDTH+LW+1)'(f_w_sent) + 1'b1 == f_beat_of_idx);
    end
end
