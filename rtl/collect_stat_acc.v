`resetall
`timescale 1ns / 1ps
`default_nettype none

/*
 * The accumulators of one component in CollectStat (docs/numerics.md
 * section 6), a six-stage pipeline: a point taken on an edge with en high
 * (r with it, z and zsq four edges later) is in the accumulators five edges
 * after that:
 *   eta    += r
 *   rho[j] += r * z[j]
 *   tau[j] += (r * zsq[j]) >> SH_TAU      (zsq[j] = z[j]^2, formed once in CollectStat)
 * Stages 1 to 4 hold r (while CollectStat registers z, forms z^2 and registers
 * both again: stage 4 is the products' operands, registers fed by registers),
 * stage 5 the products (each multiplier has a register on both sides), stage 6
 * the adders.
 * With PACK_XY (CollectStat's PACK_RZ, where the operand fits), r z_x and r z_y
 * are one product, r * zxy with zxy = z_x + z_y 2^P_RHO (formed once in
 * CollectStat, zxy4): a 27 x 18 multiplier (a DSP48E2) takes it whole. Its low
 * P_RHO bits are r z_x exactly (|r z_x| < 2^(P_RHO-1)); the bits above are
 * floor(r zxy / 2^P_RHO) = r z_y - 1 when r z_x < 0, so rho_y adds them with
 * the low field's sign bit as a carry-in (one adder: {rho_y, c} + {hi, c},
 * shifted down a bit). Exact: the same rho_x and rho_y as two products.
 * All of it is cleared on an edge with clear high (clear wins); clear must not
 * come while a point is in the pipeline.
 * rec holds the accumulators packed without padding, {tau_z, tau_y, tau_x,
 * rho_z, rho_y, rho_x, eta} (REC_BITS = ACC_ETA + 3 ACC_RHO + 3 ACC_TAU bits),
 * straight from the registers; CollectStat selects a record and widens its
 * fields to the 64-bit words of the statistics block.
 */
module collect_stat_acc #
(
    parameter BW_Z = 8,
    parameter BW_R = 8,
    parameter SH_TAU = 0,
    parameter ACC_ETA = 28,
    parameter ACC_RHO = 36,
    parameter ACC_TAU = 42,
    // 1: r z_x and r z_y as one product of the packed operand zxy4 (above)
    parameter PACK_XY = 0,
    // record width (derived; CollectStat passes the same expression)
    parameter REC_BITS = ACC_ETA + 3 * ACC_RHO + 3 * ACC_TAU,
    // zxy4's width, signed z_x + z_y 2^P_RHO, BW_Z + P_RHO + 1 (its most negative needs the extra
    // bit; derived, a parameter so that the port below can use it; CollectStat passes its own)
    parameter ZXW = 2 * BW_Z + BW_R + 2
)
(
    input  wire                 clk,
    input  wire                 en,
    input  wire                 clear,

    // stage 0: the point is taken (r with it)
    input  wire [BW_R-1:0]      r,
    // stage 4: its coordinates and their squares, four edges after en
    input  wire [3*BW_Z-1:0]    z4,
    input  wire [6*BW_Z-1:0]    zsq4,
    // and z_x + z_y 2^P_RHO (read with PACK_XY only)
    input  wire [ZXW-1:0]       zxy4,

    output wire [REC_BITS-1:0]  rec
);

localparam P_RHO = BW_R + BW_Z + 1;  // signed r * z
localparam P_TAU = BW_R + 2 * BW_Z;  // unsigned r * z^2
localparam PXW = ZXW + BW_R + 1;     // signed r * zxy

initial begin
    if (REC_BITS != ACC_ETA + 3 * ACC_RHO + 3 * ACC_TAU || ZXW != BW_Z + P_RHO + 1) begin
        $error("REC_BITS and ZXW are derived parameters: leave them at their defaults (instance %m)");
        $finish;
    end
end

// r and en through stages 1-4 (index 0 is stage 1), then beside the products (stage 5)
reg [4:0] en_reg;
reg [BW_R-1:0] r_reg [0:4];
reg signed [P_RHO-1:0] rz5_reg [0:2];
reg [P_TAU-1:0] rzz5_reg [0:2];

reg [ACC_ETA-1:0] eta_reg;
reg signed [ACC_RHO-1:0] rho_reg [0:2];
reg [ACC_TAU-1:0] tau_reg [0:2];

integer st;

always @(posedge clk) begin
    en_reg <= {en_reg[3:0], en};
    r_reg[0] <= r;
    for (st = 1; st < 5; st = st + 1) begin
        r_reg[st] <= r_reg[st-1];
    end
    if (en_reg[4]) begin
        eta_reg <= eta_reg + ACC_ETA'(r_reg[4]);
    end
    if (clear) begin
        en_reg <= 5'd0;
        eta_reg <= {ACC_ETA{1'b0}};
    end
end

genvar j;
generate
    for (j = 0; j < 3; j = j + 1) begin : gen_dim
        wire [P_TAU-1:0] rzz = (P_TAU'(r_reg[3]) * P_TAU'(zsq4[j*2*BW_Z +: 2*BW_Z])) >> SH_TAU;

        always @(posedge clk) begin
            rzz5_reg[j] <= rzz;
            if (en_reg[4]) begin
                tau_reg[j] <= tau_reg[j] + ACC_TAU'(rzz5_reg[j]);
            end
            if (clear) begin
                tau_reg[j] <= {ACC_TAU{1'b0}};
            end
        end
    end

    // rho: one product an axis, or x and y packed in one and z alone
    for (j = PACK_XY != 0 ? 2 : 0; j < 3; j = j + 1) begin : gen_rho
        wire signed [BW_Z-1:0] zj = z4[j*BW_Z +: BW_Z];
        wire signed [P_RHO-1:0] rz = $signed({1'b0, r_reg[3]}) * zj;

        always @(posedge clk) begin
            rz5_reg[j] <= rz;
            if (en_reg[4]) begin
                rho_reg[j] <= rho_reg[j] + ACC_RHO'(rz5_reg[j]);
            end
            if (clear) begin
                rho_reg[j] <= {ACC_RHO{1'b0}};
            end
        end
    end

    if (PACK_XY != 0) begin : gen_xy
        wire signed [PXW-1:0] pxy = $signed({1'b0, r_reg[3]}) * $signed(zxy4);
        reg signed [PXW-1:0] pxy5_reg;
        // the fields: r z_x, and r z_y less the low field's borrow (its sign bit)
        wire signed [P_RHO-1:0] lo5 = pxy5_reg[P_RHO-1:0];
        wire signed [PXW-P_RHO-1:0] hi5 = pxy5_reg[PXW-1:P_RHO];
        wire borrow5 = lo5[P_RHO-1];
        // to the accumulator's width, as the unpacked products are (sign-extended, or wrapped as it wraps)
        wire [ACC_RHO-1:0] lo5_ext = ACC_RHO'(lo5);
        wire [ACC_RHO-1:0] hi5_ext = ACC_RHO'(hi5);
        // rho_y + hi + borrow in one adder: the carry-in as a bit below both operands
        wire [ACC_RHO:0] rho_y_sum = {rho_reg[1], borrow5} + {hi5_ext, borrow5};
        // the sum's bit 0, and z_x, z_y as zxy4 carries them
        // verilator lint_off UNUSED
        wire unused_xy = &{1'b0, rho_y_sum[0], z4[2*BW_Z-1:0]};
        // verilator lint_on UNUSED

        always @(posedge clk) begin
            pxy5_reg <= pxy;
            if (en_reg[4]) begin
                rho_reg[0] <= rho_reg[0] + lo5_ext;
                rho_reg[1] <= rho_y_sum[ACC_RHO:1];
            end
            if (clear) begin
                rho_reg[0] <= {ACC_RHO{1'b0}};
                rho_reg[1] <= {ACC_RHO{1'b0}};
            end
        end
    end else begin : gen_no_xy
        // verilator lint_off UNUSED
        wire unused_zxy = &{1'b0, zxy4};
        // verilator lint_on UNUSED
    end
endgenerate

assign rec = {tau_reg[2], tau_reg[1], tau_reg[0], rho_reg[2], rho_reg[1], rho_reg[0], eta_reg};

endmodule

`resetall
