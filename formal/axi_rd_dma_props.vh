// Formal properties of axi_rd_dma, the AXI4 read master (formal/axi_rd_dma.sby),
// included at the end of the module under `ifdef FORMAL_AXI_RD_DMA.
//
// Assumed: the slave answers only beats that were requested, in order (one ID),
// holding RVALID with RDATA/RRESP stable until RREADY; ARREADY, RRESP and the
// consumer's TREADY are free. The command: a start (honoured only while idle)
// names a beat-aligned block that does not wrap the address space; start,
// cancel and the block are otherwise free. Reset in the first cycle, free after.
// Asserted:
//   D1 after a reset cycle ARVALID is low; ARVALID, once high, stays high with
//      ARADDR and ARLEN stable until ARREADY;
//   D2 every burst is legal: INCR, full-width beats, 1 .. MAX_BURST_LEN beats,
//      never across a 4 KiB boundary;
//   D3 every burst lies inside the block of the transfer and the bursts are
//      contiguous from its start; the beats requested never exceed the
//      transfer's; a transfer that ends without cancel requested all of them;
//   D4 outstanding beats (requested, not arrived) never exceed FIFO_DEPTH, and
//      R is never back-pressured while any is due;
//   D5 an error response sets err, which stays set until the next start; after
//      cancel no burst is requested, the output stays idle, and once busy falls
//      the FIFO and the output register are empty (no beat left over for the
//      next transfer's consumer);
//   D6 busy stays high while any requested beat is due;
//   D7 a beat taken from R enters the FIFO with TLAST exactly when it is the transfer's last
//      (TLAST is rcv_left_reg == 1: the count of beats not yet arrived is 1 exactly then).
// Inductive strengthening (asserted too, so that k-induction closes): the FIFO
// credit (credit + beats requested and not arrived + the inner FIFO's words, read
// from its formal-only output f_words, + the slot popped in the cycle before = FIFO_DEPTH) and the block's bookkeeping.
// Covers: two bursts outstanding, a burst split at 4 KiB, a transfer with an
// error beat that ends, a cancel that ends.

reg f_past_valid = 1'b0;
always @(posedge clk) f_past_valid <= 1'b1;

always @(*) begin
    if (!f_past_valid) begin
        assume(rst);
    end
end

wire f_ar_hs = m_axi_arvalid && m_axi_arready;
wire f_r_hs = m_axi_rvalid && m_axi_rready;
wire f_start = start && !busy && !cancel;
wire [ADDR_WIDTH:0] f_len_bytes = (ADDR_WIDTH+1)'(m_axi_arlen + 1) << BSH;

// the transfer's block, beats requested and beats due
reg [ADDR_WIDTH:0] f_base = 0, f_end = 0, f_next = 0;
reg [LEN_WIDTH:0] f_requested = 0;
reg [LEN_WIDTH-1:0] f_beats = 0;
reg [15:0] f_due = 0;
reg f_cancelled = 1'b0;
reg f_err_seen = 1'b0;
reg f_active = 1'b0;

