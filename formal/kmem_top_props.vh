// Formal properties of kmem_top's sequencer (formal/kmem_top.sby), included at the end of the
// module under `ifdef FORMAL_KMEM_TOP.
//
// The job reads the real sequencer, configuration check, GetData (axi_rd_dma with its FIFO,
// point_unpack), param_load and stat_writer; the register file and the core are replaced by
// their contracts (formal/kmem_regs_abs.v: the configuration is any value the register file's
// proven properties L5/L7 allow; formal/kmem_core_abs.v: any stream behaviour of the core).
//
// Assumed (the AXI4 slave): R only for beats requested and not yet returned, in order (one ID),
// RVALID held with RDATA/RRESP stable until RREADY; B only for a burst whose AW and last W beat
// have been taken; ARREADY, AWREADY, WREADY, RRESP and BRESP free. Reset in the first cycle,
// free after.
// Asserted:
//   S1 BUSY is high exactly when the sequencer is not idle, and its state is a legal one, the
//      phase flags (in_param_reg, in_points_reg, in_abort_reg; can_cancel_reg) equal to it;
//   S2 while idle (DONE given, or never started), nothing is requested on AR, AW or W and nothing
//      is owed: every beat requested was returned, every burst written was answered;
//   S3 a pass refused by the configuration check (ERR_CFG) makes no memory access;
//   S4 a pass that saw a read error response makes no write, and ends with ERR_RD; ERR_RD only
//      after a read error response in the pass;
//   S5 ERR_WR at the end of a pass exactly when a write error response came in it;
//   S6 a pass that ends without ERR_CFG or ERR_RD wrote the whole statistics block: (K + 1) * 64
//      bytes in W beats;
//   S7 the core is fed as its contract says (C1 in kmem_core_abs.v: settings stable, no
//      parameter written while a pass is in flight) and in order: the K parameter records, for
//      k = 0 .. K - 1, before the pass's first point, then exactly N points, TLAST on the N-th;
//   S8 the configuration check is current in S_CHECK (the rule rtl/kmem_top.v checks in
//      simulation, here for every configuration and timing);
//   S9 the sub-blocks are driven as their headers require, which their own proofs assume: the
//      read engine and the writer started only while idle (the read engine not in a cancel
//      cycle), on a non-empty, beat-aligned block that does not wrap the address space;
//      param_load and point_unpack started only while idle, with K >= 1 and N >= 1.
//   S10 (task bmclive only, under `FORMAL_KMEM_TOP_FAIR`, whose value is F_WAIT): bounded
//      liveness. With a fair environment -- the slave and the core's stand-in never keep the
//      sequencer waiting more than F_WAIT cycles in a row on any channel (ARREADY, RVALID while a
//      beat is due, AWREADY, WREADY, BVALID while a burst is open; the core's TREADY and its
//      statistics words) -- a busy IP never goes F_STUCK cycles without a handshake on AR, R,
//      AW, W, B, the point stream, the statistics stream or a parameter write. A pass makes a
//      bounded number of handshakes (its beats, K records, N points, (K + 1) * 8 words), so every
//      started pass ends in DONE within (handshakes + 1) * F_STUCK cycles; the assertion is the
//      per-step half of that bound, checked to the job's depth. Task coverlive reaches every
//      cover of this file under the same fair environment (its assumptions are not vacuous).
// Covers: a pass that ends with DONE and no error; one refused by the check; one ended by a read
// error; one ended by a write error; a pass started right after the previous DONE.

reg f_past_valid = 1'b0;
always @(posedge clk) f_past_valid <= 1'b1;

always @(*) begin
    if (!f_past_valid) begin
        assume(rst);
    end
end

wire f_ar_hs = m_axi_arvalid && m_axi_arready;
wire f_r_hs = m_axi_rvalid && m_axi_rready;
wire f_aw_hs = m_axi_awvalid && m_axi_awready;
wire f_w_hs = m_axi_wvalid && m_axi_wready;
wire f_b_hs = m_axi_bvalid && m_axi_bready;
wire f_pass_start = state_reg == S_IDLE && start;

// the slave's books, over the whole run
reg [7:0] f_r_due = 0;         // beats requested on AR and not yet returned
reg [7:0] f_aw_open = 0;       // bursts whose AW was taken and that are not answered
reg [7:0] f_wl_open = 0;       // bursts whose last W beat was taken and that are not answered

always @(*) begin
    if (f_past_valid && !rst) begin
        if (f_r_due == 0) begin
            assume(!m_axi_rvalid);
        end
        if (f_aw_open == 0 || f_wl_open == 0) begin
            assume(!m_axi_bvalid);
        end
    end
end

