`resetall
`timescale 1ns / 1ps
`default_nettype none

/*
 * kmem_core replaced by its stream contract, for the sequencer proof of kmem_top
 * (formal/kmem_top.sby; never simulated or synthesised). Same ports and parameters.
 *
 * What the sequencer may rely on, and nothing more: the core takes points whenever
 * it likes (s_axis_tready free) until it has taken the one with tlast; then, after
 * any delay, it presents the statistics block, (k_active + 1) * 8 words of any value,
 * TVALID held with TDATA/TLAST stable until TREADY, gaps anywhere, TLAST on the last;
 * it then takes points again. rst returns it to taking points. Every behaviour of the
 * real core (rtl/kmem_core.v, simulated bit-exact against the model) is one of these, given
 * what this proof shows kmem_top does (C1 below; S7: no point offered after the N-th until
 * the block is out): formal/kmem_core.sby checks it of the real core (K1-K5, BMC).
 *
 * Asserted (the core's header contract, so the proof shows kmem_top keeps it):
 *   C1 from the first point of a pass taken to its last statistics word taken, the
 *      settings (alg, k_active, g_shift, a_shift, km_shift) do not change and no
 *      parameter is written (the same window as rtl/kmem_core.v's simulation check).
 */
module kmem_core #
(
    parameter K_MAX = 4,
    parameter BW_Z = 8,
    parameter BW_MU = 8,
    parameter BW_RSTD = 8,
    parameter BW_PI = 8,
    parameter BW_G = 16,
    parameter BW_DIST = 20,
    parameter BW_L = 11,
    parameter BW_R = 8,
    parameter BW_S = 24,
    parameter SH_MU = 0,
    parameter SH_U = -4,
    parameter SH_LUT = 5,
    parameter SH_A_MAX = 0,
    parameter SH_TAU = 0,
    parameter ACC_ETA = 28,
    parameter ACC_RHO = 36,
    parameter ACC_TAU = 42,
    parameter CNT_WIDTH = 21,
    parameter PACK_RZ = 1,
    parameter A_DSP27 = 1,
    parameter PHI_LOGIC = 1
)
(
    input  wire                    clk,
    input  wire                    rst,

    input  wire                    alg,
    input  wire [KW-1:0]           k_active,
    input  wire [5:0]              g_shift,
    input  wire [5:0]              a_shift,
    input  wire [5:0]              km_shift,

    input  wire                    param_wr_en,
    input  wire [KIW-1:0]          param_wr_k,
    input  wire [3*BW_MU-1:0]      param_wr_mu,
    input  wire [3*BW_RSTD-1:0]    param_wr_rstd,
    input  wire [BW_PI-1:0]        param_wr_w,

    input  wire [3*BW_Z-1:0]       s_axis_tdata,
    input  wire                    s_axis_tlast,
    input  wire                    s_axis_tvalid,
    output wire                    s_axis_tready,

    output wire [63:0]             m_axis_tdata,
    output wire                    m_axis_tlast,
    output wire                    m_axis_tvalid,
    input  wire                    m_axis_tready
);

localparam KW = $clog2(K_MAX + 1);
localparam KIW = K_MAX > 1 ? $clog2(K_MAX) : 1;

(* anyseq *) reg f_ready, f_show;
(* anyseq *) reg [63:0] f_data;

reg f_out_reg = 1'b0;       // the tlast point taken: the block is due
reg f_in_pass_reg = 1'b0;   // C1's window
reg f_valid_reg = 1'b0;
reg [63:0] f_data_reg = 64'd0;
reg [KW+3:0] f_word_reg = 0;

wire [KW+3:0] f_last_word = {1'b0, k_active, 3'b111};  // (k_active + 1) * 8 - 1
wire f_in_hs = s_axis_tvalid && s_axis_tready;
wire f_out_hs = m_axis_tvalid && m_axis_tready;

assign s_axis_tready = !f_out_reg && f_ready;
assign m_axis_tvalid = f_valid_reg;
assign m_axis_tdata = f_data_reg;
assign m_axis_tlast = f_valid_reg && f_word_reg == f_last_word;

always @(posedge clk) begin
    if (f_in_hs) begin
        f_in_pass_reg <= 1'b1;
        if (s_axis_tlast) begin
            f_out_reg <= 1'b1;
            f_word_reg <= 0;
        end
    end
    if (f_out_hs) begin
        f_valid_reg <= 1'b0;
        f_word_reg <= f_word_reg + 1'b1;
        if (m_axis_tlast) begin
            f_out_reg <= 1'b0;
            f_in_pass_reg <= 1'b0;
        end
    end
    if (f_out_reg && f_show && (!f_valid_reg || m_axis_tready) && !(f_out_hs && m_axis_tlast)) begin
        f_valid_reg <= 1'b1;
        f_data_reg <= f_data;
    end
    if (rst) begin
        f_out_reg <= 1'b0;
        f_in_pass_reg <= 1'b0;
        f_valid_reg <= 1'b0;
        f_word_reg <= 0;
    end
end

// C1: the header's contract
reg [KW+18:0] f_settings_reg = 0;
wire [KW+18:0] f_settings = {alg, k_active, g_shift, a_shift, km_shift};
always @(posedge clk) begin
    f_settings_reg <= f_settings;
end

always @(*) begin
    if (!rst && f_in_pass_reg) begin
        assert(f_settings == f_settings_reg);                                          // C1
        assert(!param_wr_en);
    end
end

`ifdef FORMAL_KMEM_TOP_FAIR
// the fair core of kmem_top_props.vh's S10: neither a point offered nor a statistics word due waits
// more than `FORMAL_KMEM_TOP_FAIR cycles in a row
reg [3:0] f_in_wait = 0, f_out_wait = 0;
always @(posedge clk) begin
    f_in_wait <= s_axis_tvalid && !f_out_reg && !f_ready && !rst ? f_in_wait + 1'b1 : 4'd0;
    f_out_wait <= f_out_reg && !f_valid_reg && !f_show && !rst ? f_out_wait + 1'b1 : 4'd0;
end
always @(*) begin
    if (f_in_wait >= 4'(`FORMAL_KMEM_TOP_FAIR)) assume(f_ready);
    if (f_out_wait >= 4'(`FORMAL_KMEM_TOP_FAIR)) assume(f_show);
end
`endif

// verilator lint_off UNUSED
wire unused = &{1'b0, param_wr_k, param_wr_mu, param_wr_rstd, param_wr_w, s_axis_tdata};
// verilator lint_on UNUSED

endmodule

`resetall
