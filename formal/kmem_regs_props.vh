// Formal properties of kmem_regs, the AXI-Lite slave (formal/kmem_regs.sby),
// included at the end of the module under `ifdef FORMAL_KMEM_REGS.
//
// Assumed (the master, AXI4-Lite rules): each VALID, once high, stays high
// with its payload stable until its READY; AW and W arrive independently (any
// order, any gap); BREADY and RREADY are free; the status inputs are free;
// reset in the first cycle, free after.
// Asserted:
//   L1 after a reset cycle neither BVALID nor RVALID is high;
//   L2 BVALID/RVALID, once high, stay high with BRESP/RRESP/RDATA stable until
//      their READY;
//   L3 every write is answered exactly once and in order: AW and W are taken
//      in the same cycle, at most one write is outstanding and it is either
//      held for the next cycle (then BVALID is low) or answered (BVALID high);
//      the same for AR and R (a read held two cycles, then answered with RVALID);
//   L4 the busy rule: a write other than to STATUS applied while a pass is
//      busy (or in the cycle START is written) answers SLVERR, sets REFUSED and
//      changes no configuration register; START then does not pulse; a write
//      is applied in the cycle after it is taken (its offset decoded, held);
//   L5 no configuration register changes while a pass is busy, and START is a
//      one-cycle pulse;
//   L6 an unmapped write answers DECERR and changes nothing;
//   L7 START pulses only in the cycle after a write applied while not busy (never in the two
//      cycles after reset), and every configuration register but CTRL's is then as it was in
//      the two cycles before (what formal/kmem_regs_abs.v assumes in kmem_top's sequencer proof);
//   L8 a read answers {RRESP, RDATA} of its offset as the register file held it in the cycle
//      after AR (read_word in one step: the two-step select loses nothing).
// Covers: AW before W, W before AW, a write refused while busy, a read
// stalled by RREADY, a write taken right after the previous response, START.

reg f_past_valid = 1'b0, f_past2_valid = 1'b0;
always @(posedge clk) begin
    f_past_valid <= 1'b1;
    f_past2_valid <= f_past_valid;
end

always @(*) begin
    if (!f_past_valid) begin
        assume(rst);
    end
end

wire f_aw_hs = s_axil_awvalid && s_axil_awready;
wire f_w_hs = s_axil_wvalid && s_axil_wready;
wire f_b_hs = s_axil_bvalid && s_axil_bready;
wire f_ar_hs = s_axil_arvalid && s_axil_arready;
wire f_r_hs = s_axil_rvalid && s_axil_rready;

always @(posedge clk) begin
    if (f_past_valid && !$past(rst) && !rst) begin
        if ($past(s_axil_awvalid && !s_axil_awready)) begin
            assume(s_axil_awvalid && s_axil_awaddr == $past(s_axil_awaddr) && s_axil_awprot == $past(s_axil_awprot));
        end
        if ($past(s_axil_wvalid && !s_axil_wready)) begin
            assume(s_axil_wvalid && s_axil_wdata == $past(s_axil_wdata) && s_axil_wstrb == $past(s_axil_wstrb));
        end
        if ($past(s_axil_arvalid && !s_axil_arready)) begin
            assume(s_axil_arvalid && s_axil_araddr == $past(s_axil_araddr) && s_axil_arprot == $past(s_axil_arprot));
        end
    end
end

// what a read returns: the register file at its offset in the cycle after its AR, in one step
reg [33:0] f_rd_expect = 34'd0;
always @(posedge clk) begin
    if (rd_held_reg) begin
        f_rd_expect <= read_word(raddr_reg);
    end
end

// outstanding transactions, counted from the handshakes
reg [1:0] f_wr_out = 2'd0;
reg [1:0] f_rd_out = 2'd0;
always @(posedge clk) begin
    f_wr_out <= f_wr_out + f_aw_hs - f_b_hs;
    f_rd_out <= f_rd_out + f_ar_hs - f_r_hs;
    if (rst) begin
        f_wr_out <= 2'd0;
        f_rd_out <= 2'd0;
    end
end

wire [257:0] f_cfg_noctrl = {n, k, g_shift, a_shift, km_shift, pts_addr, par_addr, stat_addr};
wire [259:0] f_cfg = {alg, irq_en_reg, n, k, g_shift, a_shift, km_shift, pts_addr, par_addr, stat_addr};  // 2 + 32 + 16 + 3 * 6 + 3 * 64 bits

