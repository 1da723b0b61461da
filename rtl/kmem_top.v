`resetall
`timescale 1ns / 1ps
`default_nettype none

/*
 * The KmEM IP (paper Fig. 2): control registers, parameter load, GetData,
 * the KmEM core and the statistics writer behind one AXI4 master port and one
 * AXI-Lite slave port (docs/registers.md, docs/numerics.md section 9).
 *
 * A pass, started by CTRL.START:
 *   1. configuration check: 1 <= K <= K_MAX, 1 <= N <= 2^LOG2_N_MAX, every base
 *      address 64-byte aligned, below 2^ADDR_WIDTH with its whole buffer.
 *      A bad one ends the pass at once with STATUS.ERR_CFG: no memory access;
 *   2. parameter load: the K records of the parameter block are read and
 *      written into the core;
 *   3. points: GetData (axi_rd_dma + point_unpack) streams the N points
 *      through the core at one point per clock; when the core presents its
 *      statistics block, the writer stores it at the statistics address;
 *   4. DONE (and irq if enabled) once the last write response has arrived.
 * An AXI read error (SLVERR/DECERR) in 2 or 3 stops the reads, drops what is
 *   still due, resets the datapath and ends the pass with ERR_RD: nothing is
 *   written. A write error ends the pass with ERR_WR after the rest of the
 *   block (and only the block) has been written.
 * CYCLES counts the cycles with STATUS.BUSY high, from the cycle after the
 *   START write to the cycle DONE is set.
 * Reset mid-pass returns everything to idle; the AXI slave must be reset with
 *   it (AXI rule), and the next START works.
 * Cycle bound (no stalls; docs/registers.md): a pass takes
 *   N + 8 * K + ceil(K * RB / BYTES) + L cycles at most, L fixed per build.
 */
module kmem_top #
(
    // processing elements: the largest K a pass may have
    parameter K_MAX = 4,
    // the numeric formats of a preset (docs/numerics.md section 11; `game spec --verilog PRESET`)
    // point coordinate, mean, RStd, weight, g bits
    parameter BW_Z = 8,
    parameter BW_MU = 8,
    parameter BW_RSTD = 8,
    parameter BW_PI = 8,
    parameter BW_G = 16,
    // K-means squared distance, far word, responsibility, s bits
    parameter BW_DIST = 20,
    parameter BW_L = 11,
    parameter BW_R = 8,
    parameter BW_S = 24,
    // mu LSB = 2^SH_MU grid units; u = rnd(|d| rstd, SH_U); ROM index = u >> SH_LUT
    parameter SH_MU = 0,
    parameter SH_U = -4,
    parameter SH_LUT = 5,
    // the largest A shift that matters: max(0, BW_PI + 3 BW_RSTD - 32)
    parameter SH_A_MAX = 0,
    // tau term pre-shift, and the accumulator widths (N <= 2^LOG2_N_MAX)
    parameter SH_TAU = 0,
    parameter ACC_ETA = 28,
    parameter ACC_RHO = 36,
    parameter ACC_TAU = 42,
    parameter LOG2_N_MAX = 20,
    // CollectStat's r z packing: 1 for 27 x 18 multipliers (DSP48E2), 0 for 18 x 18 (rtl/collect_stat.v)
    parameter PACK_RZ = 1,
    // CalProb's A Phi: 1 for 27 x 18 multipliers (one DSP48E2 and LUTs), 0 for 18 x 18 (rtl/calprob_pe.v)
    parameter A_DSP27 = 1,
    // CalProb's phi look-ups a PE reads from a table in logic instead of block RAM, 0..3 (rtl/calprob.v)
    parameter PHI_LOGIC = 1,
    // AXI4 master: data and address bits, ID bits, the longest burst, the read FIFO's beats
    parameter DATA_WIDTH = 128,
    parameter ADDR_WIDTH = 40,
    parameter ID_WIDTH = 1,
    parameter MAX_BURST_LEN = 64,
    parameter RD_FIFO_DEPTH = 256,
    // AXI-Lite slave (= REGS_ADDR_WIDTH)
    parameter AXIL_ADDR_WIDTH = 8
)
(
    input  wire                        clk,
    input  wire                        rst,
    output wire                        irq,

    /*
     * AXI-Lite slave: registers
     */
    input  wire [AXIL_ADDR_WIDTH-1:0]  s_axil_awaddr,
    input  wire [2:0]                  s_axil_awprot,
    input  wire                        s_axil_awvalid,
    output wire                        s_axil_awready,
    input  wire [31:0]                 s_axil_wdata,
    input  wire [3:0]                  s_axil_wstrb,
    input  wire                        s_axil_wvalid,
    output wire                        s_axil_wready,
    output wire [1:0]                  s_axil_bresp,
    output wire                        s_axil_bvalid,
    input  wire                        s_axil_bready,
    input  wire [AXIL_ADDR_WIDTH-1:0]  s_axil_araddr,
    input  wire [2:0]                  s_axil_arprot,
    input  wire                        s_axil_arvalid,
    output wire                        s_axil_arready,
    output wire [31:0]                 s_axil_rdata,
    output wire [1:0]                  s_axil_rresp,
    output wire                        s_axil_rvalid,
    input  wire                        s_axil_rready,

    /*
     * AXI4 master: DDR
     */
    output wire [ID_WIDTH-1:0]         m_axi_awid,
    output wire [ADDR_WIDTH-1:0]       m_axi_awaddr,
    output wire [7:0]                  m_axi_awlen,
    output wire [2:0]                  m_axi_awsize,
    output wire [1:0]                  m_axi_awburst,
    output wire                        m_axi_awlock,
    output wire [3:0]                  m_axi_awcache,
    output wire [2:0]                  m_axi_awprot,
    output wire                        m_axi_awvalid,
    input  wire                        m_axi_awready,
    output wire [DATA_WIDTH-1:0]       m_axi_wdata,
    output wire [DATA_WIDTH/8-1:0]     m_axi_wstrb,
    output wire                        m_axi_wlast,
    output wire                        m_axi_wvalid,
    input  wire                        m_axi_wready,
    input  wire [ID_WIDTH-1:0]         m_axi_bid,
    input  wire [1:0]                  m_axi_bresp,
    input  wire                        m_axi_bvalid,
    output wire                        m_axi_bready,
    output wire [ID_WIDTH-1:0]         m_axi_arid,
    output wire [ADDR_WIDTH-1:0]       m_axi_araddr,
    output wire [7:0]                  m_axi_arlen,
    output wire [2:0]                  m_axi_arsize,
    output wire [1:0]                  m_axi_arburst,
    output wire                        m_axi_arlock,
    output wire [3:0]                  m_axi_arcache,
    output wire [2:0]                  m_axi_arprot,
    output wire                        m_axi_arvalid,
    input  wire                        m_axi_arready,
    input  wire [ID_WIDTH-1:0]         m_axi_rid,
    input  wire [DATA_WIDTH-1:0]       m_axi_rdata,
    input  wire [1:0]                  m_axi_rresp,
    input  wire                        m_axi_rlast,
    input  wire                        m_axi_rvalid,
    output wire                        m_axi_rready
);

localparam KW = $clog2(K_MAX + 1);                  // bits of a component count 0..K_MAX
localparam KIW = K_MAX > 1 ? $clog2(K_MAX) : 1;      // bits of a component index 0..K_MAX-1
localparam NW = LOG2_N_MAX + 1;                      // bits of a point count 0..2^LOG2_N_MAX
localparam BYTES = DATA_WIDTH / 8;                   // bytes per AXI beat
localparam BSH = $clog2(BYTES);                      // bytes -> beats: >> BSH
localparam EBZ = BW_Z <= 8 ? 1 : 2;                  // bytes per point element
localparam EBP = (BW_MU <= 8 && BW_RSTD <= 8 && BW_PI <= 8) ? 1 : 2;  // bytes per parameter element
localparam PB = 4 * EBZ;                             // bytes per point record (x, y, z, pad)
localparam RB = 8 * EBP;                             // bytes per parameter record (mu 3, rstd 3, w, pad)
localparam LEN_WIDTH = LOG2_N_MAX + 3;               // bits of a read length in beats
localparam SLW = $clog2((K_MAX + 1) * 64 / BYTES + 1);  // bits of the statistics block's length in beats

initial begin
    if (DATA_WIDTH < 64 * EBP || DATA_WIDTH > 512 || (1 << BSH) != BYTES) begin
        $error("DATA_WIDTH (%0d) must be a power of two from %0d to 512 bits (instance %m)", DATA_WIDTH, 64 * EBP);
        $finish;
    end
    if (ADDR_WIDTH > 63 || ADDR_WIDTH < 12) begin
        $error("ADDR_WIDTH (%0d) must be 12..63 (instance %m)", ADDR_WIDTH);
        $finish;
    end
end

// ---------------------------------------------------------------- registers
wire start, alg, reg_irq;
wire [31:0] n_cfg;
wire [15:0] k_cfg;
wire [5:0] g_shift, a_shift, km_shift;
wire [63:0] pts_addr, par_addr, stat_addr;
reg busy_reg, pass_begin_reg, pass_end_reg, err_cfg_reg, err_rd_reg, err_wr_reg;
reg [31:0] cycles_reg, dropped_reg;

kmem_regs #(
    .K_MAX(K_MAX), .LOG2_N_MAX(LOG2_N_MAX), .BEAT_BYTES(BYTES), .ADDR_WIDTH(ADDR_WIDTH),
    .BW_Z(BW_Z), .BW_MU(BW_MU), .BW_RSTD(BW_RSTD), .BW_PI(BW_PI), .BW_G(BW_G), .BW_R(BW_R),
    .AXIL_ADDR_WIDTH(AXIL_ADDR_WIDTH)
) regs_inst (
    .clk(clk), .rst(rst),
    .s_axil_awaddr(s_axil_awaddr), .s_axil_awprot(s_axil_awprot), .s_axil_awvalid(s_axil_awvalid),
    .s_axil_awready(s_axil_awready), .s_axil_wdata(s_axil_wdata), .s_axil_wstrb(s_axil_wstrb),
    .s_axil_wvalid(s_axil_wvalid), .s_axil_wready(s_axil_wready), .s_axil_bresp(s_axil_bresp),
    .s_axil_bvalid(s_axil_bvalid), .s_axil_bready(s_axil_bready), .s_axil_araddr(s_axil_araddr),
    .s_axil_arprot(s_axil_arprot), .s_axil_arvalid(s_axil_arvalid), .s_axil_arready(s_axil_arready),
    .s_axil_rdata(s_axil_rdata), .s_axil_rresp(s_axil_rresp), .s_axil_rvalid(s_axil_rvalid),
    .s_axil_rready(s_axil_rready),
    .start(start), .alg(alg), .n(n_cfg), .k(k_cfg), .g_shift(g_shift), .a_shift(a_shift), .km_shift(km_shift),
    .pts_addr(pts_addr), .par_addr(par_addr), .stat_addr(stat_addr), .irq(reg_irq),
    .busy(busy_reg), .pass_begin(pass_begin_reg), .pass_end(pass_end_reg),
    .err_cfg(err_cfg_reg), .err_rd(err_rd_reg), .err_wr(err_wr_reg),
    .cycles(cycles_reg), .dropped(dropped_reg)
);

assign irq = reg_irq;

// ---------------------------------------------------------------- configuration check
// In three register steps, so that no path is longer than one adder or one zero test: every cycle,
// the first registers take each buffer's size in bytes and the simple tests, the next each
// buffer's flags, the top two bits of its end address (its base's low ADDR_WIDTH bits plus its
// size) and whether the end's low ADDR_WIDTH bits are zero, the last (cfg_ok_reg) each end
// compared with 2^ADDR_WIDTH from those few bits and all the tests together; S_CHECK, the second
// cycle after the START pulse, reads it. The configuration registers cannot change from the START
// write on (kmem_regs refuses writes while busy, and `start` comes a cycle after the write), and
// the write before START was applied at least three cycles before it (one write at a time, each
// answered before the next is taken: contract L7 of formal/kmem_regs_props.vh). With `start` in
// cycle t + 1, the configuration is final from cycle t - 1 on, the first registers from t, the
// second from t + 1 and cfg_ok_reg in t + 2, the cycle of S_CHECK (the state moves at the end of
// t + 1).
localparam AW1 = ADDR_WIDTH + 1;

wire [63:0] pts_bytes = 64'(n_cfg) * PB;
wire [63:0] par_bytes = 64'(k_cfg) * RB;
wire [63:0] stat_bytes = (64'(k_cfg) + 64'd1) * 64;

// A buffer at `a` of `size` bytes fits below 2^ADDR_WIDTH iff a < 2^ADDR_WIDTH,
// size <= 2^ADDR_WIDTH (so size < 2^(ADDR_WIDTH+1) keeps all its bits) and end = a + size <= 2^ADDR_WIDTH.
// Step 1: {aligned and a below 2^ADDR_WIDTH, size small enough, the size's low ADDR_WIDTH + 1 bits}
function [AW1+1:0] buf_step1;
    input [63:0] a, size;
    begin
        buf_step1 = {a[5:0] == 6'd0 && (a >> ADDR_WIDTH) == 64'd0, (size >> AW1) == 64'd0, size[ADDR_WIDTH:0]};
    end
endfunction

// Step 2: {both flags, end[ADDR_WIDTH+1:ADDR_WIDTH], end[ADDR_WIDTH-1:0] == 0} of end = a + size.
// The zero test does not wait for the adder's carries: the low W bits of x + y are zero iff at
// every bit i the sum bit x_i ^ y_i equals the carry into it, and for a zero sum that carry is
// x_(i-1) | y_(i-1) (0 into bit 0), so iff (x ^ y) == (x | y) << 1 on those W bits: one gate a bit
// and a wide NOR, beside the adder instead of behind it.
function [3:0] buf_step2;
    input [ADDR_WIDTH-1:0] a;
    input [AW1+1:0] st;
    reg [ADDR_WIDTH-1:0] y, t;
    reg [1:0] e_hi;
    begin
        y = st[ADDR_WIDTH-1:0];
        t = (a ^ y) ^ ((a | y) << 1);  // ADDR_WIDTH bits: the carry out of the top bit is dropped
        e_hi = 2'(({2'b00, a} + {1'b0, st[AW1-1:0]}) >> ADDR_WIDTH);
        buf_step2 = {st[AW1+1] && st[AW1], e_hi, t == {ADDR_WIDTH{1'b0}}};
    end
endfunction

// Step 3: the flags and end <= 2^ADDR_WIDTH (below it, or exactly it: its low bits zero)
function buf_step3;
    input [3:0] st;
    begin
        buf_step3 = st[3] && (st[2:1] == 2'b00 || (st[2:1] == 2'b01 && st[0]));
    end
endfunction

reg k_ok_reg, n_ok_reg, kn_ok_reg;
reg [AW1+1:0] pts_size_reg, par_size_reg, stat_size_reg;
reg [3:0] pts_end_reg, par_end_reg, stat_end_reg;
reg [LEN_WIDTH-1:0] par_beats_reg, pts_beats_reg;
reg [SLW-1:0] stat_beats_reg;
reg cfg_ok_reg;

always @(posedge clk) begin
    k_ok_reg <= k_cfg != 16'd0 && k_cfg <= 16'(K_MAX);
    n_ok_reg <= n_cfg != 32'd0 && n_cfg <= (32'd1 << LOG2_N_MAX);
    pts_size_reg <= buf_step1(pts_addr, pts_bytes);
    par_size_reg <= buf_step1(par_addr, par_bytes);
    stat_size_reg <= buf_step1(stat_addr, stat_bytes);
    par_beats_reg <= LEN_WIDTH'((32'(k_cfg) * RB + BYTES - 1) >> BSH);
    pts_beats_reg <= LEN_WIDTH'((n_cfg * PB + BYTES - 1) >> BSH);
    stat_beats_reg <= SLW'(((32'(k_cfg) + 1) * 64) >> BSH);

    kn_ok_reg <= k_ok_reg && n_ok_reg;
    pts_end_reg <= buf_step2(pts_addr[ADDR_WIDTH-1:0], pts_size_reg);
    par_end_reg <= buf_step2(par_addr[ADDR_WIDTH-1:0], par_size_reg);
    stat_end_reg <= buf_step2(stat_addr[ADDR_WIDTH-1:0], stat_size_reg);

    cfg_ok_reg <= kn_ok_reg && buf_step3(pts_end_reg) && buf_step3(par_end_reg) && buf_step3(stat_end_reg);
end

wire cfg_ok = cfg_ok_reg;

wire [KW-1:0] k_active = KW'(k_cfg);
wire [LEN_WIDTH-1:0] par_beats = par_beats_reg;
wire [LEN_WIDTH-1:0] pts_beats = pts_beats_reg;
wire [SLW-1:0] stat_beats = stat_beats_reg;

// ---------------------------------------------------------------- sequencer
localparam [2:0] S_IDLE = 3'd0, S_PARAM = 3'd1, S_POINTS = 3'd2, S_ABORT = 3'd3, S_END = 3'd4, S_CHECK = 3'd5;
// encoding kept as written: in one K_MAX = 128 levels run Yosys' re-encoded next-state logic was a
// 9-level path (docs/synthesis.md, where it stands)
(* fsm_encoding = "none" *)
reg [2:0] state_reg;
// state_reg == S_PARAM and == S_POINTS, in registers of their own (set and cleared with the
// state): the beat slice's consumer select and the consumers' TVALID then come from a register,
// not from a compare of the state in front of the slice's 129 register enables
reg in_param_reg, in_points_reg;
// state_reg == S_ABORT, in a register of its own too: the datapath's reset (dp_rst) is then one OR
// of two registers, not a compare of the state, in front of CollectStat's accumulator clear and
// every datapath register's reset
reg in_abort_reg;
// (in_param_reg || in_points_reg) && !wr_started_reg, kept with them: a read error can cancel the
// pass (dma_cancel is then one gate from registers in front of the read engine's cancel logic)
reg can_cancel_reg;
reg wr_started_reg;
reg [KW+3:0] word_cnt_reg;

wire dma_busy, dma_err, pl_busy, up_busy, wr_busy, wr_err;
wire core_valid, core_ready, core_last;
wire [63:0] core_data;
wire [3*BW_Z-1:0] pt_data;
wire pt_last, pt_valid, pt_ready;

wire go = state_reg == S_CHECK && cfg_ok;
wire param_done = in_param_reg && !dma_err && !dma_busy && !pl_busy;
// One read engine serves both reads: it starts on the parameter block at `go` (from S_CHECK) and on
// the point buffer at `param_done` (from S_PARAM). The address and length are selected by the state
// the engine is started FROM, one step ahead: S_PARAM selects the points, every other state the
// parameters.
wire dma_start = go || param_done;
wire [ADDR_WIDTH-1:0] dma_addr = in_param_reg ? pts_addr[ADDR_WIDTH-1:0] : par_addr[ADDR_WIDTH-1:0];
wire [LEN_WIDTH-1:0] dma_beats = in_param_reg ? pts_beats : par_beats;
// A read error cancels the pass before the writer starts. It cannot come later: the writer starts
// on the pass's last point into the core, so after the last read response, and the error flag is
// set on the response itself (a few cycles earlier: the beat still passes the read engine's FIFO,
// the beat buffer and point_unpack).
wire dma_cancel = can_cancel_reg && dma_err;
// The writer is started from a register, set on the edge that gives the core the pass's last point
// (and wr_started_reg with it): every read response has then arrived, so the read error flag is
// final (a pass that saw one was cancelled before), and the core presents its statistics only
// after that point (LATENCY + 7 cycles later in kmem_core.v; at any later cycle in its contract,
// formal/kmem_core_abs.v). Started there, the writer has its first burst length formed when the
// first word reaches it. (Started by the core's first word, as it was before issue 12's twelfth
// round, the start's fanout into every count of the writer hung on the core's TVALID and the read
// error flag: make timing's worst path of the IP then.)
wire pt_last_take = pt_valid && pt_ready && pt_last;
reg wr_start_reg;
wire wr_start = wr_start_reg;
wire dp_rst = rst || in_abort_reg;

always @(posedge clk) begin
    pass_begin_reg <= 1'b0;
    pass_end_reg <= 1'b0;
    wr_start_reg <= 1'b0;
    if (busy_reg) begin
        cycles_reg <= cycles_reg + 1'b1;
    end

    // DROPPED: snooped from the statistics stream on its way to the writer. The block is K records
    // of 8 words, then the trailer, whose word 0 is the count of far points (s = 0): word 8 * K.
    if (core_valid && core_ready) begin
        word_cnt_reg <= word_cnt_reg + 1'b1;
        if (word_cnt_reg == {1'b0, k_active, 3'b000}) begin
            dropped_reg <= core_data[31:0];
        end
    end

    case (state_reg)
        S_IDLE: begin
            if (start) begin
                busy_reg <= 1'b1;
                pass_begin_reg <= 1'b1;
                cycles_reg <= 32'd0;
                err_cfg_reg <= 1'b0;
                err_rd_reg <= 1'b0;
                err_wr_reg <= 1'b0;
                wr_started_reg <= 1'b0;
                word_cnt_reg <= {(KW+4){1'b0}};
                state_reg <= S_CHECK;
            end
        end
        S_CHECK: begin
            err_cfg_reg <= !cfg_ok;
            state_reg <= cfg_ok ? S_PARAM : S_END;
            in_param_reg <= cfg_ok;
            can_cancel_reg <= cfg_ok;
        end
        S_PARAM: begin
            if (dma_cancel) begin
                state_reg <= S_ABORT;
                in_abort_reg <= 1'b1;
                can_cancel_reg <= 1'b0;
                in_param_reg <= 1'b0;
            end else if (param_done) begin
                state_reg <= S_POINTS;
                in_param_reg <= 1'b0;
                in_points_reg <= 1'b1;
            end
        end
        S_POINTS: begin
            if (dma_cancel) begin
                state_reg <= S_ABORT;
                in_abort_reg <= 1'b1;
                can_cancel_reg <= 1'b0;
                in_points_reg <= 1'b0;
            end else if (!wr_started_reg) begin
                if (pt_last_take) begin  // dma_err would have taken the branch above
                    wr_start_reg <= 1'b1;
                    wr_started_reg <= 1'b1;
                    can_cancel_reg <= 1'b0;
                end
            end else if (!wr_start_reg && !wr_busy) begin
                // the writer's busy rises the cycle after its start: not done in that cycle
                err_wr_reg <= wr_err;
                state_reg <= S_END;
                in_points_reg <= 1'b0;
            end
        end
        S_ABORT: begin
            err_rd_reg <= 1'b1;
            if (!dma_busy) begin
                state_reg <= S_END;
                in_abort_reg <= 1'b0;
            end
        end
        default: begin  // S_END
            busy_reg <= 1'b0;
            pass_end_reg <= 1'b1;
            state_reg <= S_IDLE;
        end
    endcase

    if (rst) begin
        state_reg <= S_IDLE;
        in_param_reg <= 1'b0;
        in_points_reg <= 1'b0;
        in_abort_reg <= 1'b0;
        can_cancel_reg <= 1'b0;
        busy_reg <= 1'b0;
        pass_begin_reg <= 1'b0;
        pass_end_reg <= 1'b0;
        err_cfg_reg <= 1'b0;
        err_rd_reg <= 1'b0;
        err_wr_reg <= 1'b0;
        wr_started_reg <= 1'b0;
        wr_start_reg <= 1'b0;
        cycles_reg <= 32'd0;
        dropped_reg <= 32'd0;
        word_cnt_reg <= {(KW+4){1'b0}};
    end
end

// ---------------------------------------------------------------- GetData: AXI4 reads
// The read engine's beats reach param_load and point_unpack through a two-word ping-pong buffer:
// their TREADY (a record or point count's lane logic, chosen by the state) then ends at the
// buffer's read pointer and occupancy flags, not at the read engine's output register, nor (as
// with the register slice it replaces, whose output word it enabled) at DATA_WIDTH + 1 enables.
// The handshake is the slice's, cycle for cycle (formal/axis_pingpong.sby). dp_rst clears it with
// them (S_ABORT), so a cancelled pass leaves no beat in it.
wire [DATA_WIDTH-1:0] dma_data, beat_data;
wire dma_user_unused, dma_last, dma_valid, dma_ready;
wire beat_last_unused, beat_valid, beat_ready;
wire pl_ready, up_ready;
assign beat_ready = in_param_reg ? pl_ready : up_ready;

axi_rd_dma #(
    .DATA_WIDTH(DATA_WIDTH), .ADDR_WIDTH(ADDR_WIDTH), .ID_WIDTH(ID_WIDTH), .LEN_WIDTH(LEN_WIDTH),
    .MAX_BURST_LEN(MAX_BURST_LEN),
    .FIFO_DEPTH(RD_FIFO_DEPTH)
) rd_inst (
    .clk(clk), .rst(rst),
    .start(dma_start), .addr(dma_addr), .beats(dma_beats), .cancel(dma_cancel), .busy(dma_busy), .err(dma_err),
    .m_axis_tdata(dma_data), .m_axis_tuser(dma_user_unused), .m_axis_tlast(dma_last),
    .m_axis_tvalid(dma_valid), .m_axis_tready(dma_ready),
    .m_axi_arid(m_axi_arid), .m_axi_araddr(m_axi_araddr), .m_axi_arlen(m_axi_arlen), .m_axi_arsize(m_axi_arsize),
    .m_axi_arburst(m_axi_arburst), .m_axi_arvalid(m_axi_arvalid), .m_axi_arready(m_axi_arready),
    .m_axi_rid(m_axi_rid), .m_axi_rdata(m_axi_rdata), .m_axi_rresp(m_axi_rresp), .m_axi_rlast(m_axi_rlast),
    .m_axi_rvalid(m_axi_rvalid), .m_axi_rready(m_axi_rready)
);

axis_pingpong #(
    .DATA_WIDTH(DATA_WIDTH)
) beat_buf_inst (
    .clk(clk), .rst(dp_rst),
    .s_axis_tdata(dma_data), .s_axis_tlast(dma_last), .s_axis_tvalid(dma_valid), .s_axis_tready(dma_ready),
    .m_axis_tdata(beat_data), .m_axis_tlast(beat_last_unused), .m_axis_tvalid(beat_valid),
    .m_axis_tready(beat_ready)
);

assign m_axi_arlock = 1'b0;
assign m_axi_arcache = 4'b0011;
assign m_axi_arprot = 3'b000;

// ---------------------------------------------------------------- parameter load
wire param_wr_en;
wire [KIW-1:0] param_wr_k;
wire [3*BW_MU-1:0] param_wr_mu;
wire [3*BW_RSTD-1:0] param_wr_rstd;
wire [BW_PI-1:0] param_wr_w;

param_load #(
    .DATA_WIDTH(DATA_WIDTH), .K_MAX(K_MAX), .BW_MU(BW_MU), .BW_RSTD(BW_RSTD), .BW_PI(BW_PI), .EB(EBP)
) param_load_inst (
    .clk(clk), .rst(dp_rst),
    .start(go), .k(k_active), .busy(pl_busy),
    .s_axis_tdata(beat_data), .s_axis_tvalid(beat_valid && in_param_reg), .s_axis_tready(pl_ready),
    .param_wr_en(param_wr_en), .param_wr_k(param_wr_k), .param_wr_mu(param_wr_mu),
    .param_wr_rstd(param_wr_rstd), .param_wr_w(param_wr_w)
);

// ---------------------------------------------------------------- GetData: points
point_unpack #(
    .DATA_WIDTH(DATA_WIDTH), .BW_Z(BW_Z), .EB(EBZ), .N_WIDTH(NW)
) point_unpack_inst (
    .clk(clk), .rst(dp_rst),
    .start(param_done), .n(NW'(n_cfg)), .busy(up_busy),
    .s_axis_tdata(beat_data), .s_axis_tvalid(beat_valid && in_points_reg), .s_axis_tready(up_ready),
    .m_axis_tdata(pt_data), .m_axis_tlast(pt_last), .m_axis_tvalid(pt_valid), .m_axis_tready(pt_ready)
);

// ---------------------------------------------------------------- core
kmem_core #(
    .K_MAX(K_MAX), .BW_Z(BW_Z), .BW_MU(BW_MU), .BW_RSTD(BW_RSTD), .BW_PI(BW_PI), .BW_G(BW_G),
    .BW_DIST(BW_DIST), .BW_L(BW_L), .BW_R(BW_R), .BW_S(BW_S), .SH_MU(SH_MU), .SH_U(SH_U), .SH_LUT(SH_LUT),
    .SH_A_MAX(SH_A_MAX), .SH_TAU(SH_TAU), .ACC_ETA(ACC_ETA), .ACC_RHO(ACC_RHO), .ACC_TAU(ACC_TAU), .CNT_WIDTH(NW),
    .PACK_RZ(PACK_RZ), .A_DSP27(A_DSP27), .PHI_LOGIC(PHI_LOGIC)
) core_inst (
    .clk(clk), .rst(dp_rst), .alg(alg), .k_active(k_active), .g_shift(g_shift), .a_shift(a_shift),
    .km_shift(km_shift),
    .param_wr_en(param_wr_en), .param_wr_k(param_wr_k), .param_wr_mu(param_wr_mu),
    .param_wr_rstd(param_wr_rstd), .param_wr_w(param_wr_w),
    .s_axis_tdata(pt_data), .s_axis_tlast(pt_last), .s_axis_tvalid(pt_valid), .s_axis_tready(pt_ready),
    .m_axis_tdata(core_data), .m_axis_tlast(core_last), .m_axis_tvalid(core_valid), .m_axis_tready(core_ready)
);

// ---------------------------------------------------------------- statistics writer
// behind a two-word ping-pong buffer: the writer's TREADY (its burst and beat bookkeeping, with
// WREADY) would otherwise reach into CollectStat's readout, whose emit it gates, and its TVALID into
// the writer; the buffer registers both directions (one cycle more on the block, none per word),
// and the writer's TREADY moves only its read pointer and occupancy flags (with the register slice
// it replaces, the enables of its 65-bit output word; the same handshake, formal/axis_pingpong.sby)
wire [63:0] wr_data;
wire wr_last, wr_valid, wr_ready;

axis_pingpong #(
    .DATA_WIDTH(64)
) stat_buf_inst (
    .clk(clk), .rst(dp_rst),
    .s_axis_tdata(core_data), .s_axis_tlast(core_last), .s_axis_tvalid(core_valid), .s_axis_tready(core_ready),
    .m_axis_tdata(wr_data), .m_axis_tlast(wr_last), .m_axis_tvalid(wr_valid), .m_axis_tready(wr_ready)
);

stat_writer #(
    .DATA_WIDTH(DATA_WIDTH), .ADDR_WIDTH(ADDR_WIDTH), .ID_WIDTH(ID_WIDTH), .LEN_WIDTH(SLW),
    .MAX_BURST_LEN(MAX_BURST_LEN)
) stat_writer_inst (
    .clk(clk), .rst(dp_rst),
    .start(wr_start), .addr(stat_addr[ADDR_WIDTH-1:0]), .beats(stat_beats), .busy(wr_busy), .err(wr_err),
    .s_axis_tdata(wr_data), .s_axis_tlast(wr_last), .s_axis_tvalid(wr_valid), .s_axis_tready(wr_ready),
    .m_axi_awid(m_axi_awid), .m_axi_awaddr(m_axi_awaddr), .m_axi_awlen(m_axi_awlen), .m_axi_awsize(m_axi_awsize),
    .m_axi_awburst(m_axi_awburst), .m_axi_awvalid(m_axi_awvalid), .m_axi_awready(m_axi_awready),
    .m_axi_wdata(m_axi_wdata), .m_axi_wstrb(m_axi_wstrb), .m_axi_wlast(m_axi_wlast),
    .m_axi_wvalid(m_axi_wvalid), .m_axi_wready(m_axi_wready),
    .m_axi_bid(m_axi_bid), .m_axi_bresp(m_axi_bresp), .m_axi_bvalid(m_axi_bvalid), .m_axi_bready(m_axi_bready)
);

assign m_axi_awlock = 1'b0;
assign m_axi_awcache = 4'b0011;
assign m_axi_awprot = 3'b000;

`ifndef SYNTHESIS
// The check's timing argument, checked in simulation and in the sequencer's proof (S8 of
// formal/kmem_top_props.vh; docs/verification.md): in S_CHECK the registered result equals the
// check of the configuration as it is now, written directly from its definition (the register
// steps above share none of it).
function buf_fits;  // a 64-byte aligned buffer at a of size bytes, wholly below 2^ADDR_WIDTH
    input [63:0] a, size;
    begin
        buf_fits = a[5:0] == 6'd0 && {1'b0, a} + {1'b0, size} <= (65'd1 << ADDR_WIDTH);
    end
endfunction

wire cfg_check_stale = cfg_ok_reg != (k_cfg != 16'd0 && k_cfg <= 16'(K_MAX) && n_cfg != 32'd0
                                      && n_cfg <= (32'd1 << LOG2_N_MAX)
                                      && buf_fits(pts_addr, pts_bytes) && buf_fits(par_addr, par_bytes)
                                      && buf_fits(stat_addr, stat_bytes));
`ifdef FORMAL_KMEM_TOP
`include "kmem_top_props.vh"
`else
always @(posedge clk) begin
    if (!rst && state_reg == S_CHECK && cfg_check_stale) begin
        $fatal(1, "kmem_top: the configuration check is stale in S_CHECK (%m)");
    end
end
`endif
`endif

// verilator lint_off UNUSED
wire unused = &{1'b0, dma_user_unused, beat_last_unused, up_busy, n_cfg, k_cfg,
                pts_addr, par_addr, stat_addr};
// verilator lint_on UNUSED

endmodule

`resetall
