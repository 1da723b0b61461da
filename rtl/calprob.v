`resetall
`timescale 1ns / 1ps
`default_nettype none

/*
 * CalProb (docs/numerics.md sections 3 and 5): K_MAX processing elements, one
 * point per clock.
 *
 * Per component k (a PE, gen_pe[k]), for the point z:
 *   d[j]  = z[j] - (mu[j] << SH_MU)
 *   EM:  u[j] = sat(rnd(|d[j]| * rstd[j], SH_U), 15 bits); phi[j] = PHI[u[j] >> SH_LUT]
 *        Phi = rnd(rnd(phi0 * phi1, 16) * phi2, 16); g = sat(rnd(A * Phi, g_shift), BW_G)
 *   Km:  D = sum_j d[j]^2 (exact)
 * and the output word k (BW_V bits) is g (alg = 0) or D (alg = 1).
 * A = sat(rnd(w * rstd0 * rstd1 * rstd2, SH_A), 32) is formed when the
 * parameters are written (param_wr_*), not per point. Parameters may be
 * written only while no point is in the pipeline (the core guarantees it).
 * Components k >= k_active produce words that AllocateResp ignores.
 * The pipeline advances when its output register is free (backpressure stalls
 * it, nothing is lost). tlast passes through.
 * The |d| product of stage 2 is shared: its second operand is rstd (EM) or |d|
 * (K-means), so each axis needs one multiplier for both modes.
 * Latency: 8 cycles (d; products; u and D; phi look-up; two Phi products; A*Phi;
 * g with its shift), from the input transfer to m_axis_tvalid.
 */
module calprob #
(
    parameter K_MAX = 4,
    parameter BW_Z = 8,
    parameter BW_MU = 8,
    parameter BW_RSTD = 8,
    parameter BW_PI = 8,
    parameter BW_G = 16,
    parameter BW_DIST = 20,
    // mu LSB = 2^SH_MU grid units
    parameter SH_MU = 0,
    // u = rnd(|d| * rstd, SH_U); negative: shift left
    parameter SH_U = -4,
    // LUT index = u >> SH_LUT
    parameter SH_LUT = 5,
    // A = rnd(w * r0 * r1 * r2, SH_A)
    parameter SH_A = 0
)
(
    input  wire                    clk,
    input  wire                    rst,

    // 0: EM, 1: K-means; and the g shift (G_SHIFT, 0..47) of this pass
    input  wire                    alg,
    input  wire [5:0]              g_shift,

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
     * g or D per component out
     */
    output wire [K_MAX*BW_V-1:0]   m_axis_tdata,
    output wire                    m_axis_tlast,
    output wire                    m_axis_tvalid,
    input  wire                    m_axis_tready
);

localparam BW_V = BW_G > BW_DIST ? BW_G : BW_DIST;
localparam KIW = K_MAX > 1 ? $clog2(K_MAX) : 1;
localparam BW_D = BW_Z + 1;
localparam BW_P = BW_D + BW_RSTD;  // |d| * rstd (|d| < 2^BW_Z + ...: BW_D bits unsigned suffice)
// one product per axis serves both modes: EM |d| * rstd, K-means |d| * |d| = d^2
localparam BW_MB = BW_RSTD > BW_D ? BW_RSTD : BW_D;
localparam BW_M = BW_D + BW_MB;
localparam BW_A = 32;
localparam BW_AF = BW_PI + 3 * BW_RSTD;
localparam STAGES = 8;

`include "phi_lut.vh"

initial begin
    if (K_MAX < 1 || BW_MU > BW_Z) begin
        $error("bad parameters (instance %m)");
        $finish;
    end
end

// ---------------------------------------------------------------- pipeline control
reg [STAGES-1:0] valid_reg;
reg [STAGES-1:0] last_reg;
wire advance = !valid_reg[STAGES-1] || m_axis_tready;
assign s_axis_tready = advance;
assign m_axis_tvalid = valid_reg[STAGES-1];
assign m_axis_tlast = last_reg[STAGES-1];

