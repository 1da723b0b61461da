`resetall
`timescale 1ns / 1ps
`default_nettype none

/*
 * Control: the AXI-Lite slave and register file of kmem_top (docs/registers.md,
 * offsets and fields from rtl/kmem_regs.vh, generated from rtl/kmem_regs.rdl).
 *
 * One read and one write in flight; a write needs AW and W (taken in the same
 * cycle), wstrb selects bytes. A write taken is held a cycle with its offset
 * decoded (one flag per register) and applied in the next, when its response
 * is decided: no offset compare sits in front of a register's enable. A read
 * taken is held likewise (its offset registered) and the register file read in
 * two registered steps: R is valid three cycles after AR, with the value the
 * register had in the cycle after AR.
 * Responses:
 *   OKAY    done;
 *   SLVERR  a write to a read-only register, or any write except to STATUS
 *           while a pass is busy (the register keeps its value and
 *           STATUS.REFUSED is set): a start while busy is refused, not queued;
 *   DECERR  an unmapped offset (reads return 0).
 * Writing CTRL with START = 1 (while idle) pulses `start` for one cycle; the
 * pass then runs with the registers as they are, since they cannot change until
 * it ends. The status bits come from the sequencer: `pass_begin` clears DONE
 * and the error bits, `pass_end` sets DONE and the error bits given with it.
 * irq = DONE && IRQ_EN (level; cleared by writing 1 to STATUS.DONE).
 */
module kmem_regs #
(
    parameter K_MAX = 4,
    parameter LOG2_N_MAX = 20,
    parameter BEAT_BYTES = 16,
    parameter ADDR_WIDTH = 40,
    // widths shown in CONFIG1
    parameter BW_Z = 8,
    parameter BW_MU = 8,
    parameter BW_RSTD = 8,
    parameter BW_PI = 8,
    parameter BW_G = 16,
    parameter BW_R = 8,
    // must equal REGS_ADDR_WIDTH of kmem_regs.vh
    parameter AXIL_ADDR_WIDTH = 8
)
(
    input  wire                        clk,
    input  wire                        rst,

    /*
     * AXI-Lite slave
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
     * Configuration out
     */
    output wire                        start,
    output wire                        alg,
    output wire [31:0]                 n,
    output wire [15:0]                 k,
    output wire [5:0]                  g_shift,
    output wire [5:0]                  a_shift,
    output wire [5:0]                  km_shift,
    output wire [63:0]                 pts_addr,
    output wire [63:0]                 par_addr,
    output wire [63:0]                 stat_addr,
    output wire                        irq,

    /*
     * Status in
     */
    input  wire                        busy,
    input  wire                        pass_begin,
    input  wire                        pass_end,
    input  wire                        err_cfg,
    input  wire                        err_rd,
    input  wire                        err_wr,
    input  wire [31:0]                 cycles,
    input  wire [31:0]                 dropped
);

`include "kmem_regs.vh"

initial begin
    if (AXIL_ADDR_WIDTH != REGS_ADDR_WIDTH) begin
        $error("AXIL_ADDR_WIDTH must be %0d (instance %m)", REGS_ADDR_WIDTH);
        $finish;
    end
end

localparam [1:0] RESP_OKAY = 2'b00, RESP_SLVERR = 2'b10, RESP_DECERR = 2'b11;

reg alg_reg, irq_en_reg;
reg [31:0] n_reg;
reg [15:0] k_reg;
reg [5:0] g_shift_reg, a_shift_reg, km_shift_reg;
reg [31:0] pts_lo_reg, pts_hi_reg, par_lo_reg, par_hi_reg, stat_lo_reg, stat_hi_reg;
reg done_reg, err_cfg_reg, err_rd_reg, err_wr_reg, refused_reg;
reg start_reg;

reg bvalid_reg;
reg [1:0] bresp_reg;
reg rvalid_reg;
reg [1:0] rresp_reg;
reg [31:0] rdata_reg;

assign start = start_reg;
assign alg = alg_reg;
assign n = n_reg;
assign k = k_reg;
assign g_shift = g_shift_reg;
assign a_shift = a_shift_reg;
assign km_shift = km_shift_reg;
assign pts_addr = {pts_hi_reg, pts_lo_reg};
assign par_addr = {par_hi_reg, par_lo_reg};
assign stat_addr = {stat_hi_reg, stat_lo_reg};
assign irq = done_reg && irq_en_reg;

// a start is busy from the cycle it is written
wire busy_now = busy || start_reg;

// ---------------------------------------------------------------- write channel
// the writable registers, one select flag each, in this order
localparam W_CTRL = 0, W_N = 1, W_K = 2, W_G_SHIFT = 3, W_A_SHIFT = 4, W_KM_SHIFT = 5, W_PTS_LO = 6,
           W_PTS_HI = 7, W_PAR_LO = 8, W_PAR_HI = 9, W_STAT_LO = 10, W_STAT_HI = 11, W_REGS = 12;

