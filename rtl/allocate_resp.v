`resetall
`timescale 1ns / 1ps
`default_nettype none

/*
 * AllocateResp (docs/numerics.md sections 4 and 5): responsibilities of one point.
 *
 * Input, per point: K_MAX values of BW_V bits. In EM mode (alg = 0) value k is
 * {L_k, g_k} (g in the low BW_G bits, the far word L above it); in K-means mode
 * (alg = 1) it is the squared distance D_k (low BW_DIST bits). Components
 * k >= k_active take no part.
 *   EM: s = sum g_k (adder tree); e, q = reciprocal of s (recip_unit);
 *       r_k = min(rnd(g_k * q, 16 + e - BW_R), 2^BW_R - 1). A far point (s = 0)
 *       goes wholly to k* = argmin L_k (the comparator tree on L, ties to the
 *       lowest index): r_k* = 2^BW_R - 1, the others 0; if every L is
 *       2^BW_L - 1 (no component with w > 0) r = 0. tuser (far) = 1 either way.
 *   Km: k* = argmin D_k (the comparator tree on D, ties to the lowest index);
 *       r_k* = 2^BW_R - 1, all other r_k = 0; tuser = 0.
 * Both trees run on every point; alg (held for a pass) picks the key and the result.
 * One point per clock; the pipeline advances when its output register is free
 * (backpressure stalls it, nothing is lost). tlast passes through.
 * Latency: LATENCY = LEVELS + 24 cycles, LEVELS = clog2(K_MAX): one input
 * register, LEVELS tree levels, 18 reciprocal stages, five output stages
 * (the product's operands, product, the shift's coarse step, its rounding,
 * the result: each within 8 logic levels, make timing).
 */
module allocate_resp #
(
    // number of components
    parameter K_MAX = 4,
    // g width (EM)
    parameter BW_G = 16,
    // squared-distance width (K-means); also the comparator key width, so at least BW_L
    parameter BW_DIST = 20,
    // far-word width (EM)
    parameter BW_L = 11,
    // responsibility width
    parameter BW_R = 8,
    // s width
    parameter BW_S = 24
)
(
    input  wire                        clk,
    input  wire                        rst,

    // 0: EM, 1: K-means (held for a pass)
    input  wire                        alg,
    // number of active components, 1..K_MAX (held for a pass)
    input  wire [KW-1:0]               k_active,

    /*
     * Values in (g or D per component)
     */
    input  wire [K_MAX*BW_V-1:0]       s_axis_tdata,
    input  wire                        s_axis_tlast,
    input  wire                        s_axis_tvalid,
    output wire                        s_axis_tready,

    /*
     * Responsibilities out; tuser = far (s = 0, EM)
     */
    output wire [K_MAX*BW_R-1:0]       m_axis_tdata,
    output wire                        m_axis_tuser,
    output wire                        m_axis_tlast,
    output wire                        m_axis_tvalid,
    input  wire                        m_axis_tready
);

localparam BW_V = BW_G + BW_L > BW_DIST ? BW_G + BW_L : BW_DIST;
localparam [BW_L-1:0] L_DEAD = {BW_L{1'b1}};
localparam KW = $clog2(K_MAX + 1);
localparam IXW = K_MAX > 1 ? $clog2(K_MAX) : 1;
localparam LEVELS = $clog2(K_MAX);
localparam KP = 1 << LEVELS;  // leaves, padded to a power of two
localparam [BW_R-1:0] R_ONE = {BW_R{1'b1}};
// sideband carried alongside the trees and through the reciprocal: g vector, tlast
localparam SIDE_W = K_MAX * BW_G + 1;
localparam NODE_W = 1 + BW_S + BW_DIST + 1 + IXW;  // valid, sum, min key, min-is-real, argmin

initial begin
    if (K_MAX < 1) begin
        $error("K_MAX must be >= 1 (instance %m)");
        $finish;
    end
    if (BW_S < BW_G + LEVELS) begin
        $error("BW_S (%0d) must hold the sum of K_MAX g's: BW_G + clog2(K_MAX) (instance %m)", BW_S);
        $finish;
    end
    if (BW_R > 16) begin
        $error("BW_R (%0d) must not exceed the reciprocal's 16 bits (instance %m)", BW_R);
        $finish;
    end
    if (BW_L > BW_DIST) begin
        $error("BW_DIST (%0d) is the comparator key and must hold BW_L (%0d) (instance %m)", BW_DIST, BW_L);
        $finish;
    end
end

// ---------------------------------------------------------------- stage 0: input register, masking
wire recip_ready;
wire advance = recip_ready;  // the tree moves in lockstep with the reciprocal pipe
assign s_axis_tready = advance;

reg [NODE_W*KP-1:0] leaf_reg;
reg [SIDE_W-1:0] side_reg [0:LEVELS];

genvar k, l, n;

// the g fields of the input, packed K_MAX x BW_G
wire [K_MAX*BW_G-1:0] s_axis_tdata_g;
generate
    for (k = 0; k < K_MAX; k = k + 1) begin : gen_g
        wire active = k < k_active;
        assign s_axis_tdata_g[k*BW_G +: BW_G] = active ? s_axis_tdata[k*BW_V +: BW_G] : {BW_G{1'b0}};
    end
endgenerate

generate
    for (k = 0; k < KP; k = k + 1) begin : gen_leaf
        wire active = k < K_MAX && k < k_active;
        wire [BW_V-1:0] v = k < K_MAX ? s_axis_tdata[(k < K_MAX ? k : 0)*BW_V +: BW_V] : {BW_V{1'b0}};
        wire [BW_S-1:0] g_leaf = active ? BW_S'(v[BW_G-1:0]) : {BW_S{1'b0}};
        // the comparator's key: the distance D (K-means) or the far word L (EM)
        wire [BW_DIST-1:0] key = alg ? v[BW_DIST-1:0] : BW_DIST'(v[BW_G +: BW_L]);
        always @(posedge clk) begin
            if (advance) begin
                // a leaf: valid, its g (as a partial sum), its key, whether it competes, its index
                leaf_reg[k*NODE_W +: NODE_W] <= {s_axis_tvalid, g_leaf, key, active, IXW'(k)};
            end
            if (rst) begin
                leaf_reg[k*NODE_W + NODE_W - 1] <= 1'b0;
            end
        end
    end
endgenerate

always @(posedge clk) begin
    if (advance) begin
        side_reg[0] <= {s_axis_tlast, s_axis_tdata_g};
    end
end

// ---------------------------------------------------------------- tree levels: sum and argmin
wire [NODE_W*KP-1:0] level [0:LEVELS];
assign level[0] = leaf_reg;

generate
    for (l = 0; l < LEVELS; l = l + 1) begin : gen_level
        localparam NODES = KP >> (l + 1);
        reg [NODE_W*NODES-1:0] node_reg;
        for (n = 0; n < NODES; n = n + 1) begin : gen_node
            wire [NODE_W-1:0] a = level[l][(2*n)*NODE_W +: NODE_W];
            wire [NODE_W-1:0] b = level[l][(2*n+1)*NODE_W +: NODE_W];
            wire [BW_S-1:0] a_sum = a[NODE_W-2 -: BW_S];
            wire [BW_S-1:0] b_sum = b[NODE_W-2 -: BW_S];
            wire [BW_DIST-1:0] a_d = a[IXW+1 +: BW_DIST];
            wire [BW_DIST-1:0] b_d = b[IXW+1 +: BW_DIST];
            wire a_real = a[IXW];
            wire b_real = b[IXW];
            // keep a (the lower indices) unless b is real and strictly nearer, or a is not real
            wire pick_b = b_real && (!a_real || b_d < a_d);
            wire [BW_DIST+IXW:0] win = pick_b ? {b_d, b_real, b[IXW-1:0]} : {a_d, a_real, a[IXW-1:0]};
            always @(posedge clk) begin
                if (advance) begin
                    node_reg[n*NODE_W +: NODE_W] <= {a[NODE_W-1], a_sum + b_sum, win};
                end
                if (rst) begin
                    node_reg[n*NODE_W + NODE_W - 1] <= 1'b0;
                end
            end
        end
        assign level[l+1] = (NODE_W*KP)'(node_reg);  // upper nodes unused (zero)
        always @(posedge clk) begin
            if (advance) begin
                side_reg[l+1] <= side_reg[l];
            end
        end
    end
endgenerate

wire [NODE_W-1:0] root = level[LEVELS][NODE_W-1:0];
wire root_valid = root[NODE_W-1];
wire [BW_S-1:0] root_sum = root[NODE_W-2 -: BW_S];
wire [IXW-1:0] root_ix = root[IXW-1:0];
// EM: the least far word belongs to a live component (w > 0), so a far point has somewhere to go
wire root_live = root[IXW+1 +: BW_DIST] != BW_DIST'(L_DEAD);

// ---------------------------------------------------------------- reciprocal of s (carries g, tlast, k*)
wire [23:0] rq_data;
wire [SIDE_W+IXW:0] rq_user;
wire rq_tlast_unused;
wire rq_valid;
wire out_free;
`ifdef FORMAL_ALLOCATE_RESP
// the reciprocal's stages, for the formal properties below (formal/allocate_resp.sby defines
// FORMAL_RECIP_ROWS, which gives recip_unit these ports)
localparam F_RQ_STAGES = 18;             // recip_unit's stages, the width of its formal ports
localparam F_RQ_SIDE = SIDE_W + IXW + 2;  // recip_unit's {tlast, tuser}
wire [F_RQ_STAGES-1:0] f_rq_valid;
wire [F_RQ_STAGES*F_RQ_SIDE-1:0] f_rq_side;
`endif

recip_unit #(
    .S_WIDTH(BW_S),
    .USER_WIDTH(SIDE_W + IXW + 1)
) recip_inst (
    .clk(clk),
    .rst(rst),
    .s_axis_tdata(root_sum),
    .s_axis_tuser({root_live, root_ix, side_reg[LEVELS]}),
    .s_axis_tlast(1'b0),
    .s_axis_tvalid(root_valid),
    .s_axis_tready(recip_ready),
    .m_axis_tdata(rq_data),
    .m_axis_tuser(rq_user),
    .m_axis_tlast(rq_tlast_unused),
    .m_axis_tvalid(rq_valid),
    .m_axis_tready(out_free)
`ifdef FORMAL_ALLOCATE_RESP
    ,
    .f_stage_valid(f_rq_valid),
    .f_stage_side(f_rq_side)
