`resetall
`timescale 1ns / 1ps
`default_nettype none

/*
 * KmEM core: CalProb -> AllocateResp -> CollectStat, with the point FIFO that
 * carries each point to CollectStat while its responsibilities are computed
 * (paper Fig. 2, Algorithm 3 lines 9-11).
 *
 * One point stream in (tlast on the last point of a pass), one statistics
 * stream out (the statistics block of docs/numerics.md section 9, 64-bit words,
 * tlast on the last), a parameter write port, and the per-pass settings alg
 * (0 EM, 1 K-means), k_active (1..K_MAX), g_shift (G_SHIFT), a_shift (A_SHIFT)
 * and km_shift (KM_SHIFT). The settings
 * and the parameters must not change while a pass is in flight.
 * Throughput: one point per clock. A pass of N points with no stalls ends
 * (last statistics word taken) N - 1 + LATENCY + 7 + (k_active + 1) * 8 cycles
 * after its first point is accepted, LATENCY = 18 + clog2(K_MAX) + 24 (CalProb +
 * AllocateResp), the 7 being CollectStat's accumulation drain and readout start.
 *
 * CalProb and AllocateResp run free: the core ties AllocateResp's m_axis_tready
 * high, so that their pipeline enables are constant and synthesis removes them
 * (no enable net fanning out to every pipeline register and multiplier of the
 * K_MAX components; docs/synthesis.md, timing). That is sound because
 * CollectStat can always take the responsibility word that comes out: (a) its
 * point is already in the point FIFO (it entered with the point, and the FIFO
 * holds the LATENCY + 4 points in flight), and (b) CollectStat is never in its
 * readout then, because the core refuses points from the tlast point taken to
 * the last statistics word taken (tail_reg), so only the pass's own points are
 * in flight while its block goes out. The modules keep their backpressure for
 * other uses (their testbenches stall them); here it cannot occur, which the
 * simulation check below and formal/kmem_core_props.vh (K7) assert. Only the
 * statistics block can be stalled, by m_axis_tready.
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
    // CollectStat's r z packing: 1 for 27 x 18 multipliers (DSP48E2), 0 for 18 x 18 (rtl/collect_stat.v)
    parameter PACK_RZ = 1,
    // CalProb's A Phi: 1 for 27 x 18 multipliers (one DSP48E2 and LUTs), 0 for 18 x 18 (rtl/calprob_pe.v)
    parameter A_DSP27 = 1,
    // CalProb's phi look-ups a PE reads from a table in logic instead of block RAM, 0..3 (rtl/calprob.v)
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

    /*
     * Parameter write port
     */
    input  wire                    param_wr_en,
    input  wire [KIW-1:0]          param_wr_k,
    input  wire [3*BW_MU-1:0]      param_wr_mu,
    input  wire [3*BW_RSTD-1:0]    param_wr_rstd,
    input  wire [BW_PI-1:0]        param_wr_w,

    /*
     * Points in
     */
    input  wire [3*BW_Z-1:0]       s_axis_tdata,
    input  wire                    s_axis_tlast,
    input  wire                    s_axis_tvalid,
    output wire                    s_axis_tready,

    /*
     * Statistics block out
     */
    output wire [63:0]             m_axis_tdata,
    output wire                    m_axis_tlast,
    output wire                    m_axis_tvalid,
    input  wire                    m_axis_tready
);

localparam KW = $clog2(K_MAX + 1);
localparam KIW = K_MAX > 1 ? $clog2(K_MAX) : 1;
localparam BW_V = BW_G + BW_L > BW_DIST ? BW_G + BW_L : BW_DIST;  // CalProb's word: {L, g} or D
localparam LATENCY = 18 + $clog2(K_MAX) + 24;
// the point FIFO covers the responsibility pipeline at full rate, with room to spare
localparam FIFO_DEPTH = 1 << $clog2(LATENCY + 4);

// ---------------------------------------------------------------- fork: CalProb and the point FIFO
wire cp_ready, pf_ready;
reg tail_reg;  // the pass's tlast point taken, its last statistics word not yet: no point taken
assign s_axis_tready = cp_ready && pf_ready && !tail_reg;

always @(posedge clk) begin
    if (s_axis_tvalid && s_axis_tready && s_axis_tlast) begin
        tail_reg <= 1'b1;
    end
    if (m_axis_tvalid && m_axis_tready && m_axis_tlast) begin
        tail_reg <= 1'b0;
    end
    if (rst) begin
        tail_reg <= 1'b0;
    end
end

wire [K_MAX*BW_V-1:0] cp_data;
wire cp_last, cp_valid, ar_ready;

calprob #(
    .K_MAX(K_MAX), .BW_Z(BW_Z), .BW_MU(BW_MU), .BW_RSTD(BW_RSTD), .BW_PI(BW_PI), .BW_G(BW_G),
    .BW_DIST(BW_DIST), .BW_L(BW_L), .SH_MU(SH_MU), .SH_U(SH_U), .SH_LUT(SH_LUT), .SH_A_MAX(SH_A_MAX),
    .A_DSP27(A_DSP27), .PHI_LOGIC(PHI_LOGIC)
) calprob_inst (
    .clk(clk), .rst(rst), .alg(alg), .g_shift(g_shift), .a_shift(a_shift), .km_shift(km_shift),
    .param_wr_en(param_wr_en), .param_wr_k(param_wr_k), .param_wr_mu(param_wr_mu),
    .param_wr_rstd(param_wr_rstd), .param_wr_w(param_wr_w),
    .s_axis_tdata(s_axis_tdata), .s_axis_tlast(s_axis_tlast),
    .s_axis_tvalid(s_axis_tvalid && pf_ready && !tail_reg), .s_axis_tready(cp_ready),
    .m_axis_tdata(cp_data), .m_axis_tlast(cp_last), .m_axis_tvalid(cp_valid), .m_axis_tready(ar_ready)
);

wire [3*BW_Z-1:0] pf_data;
wire pf_valid, cs_z_ready, pf_last_unused;

axis_fifo #(
    .DATA_WIDTH(3*BW_Z), .DEPTH(FIFO_DEPTH)
) point_fifo_inst (
    .clk(clk), .rst(rst),
    .s_axis_tdata(s_axis_tdata), .s_axis_tlast(s_axis_tlast),
    .s_axis_tvalid(s_axis_tvalid && cp_ready && !tail_reg), .s_axis_tready(pf_ready),
    .m_axis_tdata(pf_data), .m_axis_tlast(pf_last_unused), .m_axis_tvalid(pf_valid), .m_axis_tready(cs_z_ready)
);

// ---------------------------------------------------------------- AllocateResp
wire [K_MAX*BW_R-1:0] ar_data;
wire ar_drop, ar_last, ar_valid, cs_r_ready;

allocate_resp #(
    .K_MAX(K_MAX), .BW_G(BW_G), .BW_DIST(BW_DIST), .BW_L(BW_L), .BW_R(BW_R), .BW_S(BW_S)
) allocate_resp_inst (
    .clk(clk), .rst(rst), .alg(alg), .k_active(k_active),
    .s_axis_tdata(cp_data), .s_axis_tlast(cp_last), .s_axis_tvalid(cp_valid), .s_axis_tready(ar_ready),
    .m_axis_tdata(ar_data), .m_axis_tuser(ar_drop), .m_axis_tlast(ar_last), .m_axis_tvalid(ar_valid),
    .m_axis_tready(1'b1)  // CollectStat always takes it (header): the pipeline runs free
);

// ---------------------------------------------------------------- CollectStat
collect_stat #(
    .K_MAX(K_MAX), .BW_Z(BW_Z), .BW_R(BW_R), .SH_TAU(SH_TAU), .ACC_ETA(ACC_ETA), .ACC_RHO(ACC_RHO),
    .ACC_TAU(ACC_TAU), .CNT_WIDTH(CNT_WIDTH), .PACK_RZ(PACK_RZ)
) collect_stat_inst (
    .clk(clk), .rst(rst), .k_active(k_active),
    .s_r_axis_tdata(ar_data), .s_r_axis_tuser(ar_drop), .s_r_axis_tlast(ar_last), .s_r_axis_tvalid(ar_valid),
    .s_r_axis_tready(cs_r_ready),
    .s_z_axis_tdata(pf_data), .s_z_axis_tvalid(pf_valid), .s_z_axis_tready(cs_z_ready),
    .m_axis_tdata(m_axis_tdata), .m_axis_tlast(m_axis_tlast), .m_axis_tvalid(m_axis_tvalid),
    .m_axis_tready(m_axis_tready)
);

// the point FIFO's tlast is redundant: CollectStat ends the pass on the responsibility stream's
// verilator lint_off UNUSED
wire unused = &{1'b0, pf_last_unused, cs_r_ready};  // cs_r_ready: checked, not used (header)
// verilator lint_on UNUSED

`ifndef SYNTHESIS
`ifndef FORMAL
// The header's contract, checked in simulation (docs/verification.md): from the first point of a
// pass taken to its last statistics word taken, the settings hold and no parameter is written.
// In a formal run (read -formal defines FORMAL) it is an assumption of formal/kmem_core_props.vh
// and a property of the sequencer's proof (C1 in formal/kmem_core_abs.v).
wire [KW+18:0] contract_settings = {alg, k_active, g_shift, a_shift, km_shift};
reg [KW+18:0] contract_settings_reg;
reg contract_in_pass_reg;
always @(posedge clk) begin
    contract_settings_reg <= contract_settings;
    if (s_axis_tvalid && s_axis_tready) begin
        contract_in_pass_reg <= 1'b1;
    end
    if (m_axis_tvalid && m_axis_tready && m_axis_tlast) begin
        contract_in_pass_reg <= 1'b0;
    end
    if (!rst && contract_in_pass_reg && contract_settings != contract_settings_reg) begin
        $fatal(1, "kmem_core: contract broken: a pass setting changed while the pass was in flight (%m)");
    end
    if (!rst && contract_in_pass_reg && param_wr_en) begin
        $fatal(1, "kmem_core: contract broken: a parameter written while a pass was in flight (%m)");
    end
    if (rst) begin
        contract_in_pass_reg <= 1'b0;
    end
end

// The free-running pipeline's premise (header): CollectStat takes every responsibility word in
// the cycle it comes out. A word it could not take would be lost, so this is fatal.
always @(posedge clk) begin
    if (!rst && ar_valid && !cs_r_ready) begin
        $fatal(1, "kmem_core: a responsibility word came out while CollectStat could not take it (%m)");
    end
end
`endif
`endif

`ifdef FORMAL_KMEM_CORE
// ---------------------------------------------------------------- formal (formal/kmem_core.sby)
`include "kmem_core_props.vh"
`endif

endmodule

`resetall