function [W_REGS-1:0] cfg_select;  // the configuration register at an offset (none: 0)
    input [REGS_ADDR_WIDTH-1:0] a;
    begin
        cfg_select = {W_REGS{1'b0}};
        case (a)
            REG_CTRL: cfg_select[W_CTRL] = 1'b1;
            REG_N: cfg_select[W_N] = 1'b1;
            REG_K: cfg_select[W_K] = 1'b1;
            REG_G_SHIFT: cfg_select[W_G_SHIFT] = 1'b1;
            REG_A_SHIFT: cfg_select[W_A_SHIFT] = 1'b1;
            REG_KM_SHIFT: cfg_select[W_KM_SHIFT] = 1'b1;
            REG_PTS_LO: cfg_select[W_PTS_LO] = 1'b1;
            REG_PTS_HI: cfg_select[W_PTS_HI] = 1'b1;
            REG_PAR_LO: cfg_select[W_PAR_LO] = 1'b1;
            REG_PAR_HI: cfg_select[W_PAR_HI] = 1'b1;
            REG_STAT_LO: cfg_select[W_STAT_LO] = 1'b1;
            REG_STAT_HI: cfg_select[W_STAT_HI] = 1'b1;
            default: ;
        endcase
    end
endfunction

function read_only;
    input [REGS_ADDR_WIDTH-1:0] a;
    case (a)
        REG_ID, REG_VERSION, REG_CONFIG0, REG_CONFIG1, REG_CYCLES, REG_DROPPED: read_only = 1'b1;
        default: read_only = 1'b0;
    endcase
endfunction

// the write taken, held one cycle (req_valid_reg) with its offset decoded
reg req_valid_reg;
reg [W_REGS-1:0] req_sel_reg;
reg req_cfg_reg, req_status_reg, req_ro_reg;  // a configuration register, STATUS, read-only
// the held write sets CTRL.START (a write to CTRL, its byte 0 enabled, with the START bit), decoded
// when it is taken: START's next value is then one gate from registers (the held write, busy, START
// itself), not behind the configuration write enable, whose fanout is every configuration register
reg req_start_reg;
reg [31:0] req_data_reg;
reg [3:0] req_strb_reg;

wire wr = s_axil_awvalid && s_axil_wvalid && !req_valid_reg && !bvalid_reg;
assign s_axil_awready = wr;
assign s_axil_wready = wr;
assign s_axil_bvalid = bvalid_reg;
assign s_axil_bresp = bresp_reg;

wire [REGS_ADDR_WIDTH-1:0] waddr = {s_axil_awaddr[REGS_ADDR_WIDTH-1:2], 2'b00};
wire [W_REGS-1:0] wsel = cfg_select(waddr);  // the write's configuration register, decoded once

function [31:0] merge;
    input [31:0] old, data, mask;
    merge = (old & ~mask) | (data & mask);
endfunction

// the held write is applied (app) with the response decided now, busy as it is in this cycle
wire app = req_valid_reg;
wire [31:0] wmask = {{8{req_strb_reg[3]}}, {8{req_strb_reg[2]}}, {8{req_strb_reg[1]}}, {8{req_strb_reg[0]}}};
wire [1:0] wresp = req_status_reg ? RESP_OKAY
                 : req_cfg_reg ? (busy_now ? RESP_SLVERR : RESP_OKAY)
                 : req_ro_reg ? RESP_SLVERR : RESP_DECERR;
wire cfg_ok = app && !busy_now;  // a configuration write applies (its select says which)
wire [31:0] wd = req_data_reg & wmask;

always @(posedge clk) begin
    start_reg <= cfg_ok && req_start_reg;

    if (wr) begin
        req_sel_reg <= wsel;
        req_cfg_reg <= wsel != {W_REGS{1'b0}};
        req_start_reg <= wsel[W_CTRL] && s_axil_wstrb[0] && s_axil_wdata[CTRL_START];
        req_status_reg <= waddr == REG_STATUS;
        req_ro_reg <= read_only(waddr);
        req_data_reg <= s_axil_wdata;
        req_strb_reg <= s_axil_wstrb;
    end
    req_valid_reg <= wr;

    if (app) begin
        bvalid_reg <= 1'b1;
        bresp_reg <= wresp;
    end else if (s_axil_bready) begin
        bvalid_reg <= 1'b0;
    end

    if (cfg_ok) begin
        if (req_sel_reg[W_CTRL] && req_strb_reg[0]) begin
            alg_reg <= req_data_reg[CTRL_ALG];
            irq_en_reg <= req_data_reg[CTRL_IRQ_EN];
        end
        if (req_sel_reg[W_N]) n_reg <= merge(n_reg, req_data_reg, wmask);
        if (req_sel_reg[W_K]) k_reg <= 16'(merge({16'd0, k_reg}, req_data_reg, wmask));
        if (req_sel_reg[W_G_SHIFT]) g_shift_reg <= 6'(merge({26'd0, g_shift_reg}, req_data_reg, wmask));
        if (req_sel_reg[W_A_SHIFT]) a_shift_reg <= 6'(merge({26'd0, a_shift_reg}, req_data_reg, wmask));
        if (req_sel_reg[W_KM_SHIFT]) km_shift_reg <= 6'(merge({26'd0, km_shift_reg}, req_data_reg, wmask));
        if (req_sel_reg[W_PTS_LO]) pts_lo_reg <= merge(pts_lo_reg, req_data_reg, wmask);
        if (req_sel_reg[W_PTS_HI]) pts_hi_reg <= merge(pts_hi_reg, req_data_reg, wmask);
        if (req_sel_reg[W_PAR_LO]) par_lo_reg <= merge(par_lo_reg, req_data_reg, wmask);
        if (req_sel_reg[W_PAR_HI]) par_hi_reg <= merge(par_hi_reg, req_data_reg, wmask);
        if (req_sel_reg[W_STAT_LO]) stat_lo_reg <= merge(stat_lo_reg, req_data_reg, wmask);
        if (req_sel_reg[W_STAT_HI]) stat_hi_reg <= merge(stat_hi_reg, req_data_reg, wmask);
    end

    // STATUS: write 1 to clear DONE and REFUSED
    if (app && req_status_reg) begin
        if (wd[STATUS_DONE]) done_reg <= 1'b0;
        if (wd[STATUS_REFUSED]) refused_reg <= 1'b0;
    end
    if (app && wresp == RESP_SLVERR && busy_now) begin
        refused_reg <= 1'b1;
    end

    if (pass_begin) begin
        done_reg <= 1'b0;
        err_cfg_reg <= 1'b0;
        err_rd_reg <= 1'b0;
        err_wr_reg <= 1'b0;
    end
    if (pass_end) begin
        done_reg <= 1'b1;
        err_cfg_reg <= err_cfg;
        err_rd_reg <= err_rd;
        err_wr_reg <= err_wr;
    end

    if (rst) begin
        start_reg <= 1'b0;
        req_valid_reg <= 1'b0;
        bvalid_reg <= 1'b0;
        bresp_reg <= RESP_OKAY;
        alg_reg <= 1'b0;
        irq_en_reg <= 1'b0;
        n_reg <= 32'd0;
        k_reg <= 16'd0;
        g_shift_reg <= 6'd0;
        a_shift_reg <= 6'd0;
        km_shift_reg <= 6'd0;
        pts_lo_reg <= 32'd0;
        pts_hi_reg <= 32'd0;
        par_lo_reg <= 32'd0;
        par_hi_reg <= 32'd0;
        stat_lo_reg <= 32'd0;
        stat_hi_reg <= 32'd0;
        done_reg <= 1'b0;
        err_cfg_reg <= 1'b0;
        err_rd_reg <= 1'b0;
        err_wr_reg <= 1'b0;
        refused_reg <= 1'b0;
    end