always @(posedge clk) begin
    if (f_past_valid) begin
        if ($past(rst)) begin
            assert(!s_axil_bvalid && !s_axil_rvalid);                                   // L1
            assert(!start);                                                             // L7
        end else if (!rst) begin
            if (start) begin
                assert(!$past(busy_now) && f_cfg_noctrl == $past(f_cfg_noctrl));       // L7
                assert(f_past2_valid && !$past(rst, 2) && f_cfg_noctrl == $past(f_cfg_noctrl, 2));
            end
            if ($past(s_axil_bvalid && !s_axil_bready)) begin
                assert(s_axil_bvalid && s_axil_bresp == $past(s_axil_bresp));           // L2
            end
            if ($past(s_axil_rvalid && !s_axil_rready)) begin
                assert(s_axil_rvalid && s_axil_rresp == $past(s_axil_rresp)
                       && s_axil_rdata == $past(s_axil_rdata));
            end
            if ($past(wr)) begin
                assert(app && req_status_reg == ($past(waddr) == REG_STATUS));          // L4
            end
            if ($past(app && busy_now && !req_status_reg && wresp != RESP_DECERR)) begin
                assert(s_axil_bresp == RESP_SLVERR && refused_reg);                     // L4
                assert(f_cfg == $past(f_cfg) && !start);
            end
            if ($past(busy_now)) begin
                assert(f_cfg == $past(f_cfg));                                          // L5
            end
            if ($past(start)) begin
                assert(!start);
            end
            if ($past(app && wresp == RESP_DECERR)) begin
                assert(s_axil_bresp == RESP_DECERR && f_cfg == $past(f_cfg) && !start); // L6
            end
        end
    end
end

always @(*) begin
    if (f_past_valid && !rst) begin
        assert(f_aw_hs == f_w_hs);                                                      // L3
        assert(f_wr_out <= 2'd1 && (s_axil_bvalid || req_valid_reg) == (f_wr_out == 2'd1));
        assert(!(s_axil_bvalid && req_valid_reg));
        // the held write's flags: at most one kind, the selects one-hot and only for a configuration write
        if (req_valid_reg) begin
            assert(32'(req_cfg_reg) + 32'(req_status_reg) + 32'(req_ro_reg) <= 1);
            assert(req_cfg_reg == (req_sel_reg != 0) && $onehot0(req_sel_reg));
            assert(req_start_reg == (req_sel_reg[W_CTRL] && req_strb_reg[0] && req_data_reg[CTRL_START]));
        end
        assert(f_rd_out <= 2'd1 && (s_axil_rvalid || rd_held_reg || rd_sel_reg) == (f_rd_out == 2'd1));
        assert(32'(s_axil_rvalid) + 32'(rd_held_reg) + 32'(rd_sel_reg) <= 1);
        // L8: the two-step read returns what the register file held at the offset in the cycle after AR
        if (rd_sel_reg) begin
            assert(rpart_reg[raddr_reg[REGS_ADDR_WIDTH-1:5]*34 +: 34] == f_rd_expect);
        end
        if (s_axil_rvalid) begin
            assert({s_axil_rresp, s_axil_rdata} == f_rd_expect);
        end
    end
end

reg f_aw_first = 1'b0, f_w_first = 1'b0;
always @(posedge clk) begin
    if (rst) begin
        f_aw_first <= 1'b0;
        f_w_first <= 1'b0;
    end else begin
        if (s_axil_awvalid && !s_axil_wvalid && !bvalid_reg && !req_valid_reg) f_aw_first <= 1'b1;
        if (s_axil_wvalid && !s_axil_awvalid && !bvalid_reg && !req_valid_reg) f_w_first <= 1'b1;
        if (f_aw_hs) begin
            f_aw_first <= 1'b0;
            f_w_first <= 1'b0;
        end
    end
end

always @(posedge clk) begin
    if (f_past_valid && !rst && !$past(rst)) begin
        cover(f_aw_hs && f_aw_first);
        cover(f_aw_hs && f_w_first);
        cover($past(app && busy && req_sel_reg[W_N]) && s_axil_bvalid && s_axil_bresp == RESP_SLVERR);
        cover(s_axil_rvalid && !s_axil_rready && $past(s_axil_rvalid && !s_axil_rready));
        cover($past(f_b_hs) && f_aw_hs);
        cover(start);
    end
end