always @(posedge clk) begin
    if (advance) begin
        valid_reg <= {valid_reg[STAGES-2:0], s_axis_tvalid};
        last_reg <= {last_reg[STAGES-2:0], s_axis_tlast};
    end
    if (rst) begin
        valid_reg <= {STAGES{1'b0}};
    end
end

// amplitude of the parameters being written
wire [BW_AF-1:0] a_full = BW_AF'(param_wr_w) * BW_AF'(param_wr_rstd[0 +: BW_RSTD])
                        * BW_AF'(param_wr_rstd[BW_RSTD +: BW_RSTD]) * BW_AF'(param_wr_rstd[2*BW_RSTD +: BW_RSTD]);
wire [BW_AF:0] a_rnd = SH_A > 0 ? ({1'b0, a_full} + ((BW_AF+1)'(1) << (SH_A > 0 ? SH_A - 1 : 0))) >> SH_A
                                : {1'b0, a_full};
wire [BW_A-1:0] a_new = a_rnd > (BW_AF+1)'({BW_A{1'b1}}) ? {BW_A{1'b1}} : a_rnd[BW_A-1:0];

// ---------------------------------------------------------------- processing elements
genvar k, j;
generate
    for (k = 0; k < K_MAX; k = k + 1) begin : gen_pe
        reg signed [BW_MU-1:0] mu_reg [0:2];
        reg [BW_RSTD-1:0] rstd_reg [0:2];
        reg [BW_A-1:0] a_reg;

        always @(posedge clk) begin
            if (param_wr_en && param_wr_k == KIW'(k)) begin
                mu_reg[0] <= param_wr_mu[0 +: BW_MU];
                mu_reg[1] <= param_wr_mu[BW_MU +: BW_MU];
                mu_reg[2] <= param_wr_mu[2*BW_MU +: BW_MU];
                rstd_reg[0] <= param_wr_rstd[0 +: BW_RSTD];
                rstd_reg[1] <= param_wr_rstd[BW_RSTD +: BW_RSTD];
                rstd_reg[2] <= param_wr_rstd[2*BW_RSTD +: BW_RSTD];
                a_reg <= a_new;
            end
        end

        // stage 1: d
        reg signed [BW_D-1:0] d1 [0:2];
        // stage 2: |d| * rstd (EM) or |d| * |d| (K-means), one multiplier per axis
        reg [BW_M-1:0] m2 [0:2];
        // stage 3: u, D
        reg [14:0] u3 [0:2];
        reg [BW_DIST-1:0] dist3;
        // stage 4: phi; stage 5: t = phi0 phi1; stage 6: Phi; stage 7: A Phi; stage 8: out
        reg [15:0] phi4 [0:2];
        reg [15:0] t5, phi2_5;
        reg [15:0] big6;
        reg [BW_A+15:0] gf7;
        reg [BW_DIST-1:0] dist4, dist5, dist6, dist7;
        reg [BW_V-1:0] out8;

        for (j = 0; j < 3; j = j + 1) begin : gen_dim
            wire signed [BW_Z-1:0] zj = s_axis_tdata[j*BW_Z +: BW_Z];
            wire signed [BW_D-1:0] mu_g = BW_D'(mu_reg[j]) <<< SH_MU;
            wire [BW_D-1:0] mag = d1[j][BW_D-1] ? BW_D'(-d1[j]) : BW_D'(d1[j]);
            wire [BW_MB-1:0] m_b = alg ? BW_MB'(mag) : BW_MB'(rstd_reg[j]);
            wire [BW_P-1:0] p2 = m2[j][BW_P-1:0];  // EM: < 2^BW_P
            wire [BW_P+16:0] u_full = SH_U > 0 ? ({17'd0, p2} + ((BW_P+17)'(1) << (SH_U > 0 ? SH_U - 1 : 0))) >> SH_U
                                               : {17'd0, p2} << (SH_U < 0 ? -SH_U : 0);
            wire [14:0] idx_full = u3[j] >> SH_LUT;
            always @(posedge clk) begin
                if (advance) begin
                    d1[j] <= BW_D'(zj) - mu_g;
                    m2[j] <= BW_M'(mag) * BW_M'(m_b);
                    u3[j] <= u_full > (BW_P+17)'(15'h7fff) ? 15'h7fff : u_full[14:0];
                    phi4[j] <= idx_full < 15'd512 ? phi_lut(idx_full[8:0]) : 16'd0;
                end
            end
        end

        wire [31:0] t_full = phi4[0] * phi4[1];
        wire [31:0] big_full = t5 * phi2_5;
        wire [BW_A+15:0] g_prod = a_reg * big6;
        wire [BW_A+16:0] g_rnd = ({1'b0, gf7} + ((BW_A+17)'(1) << g_shift >> 1)) >> g_shift;
        wire [BW_G-1:0] g8 = g_rnd > (BW_A+17)'({BW_G{1'b1}}) ? {BW_G{1'b1}} : g_rnd[BW_G-1:0];

        always @(posedge clk) begin
            if (advance) begin
                dist3 <= BW_DIST'(m2[0]) + BW_DIST'(m2[1]) + BW_DIST'(m2[2]);
                dist4 <= dist3;
                t5 <= 16'((t_full + 32'd32768) >> 16);
                phi2_5 <= phi4[2];
                dist5 <= dist4;
                big6 <= 16'((big_full + 32'd32768) >> 16);
                dist6 <= dist5;
                gf7 <= g_prod;
                dist7 <= dist6;
                out8 <= alg ? BW_V'(dist7) : BW_V'(g8);
            end
        end

        assign m_axis_tdata[k*BW_V +: BW_V] = out8;
    end
endgenerate

endmodule

`resetall
