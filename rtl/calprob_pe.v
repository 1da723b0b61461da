`resetall
`timescale 1ns / 1ps
`default_nettype none

/*
 * One processing element of CalProb (docs/numerics.md sections 3, 4 and 5): the
 * value of one component for one point per clock, in 18 pipeline stages.
 *
 * For the point z:
 *   d[j]  = z[j] - (mu[j] << SH_MU)
 *   EM:  u[j] = sat(rnd(|d[j]| * rstd[j], SH_U), 15 bits); i[j] = min(u[j] >> SH_LUT, 511)
 *        phi[j] = PHI[i[j]]; Phi = rnd(rnd(phi0 * phi1, 16) * phi2, 16)
 *        g = sat(rnd(A * Phi, g_shift), BW_G): rtl/rnd_shift.v (its registers are stages 16 and 17)
 *        L = i0 + i1 + i2, or 2^BW_L - 1 if w = 0 (the far word: the L1 distance in sigma / 64;
 *        AllocateResp gives a point with every g = 0 to the component of least L)
 *   Km:  D = sum_j d[j]^2 << 2 km_shift[j] (exact: every axis in the finest axis' unit)
 * and the output word (BW_V bits) is {L, g} (alg = 0) or D (alg = 1).
 * The |d| product of stage 2 is shared: its second operand is rstd (EM) or |d|
 * (K-means), so each axis needs one multiplier for both modes.
 *
 * The phi table is outside the PE (CalProb's: a block RAM shared by two
 * look-ups, rtl/phi_rom.v, or the table in logic, rtl/phi_rom_lut.v, as its
 * PHI_LOGIC says): phi_addr is the stage-4 index, clamped to the last entry,
 * which reads 0 like every index beyond the table (pymodel/core/spec.py checks
 * it); phi_data is the ROM's output register, read with the same enable: stage 6
 * (stage 5 is the block RAM's own read register, or the logic ROM's address one).
 * Stages (registers named <what>_q<stage>): 1 |d| and the product's second operand; 2 the
 * product's operands; 3 prod; 4 u, and the first two axes' d^2 scaled and summed beside the
 * third's scaled; 5 the ROM read, dist, and the first two table indices summed beside the third;
 * 6 phi (the ROM's output register) and far; 7 the phi operands;
 * 8 phi0 phi1; 9 phi01 rounded; 10 the operands phi01, phi2; 11 phi01 phi2; 12 Phi rounded;
 * 13 the operand Phi; 14 A Phi as two partial products, A's high BW_AH bits times Phi and A's
 * low BW_AL bits times Phi; 15 their sum g_full; 16 g's coarse shift and 17 its rounding
 * (rnd_inst's two registers); 18 out.
 * Every product reads its operands straight from registers that nothing but a register feeds
 * (a DSP's input registers: A/B of a DSP48E2, the input registers of an ECP5 MULT18X18D), has
 * a register after it (M), and its rounding a stage of its own, so no stage holds more than
 * one multiplier or one adder, and no logic sits between a register and a multiplier. The one
 * exception is stage 14's low partial product with A_DSP27 (the default): A's low BW_AL = 6 bits
 * times Phi is a sum of six gated copies of Phi (a carry-save tree and one adder, no multiplier),
 * so that the high one, 26 x 16, is one DSP48E2 (a 27 x 18 signed multiplier holds both operands
 * unsigned) where A's two 16-bit halves took two: -1 DSP a component, the same g_full.
 * Every stage moves on `advance` (CalProb's pipeline control); the PE has no valid bits of its own.
 * The parameters (mu, rstd, whether w > 0) are written on wr_en, the amplitude
 * A = w rstd0 rstd1 rstd2 formed by CalProb on wr_a_en (a few cycles later).
 * The pass settings g_shift and km_shift are taken on wr_en too, into the PE's own registers:
 * a copy per PE, so that no one register drives the shifters of every PE (K times a shifter's
 * width of loads); they must be set before the parameters are written and hold until the
 * pass's last point (CalProb checks it in simulation; the core's contract implies it).
 */
module calprob_pe #
(
    // point coordinate bits (signed)
    parameter BW_Z = 8,
    // mean bits (signed), at most BW_Z
    parameter BW_MU = 8,
    // RStd = 1/sigma bits (unsigned)
    parameter BW_RSTD = 8,
    // g bits (unsigned)
    parameter BW_G = 16,
    // K-means squared-distance bits, with room for the KM_SHIFT scale
    parameter BW_DIST = 20,
    // far-word bits: the sum of three table indices, and the all-ones marker of w = 0
    parameter BW_L = 11,
    // amplitude bits
    parameter BW_A = 32,
    // A Phi's multipliers: 1, A's high 26 bits times Phi in one 27 x 18 signed multiplier (a
    // DSP48E2) and its low BW_A - 26 bits times Phi from LUTs; 0, A's two halves times Phi in two
    // multipliers (for 18 x 18 blocks, ECP5's MULT18X18D, where a 26 x 16 product is two blocks
    // and an adder)
    parameter A_DSP27 = 1,
    // mu LSB = 2^SH_MU grid units
    parameter SH_MU = 0,
    // u = rnd(|d| * rstd, SH_U); negative: shift left
    parameter SH_U = -4,
    // ROM index = u >> SH_LUT
    parameter SH_LUT = 5,
    // phi table: address and word width (rtl/phi_rom.v and phi_rom_lut.v check them against the table)
    parameter PHI_AW = 9,
    parameter PHI_BW = 16,
    // output word width: max(BW_G + BW_L, BW_DIST)
    parameter BW_V = BW_G + BW_L > BW_DIST ? BW_G + BW_L : BW_DIST
)
(
    input  wire                    clk,
    input  wire                    advance,

    // 0: EM, 1: K-means; the g shift and the K-means axis scales (x [1:0], y [3:2], z [5:4]) of this pass
    input  wire                    alg,
    input  wire [5:0]              g_shift,
    input  wire [5:0]              km_shift,

    // parameter write
    input  wire                    wr_en,
    input  wire [3*BW_MU-1:0]      wr_mu,
    input  wire [3*BW_RSTD-1:0]    wr_rstd,
    input  wire                    wr_live,
    // A, written apart (CalProb forms it over a few cycles after the write)
    input  wire                    wr_a_en,
    input  wire [BW_A-1:0]         wr_a,

    // the point entering stage 1
    input  wire [3*BW_Z-1:0]       z,

    // phi look-ups of the three axes
    output wire [3*PHI_AW-1:0]     phi_addr,
    input  wire [3*PHI_BW-1:0]     phi_data,

    // stage 18: {L, g} or D
    output wire [BW_V-1:0]         out
);

localparam BW_D = BW_Z + 1;
localparam BW_P = BW_D + BW_RSTD;  // |d| * rstd (|d| < 2^BW_Z + ...: BW_D bits unsigned suffice)
// one product per axis serves both modes: EM |d| * rstd, K-means |d| * |d| = d^2
localparam BW_MB = BW_RSTD > BW_D ? BW_RSTD : BW_D;
localparam BW_M = BW_D + BW_MB;
localparam BW_UI = 15;  // u, saturated
localparam [BW_UI-1:0] U_MAX = {BW_UI{1'b1}};
localparam [BW_UI-1:0] IDX_LAST = BW_UI'(2**PHI_AW - 1);
localparam [BW_L-1:0] L_DEAD = {BW_L{1'b1}};

initial begin
    if (BW_MU > BW_Z) begin
        $error("BW_MU (%0d) must not exceed BW_Z (%0d) (instance %m)", BW_MU, BW_Z);
        $finish;
    end
    if (BW_UI - SH_LUT < PHI_AW) begin
        $error("the ROM index u >> SH_LUT must cover PHI_AW = %0d bits (instance %m)", PHI_AW);
        $finish;
    end
    if (BW_L < PHI_AW + 2 || BW_V < BW_G + BW_L || BW_V < BW_DIST) begin
        $error("BW_L must hold three table indices and BW_V both modes' words (instance %m)");
        $finish;
    end
    if (A_DSP27 && BW_A <= 26) begin
        $error("A_DSP27 splits A (%0d bits) into 26 bits and the rest: BW_A must exceed 26 (instance %m)", BW_A);
        $finish;
    end
end

reg signed [BW_MU-1:0] mu_reg [0:2];
reg [BW_RSTD-1:0] rstd_reg [0:2];
reg live_reg;
reg [BW_A-1:0] a_reg;
reg [5:0] g_shift_reg, km_shift_reg;  // the pass settings, this PE's copy

always @(posedge clk) begin
    if (wr_en) begin
        mu_reg[0] <= wr_mu[0 +: BW_MU];
        mu_reg[1] <= wr_mu[BW_MU +: BW_MU];
        mu_reg[2] <= wr_mu[2*BW_MU +: BW_MU];
        rstd_reg[0] <= wr_rstd[0 +: BW_RSTD];
        rstd_reg[1] <= wr_rstd[BW_RSTD +: BW_RSTD];
        rstd_reg[2] <= wr_rstd[2*BW_RSTD +: BW_RSTD];
        live_reg <= wr_live;
        g_shift_reg <= g_shift;
        km_shift_reg <= km_shift;
    end
    if (wr_a_en) begin
        a_reg <= wr_a;
    end
end

// stage 1: |d| = |z - mu| and the product's second operand (rstd in EM, |d| in K-means);
// stage 2: the same, the product's operand registers
reg [BW_D-1:0] mag_q1 [0:2];
reg [BW_MB-1:0] mb_q1 [0:2];
reg [BW_D-1:0] mag_q2 [0:2];
reg [BW_MB-1:0] mb_q2 [0:2];
// stage 3: |d| * rstd (EM) or |d| * |d| (K-means), one multiplier per axis
reg [BW_M-1:0] prod_q3 [0:2];
// stage 4: u (EM); in K-means each axis' d^2 scaled, the first two summed, the third beside
// them; stage 5: D (one adder a stage); stage 6 on: D waits beside the phi chain
reg [BW_UI-1:0] u_q4 [0:2];
reg [BW_DIST-1:0] dsq01_q4, dsq2_q4;
// stage 5: the far word's first two indices summed, the third beside them (as D's three axes a
// stage earlier); stage 6: phi (the ROM's output registers) and the far word; stage 7: the phi
// products' operand registers; far and dist wait beside the phi chain
reg [BW_L-1:0] idx01_q5;
reg [PHI_AW-1:0] idx2_q5;
wire [PHI_BW-1:0] phi_q6 [0:2];
reg [PHI_BW-1:0] phi_q7 [0:2];
reg [BW_L-1:0] far_q [6:17];
reg [BW_DIST-1:0] dist_q [5:17];
// stages 8-13: phi0 phi1 and phi2; phi01 rounded; the operands phi01, phi2; phi01 phi2;
// Phi rounded; the operand Phi
reg [2*PHI_BW-1:0] t_q8;
reg [PHI_BW-1:0] phi2_q8, phi2_q9, phi2_q10;
reg [PHI_BW-1:0] phi01_q9, phi01_q10;
reg [2*PHI_BW-1:0] big_q11;
reg [PHI_BW-1:0] big_phi_q12, big_phi_q13;
// stage 14: A Phi as two partial products, A's high BW_AH bits times Phi (a multiplier) and its
// low BW_AL bits times Phi (A_DSP27: from LUTs and carry chains, else a multiplier); stage 15:
// their sum; stages 16 and 17: its shift (rnd_inst's registers); stage 18: the output word
localparam BW_AH = A_DSP27 ? 26 : BW_A - BW_A / 2;
localparam BW_AL = BW_A - BW_AH;
reg [BW_AH+PHI_BW-1:0] g_hi_q14;
reg [BW_A+PHI_BW-1:0] g_full_q15;
reg [BW_V-1:0] out_q18;

genvar j;
generate
    for (j = 0; j < 3; j = j + 1) begin : gen_dim
        wire signed [BW_Z-1:0] zj = z[j*BW_Z +: BW_Z];
        wire signed [BW_D-1:0] mu_g = BW_D'(mu_reg[j]) <<< SH_MU;
        // |d| from the two differences formed side by side: one subtractor and a multiplexer deep
        wire signed [BW_D-1:0] d_pos = BW_D'(zj) - mu_g;
        wire signed [BW_D-1:0] d_neg = mu_g - BW_D'(zj);
        wire [BW_D-1:0] mag = d_pos[BW_D-1] ? BW_D'(d_neg) : BW_D'(d_pos);
        wire [BW_P-1:0] p3 = prod_q3[j][BW_P-1:0];  // EM: < 2^BW_P
        wire [BW_P+16:0] u_full = SH_U > 0 ? ({17'd0, p3} + ((BW_P+17)'(1) << (SH_U > 0 ? SH_U - 1 : 0))) >> SH_U
                                           : {17'd0, p3} << (SH_U < 0 ? -SH_U : 0);
        wire [BW_UI-1:0] idx_full = u_q4[j] >> SH_LUT;
        assign phi_addr[j*PHI_AW +: PHI_AW] = PHI_AW'(idx_full > IDX_LAST ? IDX_LAST : idx_full);
        assign phi_q6[j] = phi_data[j*PHI_BW +: PHI_BW];
        always @(posedge clk) begin
            if (advance) begin
                mag_q1[j] <= mag;
                mb_q1[j] <= alg ? BW_MB'(mag) : BW_MB'(rstd_reg[j]);
                mag_q2[j] <= mag_q1[j];
                mb_q2[j] <= mb_q1[j];
                prod_q3[j] <= BW_M'(mag_q2[j]) * BW_M'(mb_q2[j]);
                u_q4[j] <= u_full > (BW_P+17)'(U_MAX) ? U_MAX : u_full[BW_UI-1:0];
                phi_q7[j] <= phi_q6[j];
            end
        end
    end
endgenerate

// g = sat(rnd(A Phi, g_shift), BW_G), its shift registered twice (stages 16 and 17)
wire [BW_G-1:0] g_q18;

rnd_shift #(
    .IN_WIDTH(BW_A + PHI_BW),
    .OUT_WIDTH(BW_G),
    .SHIFT_WIDTH(6)
)
rnd_inst (
    .clk(clk),
    .en(advance),
    .x(g_full_q15),
    .shift(g_shift_reg),
    .out(g_q18)
);

localparam [2*PHI_BW-1:0] PHI_HALF = (2*PHI_BW)'(1) << (PHI_BW - 1);
// K-means: each axis' d^2 in the finest axis' unit (BW_DIST leaves 2 * 3 bits for the scale)
wire [BW_DIST-1:0] dsq0 = BW_DIST'(prod_q3[0]) << {km_shift_reg[1:0], 1'b0};
wire [BW_DIST-1:0] dsq1 = BW_DIST'(prod_q3[1]) << {km_shift_reg[3:2], 1'b0};
wire [BW_DIST-1:0] dsq2 = BW_DIST'(prod_q3[2]) << {km_shift_reg[5:4], 1'b0};
// the far word: the three clamped indices summed, the L1 distance in units of sigma / 64
wire [BW_L-1:0] idx01 = BW_L'(phi_addr[0 +: PHI_AW]) + BW_L'(phi_addr[PHI_AW +: PHI_AW]);

integer st;

always @(posedge clk) begin
    if (advance) begin
        dsq01_q4 <= dsq0 + dsq1;
        dsq2_q4 <= dsq2;
        dist_q[5] <= dsq01_q4 + dsq2_q4;
        idx01_q5 <= idx01;
        idx2_q5 <= phi_addr[2*PHI_AW +: PHI_AW];
        far_q[6] <= live_reg ? idx01_q5 + BW_L'(idx2_q5) : L_DEAD;
        for (st = 7; st <= 17; st = st + 1) begin
            far_q[st] <= far_q[st-1];
        end
        for (st = 6; st <= 17; st = st + 1) begin
            dist_q[st] <= dist_q[st-1];
        end
        t_q8 <= phi_q7[0] * phi_q7[1];
        phi2_q8 <= phi_q7[2];
        phi01_q9 <= PHI_BW'((t_q8 + PHI_HALF) >> PHI_BW);
        phi2_q9 <= phi2_q8;
        phi01_q10 <= phi01_q9;
        phi2_q10 <= phi2_q9;
        big_q11 <= phi01_q10 * phi2_q10;
        big_phi_q12 <= PHI_BW'((big_q11 + PHI_HALF) >> PHI_BW);
        big_phi_q13 <= big_phi_q12;
        g_hi_q14 <= a_reg[BW_A-1:BW_AL] * big_phi_q13;
        out_q18 <= alg ? BW_V'(dist_q[17]) : BW_V'({far_q[17], g_q18});
    end
end

generate
    if (A_DSP27) begin : gen_a_lut
        // A's low bits times Phi without a multiplier: the sum of Phi << b over A's set bits b
        localparam BW_LO = BW_AL + PHI_BW;
        reg [BW_LO-1:0] lo_sum;
        reg [BW_LO-1:0] g_lo_q14;
        integer b;
        always @* begin
            lo_sum = {BW_LO{1'b0}};
            for (b = 0; b < BW_AL; b = b + 1) begin
                lo_sum = lo_sum + ({BW_LO{a_reg[b]}} & (BW_LO'(big_phi_q13) << b));
            end
        end
        always @(posedge clk) begin
            if (advance) begin
                g_lo_q14 <= lo_sum;
                // {A_hi Phi + (A_lo Phi >> BW_AL), A_lo Phi's low bits}: A Phi < 2^(BW_A + PHI_BW)
                g_full_q15 <= {g_hi_q14 + (BW_AH+PHI_BW)'(g_lo_q14 >> BW_AL), g_lo_q14[BW_AL-1:0]};
            end
        end
    end else begin : gen_a_mul
        reg [BW_AL+PHI_BW-1:0] g_lo_q14;
        always @(posedge clk) begin
            if (advance) begin
                g_lo_q14 <= a_reg[BW_AL-1:0] * big_phi_q13;
                g_full_q15 <= ((BW_A+PHI_BW)'(g_hi_q14) << BW_AL) + (BW_A+PHI_BW)'(g_lo_q14);
            end
        end
    end
endgenerate

assign out = out_q18;

endmodule

`resetall
