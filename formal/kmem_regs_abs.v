`resetall
`timescale 1ns / 1ps
`default_nettype none

/*
 * kmem_regs replaced by its proven contract, for the sequencer proof of kmem_top
 * (formal/kmem_top.sby; never simulated or synthesised). Same ports and parameters.
 *
 * The configuration outputs are free (the solver picks any values, the AXI-Lite port
 * is tied off), constrained only by what formal/kmem_regs.sby proves of the real
 * register file for every AXI-Lite master:
 *   L5  no configuration register changes in the cycle after one with busy or start;
 *   L7  START is a one-cycle pulse, never in the two cycles after reset, only in the
 *       cycle after one with neither busy nor start, and with every configuration register
 *       but CTRL's (ALG, IRQ_EN) unchanged from the two cycles before (the configuration
 *       check of kmem_top reads it three register steps late).
 * What the proof then shows holds for every register file that keeps that contract,
 * so for the real one. irq is free: the sequencer never reads it.
 */
module kmem_regs #
(
    parameter K_MAX = 4,
    parameter LOG2_N_MAX = 20,
    parameter BEAT_BYTES = 16,
    parameter ADDR_WIDTH = 40,
    parameter BW_Z = 8,
    parameter BW_MU = 8,
    parameter BW_RSTD = 8,
    parameter BW_PI = 8,
    parameter BW_G = 16,
    parameter BW_R = 8,
    parameter AXIL_ADDR_WIDTH = 8
)
(
    input  wire                        clk,
    input  wire                        rst,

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

    input  wire                        busy,
    input  wire                        pass_begin,
    input  wire                        pass_end,
    input  wire                        err_cfg,
    input  wire                        err_rd,
    input  wire                        err_wr,
    input  wire [31:0]                 cycles,
    input  wire [31:0]                 dropped
);

(* anyseq *) reg f_start, f_alg, f_irq;
(* anyseq *) reg [31:0] f_n;
(* anyseq *) reg [15:0] f_k;
(* anyseq *) reg [5:0] f_g_shift, f_a_shift, f_km_shift;
(* anyseq *) reg [63:0] f_pts_addr, f_par_addr, f_stat_addr;

assign start = f_start;
assign alg = f_alg;
assign n = f_n;
assign k = f_k;
assign g_shift = f_g_shift;
assign a_shift = f_a_shift;
assign km_shift = f_km_shift;
assign pts_addr = f_pts_addr;
assign par_addr = f_par_addr;
assign stat_addr = f_stat_addr;
assign irq = f_irq;

assign s_axil_awready = 1'b0;
assign s_axil_wready = 1'b0;
assign s_axil_bresp = 2'b00;
assign s_axil_bvalid = 1'b0;
assign s_axil_arready = 1'b0;
assign s_axil_rdata = 32'd0;
assign s_axil_rresp = 2'b00;
assign s_axil_rvalid = 1'b0;

wire [257:0] f_cfg_noctrl = {n, k, g_shift, a_shift, km_shift, pts_addr, par_addr, stat_addr};

// the previous cycle, in registers, so that the assumptions below are combinational: they then
// constrain every step of a trace, its last one included
// (and the one before it: f_*_d2)
reg f_past_valid = 1'b0;
reg f_rst_d = 1'b0, f_rst_d2 = 1'b0, f_hold_d = 1'b0, f_alg_d = 1'b0;
reg [257:0] f_cfg_d = 0, f_cfg_d2 = 0;
always @(posedge clk) begin
    f_past_valid <= 1'b1;
    f_rst_d <= rst;
    f_rst_d2 <= f_rst_d;
    f_hold_d <= busy || start;
    f_alg_d <= alg;
    f_cfg_d <= f_cfg_noctrl;
    f_cfg_d2 <= f_cfg_d;
end

always @(*) begin
    if (f_past_valid) begin
        if (f_rst_d || f_rst_d2) begin
            assume(!start);                                                             // L7
        end
        if (f_hold_d) begin
            assume(alg == f_alg_d && f_cfg_noctrl == f_cfg_d);                          // L5
        end
        if (start && !f_rst_d && !f_rst_d2) begin
            assume(!f_hold_d && f_cfg_noctrl == f_cfg_d && f_cfg_noctrl == f_cfg_d2);   // L7
        end
    end
end

// verilator lint_off UNUSED
wire unused = &{1'b0, s_axil_awaddr, s_axil_awprot, s_axil_awvalid, s_axil_wdata, s_axil_wstrb,
                s_axil_wvalid, s_axil_bready, s_axil_araddr, s_axil_arprot, s_axil_arvalid,
                s_axil_rready, pass_begin, pass_end, err_cfg, err_rd, err_wr, cycles, dropped};
// verilator lint_on UNUSED

endmodule

`resetall