// the previous cycle in registers, so that these assumptions constrain the last step too
reg f_rst_d = 1'b1, f_r_stall_d = 1'b0, f_b_stall_d = 1'b0;
reg [DATA_WIDTH-1:0] f_rdata_d = 0;
reg [1:0] f_rresp_d = 0, f_bresp_d = 0;
always @(posedge clk) begin
    f_rst_d <= rst;
    f_r_stall_d <= m_axi_rvalid && !m_axi_rready;
    f_b_stall_d <= m_axi_bvalid && !m_axi_bready;
    f_rdata_d <= m_axi_rdata;
    f_rresp_d <= m_axi_rresp;
    f_bresp_d <= m_axi_bresp;
end

always @(*) begin
    if (f_past_valid && !f_rst_d && !rst) begin
        if (f_r_stall_d) begin
            assume(m_axi_rvalid && m_axi_rdata == f_rdata_d && m_axi_rresp == f_rresp_d);
        end
        if (f_b_stall_d) begin
            assume(m_axi_bvalid && m_axi_bresp == f_bresp_d);
        end
    end
end

// the pass's books
reg f_pass_ar = 1'b0, f_pass_aw = 1'b0, f_pass_rerr = 1'b0, f_pass_werr = 1'b0, f_pass_pt = 1'b0;
reg [7:0] f_pass_w = 0;           // W beats
reg [KW:0] f_pass_par = 0;         // parameter writes
reg [NW:0] f_pass_pts = 0;         // points given to the core