always @(*) begin
    if (f_past_valid && !rst) begin
        // the block is beat-aligned and does not wrap
        if (start) begin
            assume((addr & ADDR_WIDTH'((1 << BSH) - 1)) == 0);  // beat-aligned (BSH may be 0)
            assume({1'b0, addr} + ((ADDR_WIDTH+1)'(beats) << BSH) <= (ADDR_WIDTH+1)'(1) << ADDR_WIDTH);
        end
        // the slave: only requested beats
        if (f_due == 0) begin
            assume(!m_axi_rvalid);
        end
    end
end

always @(posedge clk) begin
    if (f_past_valid && !$past(rst) && !rst && $past(m_axi_rvalid && !m_axi_rready)) begin
        assume(m_axi_rvalid && m_axi_rdata == $past(m_axi_rdata) && m_axi_rresp == $past(m_axi_rresp));
    end
end

always @(posedge clk) begin
    f_due <= f_due + (f_ar_hs ? 16'(m_axi_arlen) + 16'd1 : 16'd0) - 16'(f_r_hs);
    if (f_ar_hs) begin
        f_next <= f_next + f_len_bytes;
    end
    if (issue) begin
        f_requested <= f_requested + (LEN_WIDTH+1)'(len);
    end
    if (f_r_hs && m_axi_rresp[1]) begin
        f_err_seen <= 1'b1;
    end
    if (cancel) begin
        f_cancelled <= 1'b1;
    end
    if (f_active && !busy) begin
        f_active <= 1'b0;
    end
    if (f_start) begin
        f_base <= {1'b0, addr};
        f_next <= {1'b0, addr};
        f_end <= {1'b0, addr} + ((ADDR_WIDTH+1)'(beats) << BSH);
        f_beats <= beats;
        f_requested <= 0;
        f_cancelled <= 1'b0;
        f_err_seen <= 1'b0;
        f_active <= 1'b1;
    end
    if (rst) begin
        f_due <= 0;
        f_requested <= 0;
        f_beats <= 0;
        f_cancelled <= 1'b0;
        f_err_seen <= 1'b0;
        f_active <= 1'b0;
        f_base <= 0;
        f_end <= 0;
        f_next <= 0;
    end
end

always @(posedge clk) begin
    if (f_past_valid) begin
        if ($past(rst)) begin
            assert(!m_axi_arvalid);                                                      // D1
        end else if (!rst) begin
            if ($past(m_axi_arvalid && !m_axi_arready)) begin
                assert(m_axi_arvalid && m_axi_araddr == $past(m_axi_araddr)
                       && m_axi_arlen == $past(m_axi_arlen));
            end
            if ($past(f_active && !busy) && !$past(f_cancelled)) begin
                assert($past(f_requested) == (LEN_WIDTH+1)'($past(f_beats)));           // D3
            end
            if ($past(f_err_seen) && !$past(f_start)) begin
                assert(err);                                                             // D5
            end
            if ($past(cancel)) begin
                assert(!issue || f_start);
            end
        end
    end
end

always @(*) begin
    if (f_past_valid && !rst) begin
        if (m_axi_arvalid) begin
            assert(m_axi_arburst == 2'b01 && m_axi_arsize == 3'(BSH));                   // D2
            assert(32'(m_axi_arlen) + 1 <= MAX_BURST_LEN);
            assert(13'(m_axi_araddr[11:0]) + 13'(f_len_bytes) <= 13'h1000);
            assert({1'b0, m_axi_araddr} >= f_base && {1'b0, m_axi_araddr} + f_len_bytes <= f_end); // D3
        end
        assert(f_requested <= (LEN_WIDTH+1)'(f_beats));
        assert(f_due <= 16'(FIFO_DEPTH));                                                // D4
        if (f_due != 0) begin
            assert(m_axi_rready);
            assert(busy);                                                                // D6
        end
        if (flush_reg) begin
            assert(!m_axis_tvalid);                                                      // D5
        end
        if (f_cancelled && !busy) begin
            assert(f_fifo_words == 0 && !out_valid_reg);                                 // D5
        end
        // (induction) a flush ends with the FIFO empty, and only a beat taken on the last edge
        // can be in the FIFO's RAM while its output is empty
        if (f_cancelled && !flush_reg) begin
            assert(f_fifo_words == 0 && !out_valid_reg && f_due == 0 && !m_axi_arvalid);
        end
        if (f_fifo_words != 0 && !fifo_valid) begin
            assert(landed_reg);
        end
    end
end

// contiguity: each burst starts where the previous one ended; and the engine's own
// state agrees with what the bus has seen (these close the induction)
wire [ADDR_WIDTH:0] f_ar_bytes = m_axi_arvalid ? f_len_bytes : {ADDR_WIDTH+1{1'b0}};
always @(*) begin
    if (f_past_valid && !rst) begin
        if (m_axi_arvalid) begin
            assert({1'b0, m_axi_araddr} == f_next);
        end
        assert(32'(pending_reg) == 32'(f_due) + (m_axi_arvalid ? 32'(m_axi_arlen) + 1 : 0));
        if (f_active && !f_cancelled) begin
            assert(addr_reg == ADDR_WIDTH'(f_next + f_ar_bytes));  // (modulo: a block may end at the top)
            assert(f_requested + (LEN_WIDTH+1)'(req_left_reg) == (LEN_WIDTH+1)'(f_beats));
            assert(req_left_reg == 0 || {1'b0, addr_reg} + ((ADDR_WIDTH+1)'(req_left_reg) << BSH) == f_end);
        end
        // the page number's increment is current while the burst length is (addr_reg unchanged
        // at the last edge), so the page-split address update equals the whole-width sum
        if (lim_fresh_reg) begin
            assert(addr_hi_inc_reg == addr_reg[ADDR_WIDTH-1:12] + 1'b1);
        end
        if (issue) begin
            assert(addr_after == addr_reg + (ADDR_WIDTH'(len) << BSH));
        end
        if (!f_active) begin
            assert(req_left_reg == 0 && pending_reg == 0 && !m_axi_arvalid);
        end
        if (f_cancelled || !f_active) begin
            assert(req_left_reg == 0);
        end
        // the block as the transfer named it, and the bytes requested so far from its start
        // (the burst on AR counted): the address bookkeeping behind D3
        assert(!f_base[ADDR_WIDTH] && f_end == f_base + ((ADDR_WIDTH+1)'(f_beats) << BSH));
        assert(f_end <= (ADDR_WIDTH+1)'(1) << ADDR_WIDTH);
        assert(f_next + f_ar_bytes == f_base + ((ADDR_WIDTH+1)'(f_requested) << BSH));
        // busy (a register) covers the condition it stands for
        assert(busy_reg || !busy_now);
        // the request's flags, a cycle old, are what they stand for whenever a request may go
        if (len_fresh_reg) begin
            assert(req_left_nz_reg == (req_left_reg != 0));
            assert(!credit_ok_reg || credit_reg >= CW'(MAX_BURST_LEN));
        end
        // the credit: FIFO slots neither filled nor reserved, so reserved + filled + free = depth
        // (a slot popped returns to the credit a cycle later: pop_d_reg)
        assert(32'(credit_reg) + 32'(pending_reg) + 32'(f_fifo_words) + 32'(pop_d_reg) == FIFO_DEPTH);
        // a flush runs with no beat left to request (its end then ignores req_left_reg)
        assert(!flush_reg || req_left_reg == 0);
        // TLAST is the count's compare; the count is the beats not yet arrived (those requested
        // minus those outstanding, pending_reg)
        if (f_active && !f_cancelled) begin
            assert(32'(rcv_left_reg) + 32'(f_requested) == 32'(f_beats) + 32'(pending_reg));
            if (f_r_hs) begin
                assert((rcv_left_reg == 1) == (32'(f_requested) + 1 == 32'(f_beats) + 32'(pending_reg)));  // D7
            end
        end
        if (!f_active && !f_cancelled) begin
            assert(rcv_left_reg == 0);  // (a cancel leaves the count where it was)
        end
    end
end

always @(posedge clk) begin
    if (f_past_valid && !rst && !$past(rst)) begin
        cover(f_due > 16'(MAX_BURST_LEN) && f_active);
        cover(f_ar_hs && 13'(m_axi_araddr[11:0]) + 13'(f_len_bytes) == 13'h1000 && m_axi_arlen + 1 < MAX_BURST_LEN);
        cover($past(f_active && busy) && !busy && f_err_seen && !f_cancelled);
        cover($past(f_active && busy) && !busy && f_cancelled && $past(f_due != 0, 4));  // 4: busy is a register
    end
end