end

// ---------------------------------------------------------------- read channel
// A read taken is held (its offset in raddr_reg) and the register file read in two registered
// steps: in the first cycle after AR each group of eight words selects the word at the offset's
// low bits (rpart_reg), in the second the offset's high bits select a group. The read
// multiplexer is then two short selects, each from registers. RVALID rises three cycles after AR,
// with the value the register had in the cycle after AR.
localparam GW = REGS_ADDR_WIDTH - 5;  // offset bits above a group of eight words
localparam NG = 1 << GW;

initial begin
    if (REGS_ADDR_WIDTH < 6) begin
        $error("REGS_ADDR_WIDTH must be at least 6 (instance %m)");
        $finish;
    end
end

reg rd_held_reg, rd_sel_reg;  // the read in its first and second cycle after AR
reg [REGS_ADDR_WIDTH-1:0] raddr_reg;
reg [NG*34-1:0] rpart_reg;    // each group's {RRESP, RDATA} at the offset's low bits

wire rd = s_axil_arvalid && !rd_held_reg && !rd_sel_reg && !rvalid_reg;
assign s_axil_arready = rd;
assign s_axil_rvalid = rvalid_reg;
assign s_axil_rresp = rresp_reg;
assign s_axil_rdata = rdata_reg;

// {RRESP, RDATA} of a read at offset a
function [33:0] read_word;
    input [REGS_ADDR_WIDTH-1:0] a;
    reg [31:0] w;
    reg [1:0] resp;
    begin
        w = 32'd0;
        resp = RESP_OKAY;
        case (a)
            REG_ID: w = REGS_ID_VALUE;
            REG_VERSION: begin
                w[VERSION_SPEC +: VERSION_SPEC_W] = REGS_SPEC_VERSION;
                w[VERSION_REV +: VERSION_REV_W] = REGS_IP_REVISION;
            end
            REG_CONFIG0: begin
                w[CONFIG0_K_MAX +: CONFIG0_K_MAX_W] = CONFIG0_K_MAX_W'(K_MAX);
                w[CONFIG0_LOG2_N_MAX +: CONFIG0_LOG2_N_MAX_W] = CONFIG0_LOG2_N_MAX_W'(LOG2_N_MAX);
                w[CONFIG0_BEAT_BYTES +: CONFIG0_BEAT_BYTES_W] = CONFIG0_BEAT_BYTES_W'(BEAT_BYTES);
                w[CONFIG0_ADDR_WIDTH +: CONFIG0_ADDR_WIDTH_W] = CONFIG0_ADDR_WIDTH_W'(ADDR_WIDTH);
            end
            REG_CONFIG1: begin
                w[CONFIG1_BW_Z +: CONFIG1_BW_Z_W] = CONFIG1_BW_Z_W'(BW_Z);
                w[CONFIG1_BW_MU +: CONFIG1_BW_MU_W] = CONFIG1_BW_MU_W'(BW_MU);
                w[CONFIG1_BW_RSTD +: CONFIG1_BW_RSTD_W] = CONFIG1_BW_RSTD_W'(BW_RSTD);
                w[CONFIG1_BW_PI +: CONFIG1_BW_PI_W] = CONFIG1_BW_PI_W'(BW_PI);
                w[CONFIG1_BW_G +: CONFIG1_BW_G_W] = CONFIG1_BW_G_W'(BW_G);
                w[CONFIG1_BW_R +: CONFIG1_BW_R_W] = CONFIG1_BW_R_W'(BW_R);
            end
            REG_CTRL: begin
                w[CTRL_ALG] = alg_reg;
                w[CTRL_IRQ_EN] = irq_en_reg;
            end
            REG_STATUS: begin
                w[STATUS_BUSY] = busy_now;
                w[STATUS_DONE] = done_reg;
                w[STATUS_ERR_CFG] = err_cfg_reg;
                w[STATUS_ERR_RD] = err_rd_reg;
                w[STATUS_ERR_WR] = err_wr_reg;
                w[STATUS_REFUSED] = refused_reg;
            end
            REG_N: w = n_reg;
            REG_K: w = {16'd0, k_reg};
            REG_G_SHIFT: w = {26'd0, g_shift_reg};
            REG_A_SHIFT: w = {26'd0, a_shift_reg};
            REG_KM_SHIFT: w = {26'd0, km_shift_reg};
            REG_PTS_LO: w = pts_lo_reg;
            REG_PTS_HI: w = pts_hi_reg;
            REG_PAR_LO: w = par_lo_reg;
            REG_PAR_HI: w = par_hi_reg;
            REG_STAT_LO: w = stat_lo_reg;
            REG_STAT_HI: w = stat_hi_reg;
            REG_CYCLES: w = cycles;
            REG_DROPPED: w = dropped;
            default: resp = RESP_DECERR;
        endcase
        read_word = {resp, w};
    end
endfunction

integer g;
always @(posedge clk) begin
    if (rd) begin
        raddr_reg <= {s_axil_araddr[REGS_ADDR_WIDTH-1:2], 2'b00};
    end
    rd_held_reg <= rd;
    rd_sel_reg <= rd_held_reg;

    if (rd_held_reg) begin
        for (g = 0; g < NG; g = g + 1) begin
            rpart_reg[g*34 +: 34] <= read_word({GW'(g), raddr_reg[4:2], 2'b00});
        end
    end

    if (rd_sel_reg) begin
        rvalid_reg <= 1'b1;
        {rresp_reg, rdata_reg} <= rpart_reg[raddr_reg[REGS_ADDR_WIDTH-1:5]*34 +: 34];
    end else if (s_axil_rready) begin
        rvalid_reg <= 1'b0;
    end

    if (rst) begin
        rd_held_reg <= 1'b0;
        rd_sel_reg <= 1'b0;
        rvalid_reg <= 1'b0;
        rresp_reg <= RESP_OKAY;
        rdata_reg <= 32'd0;
    end
end

`ifdef FORMAL_KMEM_REGS
`include "kmem_regs_props.vh"
`endif

// verilator lint_off UNUSED
wire unused = &{1'b0, s_axil_awprot, s_axil_arprot, s_axil_awaddr[1:0], s_axil_araddr[1:0], raddr_reg[1:0]};
// verilator lint_on UNUSED

endmodule

`resetall