`endif
);

wire        rq_zero = rq_data[21];
wire [4:0]  rq_e = rq_data[20:16];
wire [15:0] rq_q = rq_data[15:0];
wire [K_MAX*BW_G-1:0] rq_g = rq_user[K_MAX*BW_G-1:0];
wire        rq_last = rq_user[K_MAX*BW_G];
wire [IXW-1:0] rq_ix = rq_user[SIDE_W +: IXW];
wire        rq_live = rq_user[SIDE_W + IXW];

// tlast travels in the sideband; the top two bits of the reciprocal word are 0
// verilator lint_off UNUSED
wire unused = &{1'b0, rq_tlast_unused, rq_data[23:22]};
// verilator lint_on UNUSED

// ---------------------------------------------------------------- output: r, in five stages
// o1: the products' operands g_k and q (a DSP's input registers: nothing but a register feeds a
// multiplier) and the shift; o2: the products g_k q (with their register) and the selects; o3 and
// o4: their shift (rtl/rnd_shift.v's two registers: the coarse step, the rounding); o5, the output
// register: r_k = sat(rnd(g_k q, r_shift), BW_R).
// The five move together when the output register is free (backpressure stalls them, as CalProb's).
localparam BW_P = BW_G + 16;
reg [K_MAX*BW_G-1:0] g_q1;
reg [15:0] q_q1;
reg [K_MAX*BW_P-1:0] prod_q2;
reg [5:0] r_shift_q1, r_shift_q2;
reg [IXW-1:0] ix_q1, ix_q2, ix_q3, ix_q4;
reg zero_q1, zero_q2, zero_q3, zero_q4, live_q1, live_q2, live_q3, live_q4;
reg last_q1, last_q2, last_q3, last_q4;
reg valid_q1, valid_q2, valid_q3, valid_q4;
reg [K_MAX*BW_R-1:0] m_data_reg;
reg m_valid_reg, m_last_reg, m_drop_reg;

assign out_free = !m_valid_reg || m_axis_tready;
assign m_axis_tdata = m_data_reg;
assign m_axis_tuser = m_drop_reg;
assign m_axis_tlast = m_last_reg;
assign m_axis_tvalid = m_valid_reg;

generate
    for (k = 0; k < K_MAX; k = k + 1) begin : gen_r
        wire [BW_R-1:0] r_em;
        rnd_shift #(
            .IN_WIDTH(BW_P),
            .OUT_WIDTH(BW_R),
            .SHIFT_WIDTH(6)
        )
        rnd_inst (
            .clk(clk),
            .en(out_free),
            .x(prod_q2[k*BW_P +: BW_P]),
            .shift(r_shift_q2),
            .out(r_em)
        );
        // K-means, and a far point in EM: everything to the winner of the comparator tree
        wire [BW_R-1:0] r_one_hot = ix_q4 == IXW'(k) ? R_ONE : {BW_R{1'b0}};
        wire [BW_R-1:0] r_far = live_q4 ? r_one_hot : {BW_R{1'b0}};
        always @(posedge clk) begin
            if (out_free) begin
                prod_q2[k*BW_P +: BW_P] <= g_q1[k*BW_G +: BW_G] * q_q1;
                m_data_reg[k*BW_R +: BW_R] <= alg ? r_one_hot : (zero_q4 ? r_far : r_em);
            end
        end
    end
endgenerate

always @(posedge clk) begin
    if (out_free) begin
        g_q1 <= rq_g;
        q_q1 <= rq_q;
        // r_shift = 16 + e - BW_R >= 16 - BW_R >= 0
        r_shift_q1 <= 6'd16 + {1'b0, rq_e} - 6'(BW_R);
        r_shift_q2 <= r_shift_q1;
        {zero_q1, live_q1, ix_q1, last_q1} <= {rq_zero, rq_live, rq_ix, rq_last};
        {zero_q2, live_q2, ix_q2, last_q2} <= {zero_q1, live_q1, ix_q1, last_q1};
        {zero_q3, live_q3, ix_q3, last_q3} <= {zero_q2, live_q2, ix_q2, last_q2};
        {zero_q4, live_q4, ix_q4, last_q4} <= {zero_q3, live_q3, ix_q3, last_q3};
        valid_q1 <= rq_valid;
        valid_q2 <= valid_q1;
        valid_q3 <= valid_q2;
        valid_q4 <= valid_q3;
        m_valid_reg <= valid_q4;
        m_last_reg <= last_q4;
        m_drop_reg <= !alg && zero_q4;
    end
    if (rst) begin
        valid_q1 <= 1'b0;
        valid_q2 <= 1'b0;
        valid_q3 <= 1'b0;
        valid_q4 <= 1'b0;
        m_valid_reg <= 1'b0;
        m_last_reg <= 1'b0;
        m_drop_reg <= 1'b0;
    end
end

`ifdef FORMAL_ALLOCATE_RESP
// ---------------------------------------------------------------- formal (formal/allocate_resp.sby)
// the LATENCY stages as one chain: the input register and the tree levels (moved with the
// reciprocal, by advance), the reciprocal's 18, the five output stages (moved by out_free);
// tlast is the sideband carried unchanged (through the tree's side_reg and the reciprocal's tuser)
localparam F_STAGES = 1 + LEVELS + F_RQ_STAGES + 5;  // = LATENCY
localparam F_TAG_W = 1;
localparam F_PAY_W = K_MAX * BW_R + 2;
wire [F_STAGES-1:0] f_stage_valid;
wire [F_STAGES-1:0] f_stage_load;
wire [F_STAGES-1:0] f_stage_tag;
wire f_in_tag = s_axis_tlast;
wire [F_PAY_W-1:0] f_out_payload = {m_axis_tuser, m_axis_tlast, m_axis_tdata};
generate
    for (l = 0; l <= LEVELS; l = l + 1) begin : gen_f_tree
        assign f_stage_valid[l] = level[l][NODE_W-1];
        assign f_stage_tag[l] = side_reg[l][SIDE_W-1];
        assign f_stage_load[l] = advance;
    end
    for (n = 0; n < F_RQ_STAGES; n = n + 1) begin : gen_f_recip
        assign f_stage_valid[LEVELS+1+n] = f_rq_valid[n];
        assign f_stage_tag[LEVELS+1+n] = f_rq_side[n*F_RQ_SIDE + SIDE_W - 1];
        assign f_stage_load[LEVELS+1+n] = advance;
    end
endgenerate
assign f_stage_valid[F_STAGES-1 -: 5] = {m_valid_reg, valid_q4, valid_q3, valid_q2, valid_q1};
assign f_stage_tag[F_STAGES-1 -: 5] = {m_last_reg, last_q4, last_q3, last_q2, last_q1};
assign f_stage_load[F_STAGES-1 -: 5] = {5{out_free}};
`include "shift_pipe_props.vh"
`endif

endmodule

`resetall