always @(posedge clk) begin
    f_r_due <= f_r_due + (f_ar_hs ? 8'(m_axi_arlen) + 8'd1 : 8'd0) - 8'(f_r_hs);
    f_aw_open <= f_aw_open + 8'(f_aw_hs) - 8'(f_b_hs);
    f_wl_open <= f_wl_open + 8'(f_w_hs && m_axi_wlast) - 8'(f_b_hs);
    if (f_ar_hs) f_pass_ar <= 1'b1;
    if (f_aw_hs) f_pass_aw <= 1'b1;
    if (f_r_hs && m_axi_rresp[1]) f_pass_rerr <= 1'b1;
    if (f_b_hs && m_axi_bresp[1]) f_pass_werr <= 1'b1;
    if (f_w_hs) f_pass_w <= f_pass_w + 1'b1;
    if (param_wr_en) f_pass_par <= f_pass_par + 1'b1;
    if (pt_valid && pt_ready) begin
        f_pass_pts <= f_pass_pts + 1'b1;
        f_pass_pt <= 1'b1;
    end
    if (f_pass_start) begin
        f_pass_ar <= 1'b0;
        f_pass_aw <= 1'b0;
        f_pass_rerr <= 1'b0;
        f_pass_werr <= 1'b0;
        f_pass_pt <= 1'b0;
        f_pass_w <= 0;
        f_pass_par <= 0;
        f_pass_pts <= 0;
    end
    if (rst) begin
        f_r_due <= 0;
        f_aw_open <= 0;
        f_wl_open <= 0;
        f_pass_ar <= 1'b0;
        f_pass_aw <= 1'b0;
        f_pass_rerr <= 1'b0;
        f_pass_werr <= 1'b0;
        f_pass_pt <= 1'b0;
        f_pass_w <= 0;
        f_pass_par <= 0;
        f_pass_pts <= 0;
    end
end

always @(*) begin
    if (f_past_valid && !rst) begin
        assert(busy_reg == (state_reg != S_IDLE));                                       // S1
        assert(in_param_reg == (state_reg == S_PARAM) && in_points_reg == (state_reg == S_POINTS)
               && in_abort_reg == (state_reg == S_ABORT));
        assert(can_cancel_reg == ((in_param_reg || in_points_reg) && !wr_started_reg));
        assert(state_reg <= S_CHECK);
        if (!busy_reg) begin
            assert(!m_axi_arvalid && !m_axi_awvalid && !m_axi_wvalid);                    // S2
            assert(f_r_due == 0 && f_aw_open == 0 && f_wl_open == 0);
        end
        if (err_cfg_reg) begin
            assert(!f_pass_ar && !f_pass_aw && !m_axi_arvalid && !m_axi_awvalid);        // S3
        end
        if (f_pass_rerr) begin
            assert(!f_pass_aw && !m_axi_awvalid && !m_axi_wvalid);                        // S4
        end
        if (pass_end_reg) begin
            assert(err_rd_reg == f_pass_rerr);                                           // S4
            assert(err_wr_reg == f_pass_werr);                                           // S5
            if (!err_cfg_reg && !err_rd_reg) begin
                assert(f_pass_w == 8'(stat_beats));                                      // S6
            end
        end
        if (param_wr_en) begin                                                           // S7
            assert(!f_pass_pt && param_wr_k == KIW'(f_pass_par) && f_pass_par < (KW+1)'(k_active));
        end
        if (pt_valid) begin
            assert(f_pass_par == (KW+1)'(k_active) && f_pass_pts < (NW+1)'(n_cfg));
            assert(pt_last == (f_pass_pts == (NW+1)'(n_cfg) - 1'b1));
        end
        if (state_reg == S_CHECK) begin
            assert(!cfg_check_stale);                                                    // S8
        end
        if (dma_start) begin                                                             // S9
            assert(!dma_busy && !dma_cancel && dma_beats != 0);
            assert((dma_addr & ADDR_WIDTH'(BYTES - 1)) == 0);
            assert({1'b0, dma_addr} + ((ADDR_WIDTH+1)'(dma_beats) << BSH) <= (ADDR_WIDTH+1)'(1) << ADDR_WIDTH);
        end
        if (wr_start) begin
            assert(!wr_busy && stat_beats != 0);
            // started on the last point: every beat requested has returned, none with an error
            assert(f_r_due == 0 && !m_axi_arvalid && !dma_err && in_points_reg);
            assert((stat_addr[ADDR_WIDTH-1:0] & ADDR_WIDTH'(BYTES - 1)) == 0);
            assert({1'b0, stat_addr[ADDR_WIDTH-1:0]} + ((ADDR_WIDTH+1)'(stat_beats) << BSH)
                   <= (ADDR_WIDTH+1)'(1) << ADDR_WIDTH);
        end
        if (go) begin
            assert(!pl_busy && k_active != 0);
        end
        if (param_done) begin
            assert(!up_busy && n_cfg != 0);
        end
    end
end

always @(posedge clk) begin
    if (f_past_valid && !rst && !$past(rst)) begin
        cover(pass_end_reg && !err_cfg_reg && !err_rd_reg && !err_wr_reg);
        cover(pass_end_reg && err_cfg_reg);
        cover(pass_end_reg && err_rd_reg && f_pass_pt);
        cover(pass_end_reg && err_wr_reg);
        cover(f_pass_start && $past(pass_end_reg));
    end
end

`ifdef FORMAL_KMEM_TOP_FAIR
// ---------------------------------------------------------------- S10: bounded liveness
localparam F_WAIT = `FORMAL_KMEM_TOP_FAIR;
localparam F_STUCK = 16;
reg [3:0] f_ar_wait = 0, f_r_wait = 0, f_aw_wait = 0, f_w_wait = 0, f_b_wait = 0;
always @(posedge clk) begin
    f_ar_wait <= m_axi_arvalid && !m_axi_arready ? f_ar_wait + 1'b1 : 4'd0;
    f_r_wait <= f_r_due != 0 && !m_axi_rvalid ? f_r_wait + 1'b1 : 4'd0;
    f_aw_wait <= m_axi_awvalid && !m_axi_awready ? f_aw_wait + 1'b1 : 4'd0;
    f_w_wait <= m_axi_wvalid && !m_axi_wready ? f_w_wait + 1'b1 : 4'd0;
    f_b_wait <= f_aw_open != 0 && f_wl_open != 0 && !m_axi_bvalid ? f_b_wait + 1'b1 : 4'd0;
    if (rst) begin
        f_ar_wait <= 4'd0;
        f_r_wait <= 4'd0;
        f_aw_wait <= 4'd0;
        f_w_wait <= 4'd0;
        f_b_wait <= 4'd0;
    end
end

always @(*) begin
    if (f_past_valid && !rst) begin
        if (f_ar_wait >= 4'(F_WAIT)) assume(!m_axi_arvalid || m_axi_arready);
        if (f_r_wait >= 4'(F_WAIT) && f_r_due != 0) assume(m_axi_rvalid);
        if (f_aw_wait >= 4'(F_WAIT)) assume(!m_axi_awvalid || m_axi_awready);
        if (f_w_wait >= 4'(F_WAIT)) assume(!m_axi_wvalid || m_axi_wready);
        if (f_b_wait >= 4'(F_WAIT) && f_aw_open != 0 && f_wl_open != 0) assume(m_axi_bvalid);
    end
end

wire f_progress = f_ar_hs || f_r_hs || f_aw_hs || f_w_hs || f_b_hs || (pt_valid && pt_ready)
                  || (core_valid && core_ready) || param_wr_en;
reg [7:0] f_quiet = 0;  // busy cycles since the last handshake
always @(posedge clk) begin
    f_quiet <= rst || !busy_reg || f_progress ? 8'd0 : f_quiet + 1'b1;
end

always @(*) begin
    if (f_past_valid && !rst) begin
        assert(f_quiet < 8'(F_STUCK));                                                   // S10
    end
end

// task coverlive: this and every cover above under the fair environment, so that its assumptions
// are shown to leave whole passes (clean, refused, ended by either error, back to back) possible
always @(posedge clk) begin
    if (f_past_valid && !rst) begin
        cover(busy_reg && f_quiet == 8'd3);
    end
end
`endif
