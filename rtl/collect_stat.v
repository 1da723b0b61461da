`resetall
`timescale 1ns / 1ps
`default_nettype none

/*
 * CollectStat (docs/numerics.md section 6): per-component statistics of one pass.
 *
 * Joins the responsibility stream (K_MAX codes r_k of BW_R bits; tuser = the
 * point was dropped, s = 0; tlast = last point of the pass) with the point
 * stream (x, y, z signed BW_Z) and, for every component k < k_active, adds
 *   eta_k    += r_k
 *   rho_k[j] += r_k * z[j]
 *   tau_k[j] += (r_k * z[j]^2) >> SH_TAU
 * (one collect_stat_acc per component, gen_acc[k]). The same in K-means and
 * EM mode (K-means sends one-hot r = 2^BW_R - 1).
 * One point per clock when both streams are valid and the output is idle.
 * The accumulation is a six-stage pipeline (z and r registered twice; z^2;
 * the products' operands; the products; the adders): a point is in the
 * accumulators five edges after the edge that took it.
 * PACK_RZ = 1 (the default, for a 27 x 18 multiplier: the ZCU102's DSP48E2)
 * packs each component's r z_x and r z_y into one product of z_x + z_y 2^P
 * (P = BW_R + BW_Z + 1), formed here once for every component: five products a
 * component instead of six, the same statistics (rtl/collect_stat_acc.v). It
 * applies only where the packed operand fits 27 bits and r 17 (Exp5's 8-bit
 * formats; the 16-bit presets keep two products). PACK_RZ = 0 for 18 x 18
 * multiplier blocks (ECP5's MULT18X18D, on which the packed product takes two
 * blocks and an adder: make timing places the ECP5 proxy with 0).
 *
 * After the point with tlast, the statistics block is streamed out as 64-bit
 * words in DDR order: for k < k_active the record eta, rho_x, rho_y, rho_z,
 * tau_x, tau_y, tau_z, 0 (sign-extended), then the trailer record dropped,
 * points, 0 x 6; tlast on its last word. The record of a word is selected two
 * words ahead, through two registered stages (grp_reg, sel_reg: the K_MAX-way
 * multiplexer cut in two); record 0's words, which can follow the last
 * accumulation at once, come straight from component 0. The accumulators are
 * cleared when the last word is taken (and by rst), so the next pass starts at
 * zero; no point is accepted during the readout.
 * Latency: the first statistics word is presented 7 clock edges after the edge
 * that accepted the tlast point (five for the accumulation pipeline to drain,
 * one to see it empty, one to load the output register); the readout then takes
 * (k_active + 1) * 8 cycles without stalls.
 */
module collect_stat #
(
    // number of component accumulators
    parameter K_MAX = 4,
    // point coordinate width (signed)
    parameter BW_Z = 8,
    // responsibility width (unsigned)
    parameter BW_R = 8,
    // right shift of each tau term
    parameter SH_TAU = 0,
    // accumulator widths (numerics: acc_eta, acc_rho, acc_tau)
    parameter ACC_ETA = 28,
    parameter ACC_RHO = 36,
    parameter ACC_TAU = 42,
    // width of the point and dropped counters
    parameter CNT_WIDTH = 21,
    // 1: r z_x and r z_y in one product per component where it fits 27 x 18 (above)
    parameter PACK_RZ = 1
)
(
    input  wire                      clk,
    input  wire                      rst,

    // number of active components, 1..K_MAX (held for the whole pass)
    input  wire [KW-1:0]             k_active,

    /*
     * Responsibilities in
     */
    input  wire [K_MAX*BW_R-1:0]     s_r_axis_tdata,
    input  wire                      s_r_axis_tuser,
    input  wire                      s_r_axis_tlast,
    input  wire                      s_r_axis_tvalid,
    output wire                      s_r_axis_tready,

    /*
     * Points in
     */
    input  wire [3*BW_Z-1:0]         s_z_axis_tdata,
    input  wire                      s_z_axis_tvalid,
    output wire                      s_z_axis_tready,

    /*
     * Statistics block out
     */
    output wire [63:0]               m_axis_tdata,
    output wire                      m_axis_tlast,
    output wire                      m_axis_tvalid,
    input  wire                      m_axis_tready
);

localparam KW = $clog2(K_MAX + 1);
localparam IW = KW + 4;  // word index over (K_MAX + 1) records of 8 words, one bit to spare
localparam KIW = K_MAX > 1 ? $clog2(K_MAX) : 1;  // record select of the readout mux
localparam REC_BITS = ACC_ETA + 3 * ACC_RHO + 3 * ACC_TAU;

initial begin
    if (K_MAX < 1) begin
        $error("K_MAX must be >= 1 (instance %m)");
        $finish;
    end
    if (ACC_ETA > 64 || ACC_RHO > 64 || ACC_TAU > 64 || CNT_WIDTH > 64) begin
        $error("accumulators must fit the 64-bit statistics word (instance %m)");
        $finish;
    end
end

reg readout_reg;  // 0: accumulating, 1: streaming the statistics block out
reg [IW-1:0] idx_reg;
reg [63:0] m_data_reg;
reg m_valid_reg, m_last_reg;
reg [CNT_WIDTH-1:0] points_reg, dropped_reg;

wire take = !readout_reg && s_r_axis_tvalid && s_z_axis_tvalid;
assign s_r_axis_tready = !readout_reg && s_z_axis_tvalid;
assign s_z_axis_tready = !readout_reg && s_r_axis_tvalid;

wire out_free = !m_valid_reg || m_axis_tready;
reg [4:0] pipe_reg;  // a point is in accumulation stage 1 to 5 (bit 0 first; 6: the accumulators)
reg done_reg;        // the block's last word emitted (idx_reg past (k_active + 1) * 8 - 1)
// readout_reg && pipe_reg == 0 && !done_reg, computed a cycle ahead (J7 asserts it), so that the
// emit enable, which loads the whole output stage, is one gate behind registers
reg armed_reg;
wire emit = armed_reg && out_free;
wire finish = m_valid_reg && m_axis_tready && m_last_reg;

// ---------------------------------------------------------------- accumulators
// stages 1 to 4, once for all components: the point's coordinates twice (a register straight after
// the point FIFO's block RAM, which can be its output register, then the squares' operands), then
// their squares (the product's register), then the coordinates and squares again, the operands of
// every component's products (a register fed by a register: a multiplier's input registers)
reg [3*BW_Z-1:0] z1_reg, z2_reg, z3_reg, z4_reg;
reg [6*BW_Z-1:0] zsq3_reg, zsq4_reg;
// the packed operand z_x + z_y 2^P_RHO beside the squares (a sum, then a register fed by a register)
localparam P_RHO = BW_R + BW_Z + 1;
localparam ZXW = BW_Z + P_RHO + 1;
localparam PACK_XY = PACK_RZ != 0 && ZXW <= 27 && BW_R + 1 <= 18;
reg [ZXW-1:0] zxy3_reg, zxy4_reg;

genvar j, k;
generate
    for (j = 0; j < 3; j = j + 1) begin : gen_axis
        wire signed [BW_Z-1:0] zj = z2_reg[j*BW_Z +: BW_Z];
        wire signed [2*BW_Z-1:0] sq = zj * zj;  // >= 0

        always @(posedge clk) begin
            zsq3_reg[j*2*BW_Z +: 2*BW_Z] <= sq;
        end
    end
endgenerate

always @(posedge clk) begin
    z1_reg <= s_z_axis_tdata;
    z2_reg <= z1_reg;
    z3_reg <= z2_reg;
    z4_reg <= z3_reg;
    zsq4_reg <= zsq3_reg;
    if (PACK_XY) begin
        zxy3_reg <= {z2_reg[2*BW_Z-1], z2_reg[BW_Z +: BW_Z], {P_RHO{1'b0}}}
                    + {{(P_RHO+1){z2_reg[BW_Z-1]}}, z2_reg[0 +: BW_Z]};
    end else begin
        zxy3_reg <= {ZXW{1'b0}};
    end
    zxy4_reg <= zxy3_reg;
    pipe_reg <= {pipe_reg[3:0], take};
    if (rst) begin
        pipe_reg <= 5'd0;
    end
end

// the records, padded with zeros to 2^KIW so that the readout mux is a plain index
wire [REC_BITS-1:0] rec_bits [0:(1<<KIW)-1];

generate
    for (k = 0; k < K_MAX; k = k + 1) begin : gen_acc
        collect_stat_acc #(
            .BW_Z(BW_Z),
            .BW_R(BW_R),
            .SH_TAU(SH_TAU),
            .ACC_ETA(ACC_ETA),
            .ACC_RHO(ACC_RHO),
            .ACC_TAU(ACC_TAU),
            .PACK_XY(PACK_XY),
            .REC_BITS(REC_BITS),
            .ZXW(ZXW)
        )
        acc_inst (
            .clk(clk),
            .en(take && k < k_active),
            .clear(finish || rst),
            .r(s_r_axis_tdata[k*BW_R +: BW_R]),
            .z4(z4_reg),
            .zsq4(zsq4_reg),
            .zxy4(zxy4_reg),
            .rec(rec_bits[k])
        );
    end
    for (k = K_MAX; k < (1 << KIW); k = k + 1) begin : gen_pad
        assign rec_bits[k] = {REC_BITS{1'b0}};
    end
endgenerate

// ---------------------------------------------------------------- readout mux
// One record is selected (balanced trees of 2:1 multiplexers over the REC_BITS real bits of the
// records, not a priority chain over 64-bit words, and written as trees so that no tool turns an
// indexed read into a wide shifter), then one of its fields is widened to the 64-bit word.
// rec = k_active is the trailer; there the record select may alias a record, which is ignored.
// The K_MAX-way selection is cut in two registered stages: the low KLO bits of the record choose
// one record in each group of 2^KLO (grp_reg, 2^KHI records), the high KHI bits one group
// (sel_reg). sel_rec_reg, the record of the next nonzero word, moves on when a record's field 5 is
// emitted, and both stages load only on an emitted word, so that whatever the stalls record r
// (r >= 1) is in grp_reg from the emission of record r - 1's field 6 and in sel_reg from that of
// its field 7 (the zero word) until record r's field 7: it is read for words 0 to 6. The second
// stage may select with sel_rec_reg's live high bits: they change only as record r - 1's field 5
// is emitted, and what sel_reg loads with field 6 is never read (field 7 is the zero word). No
// accumulator changes during the readout. Record 0's words come from component 0 directly: the
// first one can be emitted on the edge after the last accumulation, before the stages could hold
// it.
localparam KLO = (KIW + 1) / 2;  // record-select bits of the first stage
localparam KHI = KIW - KLO;      // and of the second (0 when K_MAX <= 2)

wire [KW-1:0] rec = idx_reg[IW-2:3];
wire [2:0] field = idx_reg[2:0];
reg [KIW-1:0] sel_rec_reg;  // KIW bits: at the trailer it may alias a record (see above)
// The word at idx_reg, decoded in registers that move with it (formal/collect_stat_props.vh J7
// asserts them equal to the decode of idx_reg), so that a word is one AND-OR of its fields away
// from the output register: rec0_reg rec = 0; trailer_reg rec = k_active; fsel_reg one-hot
// field 0 to 6 of a component record, tsel_reg field 0 or 1 of the trailer; left_reg the
// records after rec before the trailer (k_active - rec), left1_reg whether that is one.
reg rec0_reg, trailer_reg;
reg [6:0] fsel_reg;
reg [1:0] tsel_reg;
reg [KW-1:0] left_reg;
reg left1_reg;  // left_reg == 1: the record after this one is the trailer
wire [KIW-1:0] rec_i = sel_rec_reg;

// level lv pairs the candidates 2q and 2q + 1 (which differ in bit lv of the select), in place;
// after KLO levels cand[g] is group g's record
reg [REC_BITS-1:0] cand [0:(1<<KIW)-1];
reg [(1<<KHI)*REC_BITS-1:0] grp_reg;  // flat, so that no tool infers a memory
reg [REC_BITS-1:0] gcand [0:(1<<KHI)-1];
reg [REC_BITS-1:0] sel_reg;
integer lv, q, g;

always @* begin
    for (q = 0; q < (1 << KIW); q = q + 1) begin
        cand[q] = rec_bits[q];
    end
    for (lv = 0; lv < KLO; lv = lv + 1) begin
        for (q = 0; q < ((1 << KIW) >> (lv + 1)); q = q + 1) begin
            cand[q] = rec_i[lv] ? cand[2*q+1] : cand[2*q];
        end
    end
    for (q = 0; q < (1 << KHI); q = q + 1) begin
        gcand[q] = grp_reg[q*REC_BITS +: REC_BITS];
    end
    for (lv = 0; lv < KHI; lv = lv + 1) begin
        for (q = 0; q < ((1 << KHI) >> (lv + 1)); q = q + 1) begin
            gcand[q] = rec_i[KLO+lv] ? gcand[2*q+1] : gcand[2*q];
        end
    end
end

always @(posedge clk) begin
    if (emit) begin
        for (g = 0; g < (1 << KHI); g = g + 1) begin
            grp_reg[g*REC_BITS +: REC_BITS] <= cand[g];
        end
        sel_reg <= gcand[0];
    end
end

wire [REC_BITS-1:0] sel = rec0_reg ? rec_bits[0] : sel_reg;

// the word: at most one select is set (none for word 7 of a record and words 2 to 7 of the trailer)
reg [63:0] word;

always @* begin
    word = 64'd0;
    if (fsel_reg[0]) word = word | {{(64-ACC_ETA){1'b0}}, sel[0 +: ACC_ETA]};
    if (fsel_reg[1]) word = word | {{(64-ACC_RHO){sel[ACC_ETA+ACC_RHO-1]}}, sel[ACC_ETA +: ACC_RHO]};
    if (fsel_reg[2]) word = word | {{(64-ACC_RHO){sel[ACC_ETA+2*ACC_RHO-1]}}, sel[ACC_ETA+ACC_RHO +: ACC_RHO]};
    if (fsel_reg[3]) word = word | {{(64-ACC_RHO){sel[ACC_ETA+3*ACC_RHO-1]}}, sel[ACC_ETA+2*ACC_RHO +: ACC_RHO]};
    if (fsel_reg[4]) word = word | {{(64-ACC_TAU){1'b0}}, sel[ACC_ETA+3*ACC_RHO +: ACC_TAU]};
    if (fsel_reg[5]) word = word | {{(64-ACC_TAU){1'b0}}, sel[ACC_ETA+3*ACC_RHO+ACC_TAU +: ACC_TAU]};
    if (fsel_reg[6]) word = word | {{(64-ACC_TAU){1'b0}}, sel[ACC_ETA+3*ACC_RHO+2*ACC_TAU +: ACC_TAU]};
    if (tsel_reg[0]) word = word | {{(64-CNT_WIDTH){1'b0}}, dropped_reg};
    if (tsel_reg[1]) word = word | {{(64-CNT_WIDTH){1'b0}}, points_reg};
end

assign m_axis_tdata = m_data_reg;
assign m_axis_tlast = m_last_reg;
assign m_axis_tvalid = m_valid_reg;

always @(posedge clk) begin
    if (take) begin
        points_reg <= points_reg + 1'b1;
        dropped_reg <= dropped_reg + CNT_WIDTH'(s_r_axis_tuser);
        if (s_r_axis_tlast) begin
            readout_reg <= 1'b1;
            idx_reg <= {IW{1'b0}};
            sel_rec_reg <= {KIW{1'b0}};
            done_reg <= 1'b0;
            rec0_reg <= 1'b1;
            trailer_reg <= k_active == {KW{1'b0}};
            fsel_reg <= k_active == {KW{1'b0}} ? 7'd0 : 7'd1;
            tsel_reg <= k_active == {KW{1'b0}} ? 2'b01 : 2'b00;
            left_reg <= k_active;
            left1_reg <= k_active == KW'(1);
        end
    end

    if (emit) begin
        m_data_reg <= word;
        m_last_reg <= trailer_reg && field == 3'd7;
        m_valid_reg <= 1'b1;
        idx_reg <= idx_reg + 1'b1;
        if (field == 3'd5) begin
            sel_rec_reg <= KIW'(rec + 1'b1);
        end
        fsel_reg <= {fsel_reg[5:0], 1'b0};
        tsel_reg <= {tsel_reg[0], 1'b0};
        if (field == 3'd7) begin
            if (trailer_reg) begin
                done_reg <= 1'b1;
            end else begin
                // the next record: a component's, or the trailer after the last
                rec0_reg <= 1'b0;
                left_reg <= left_reg - 1'b1;
                left1_reg <= left_reg == KW'(2);
                trailer_reg <= left1_reg;
                fsel_reg <= left1_reg ? 7'd0 : 7'd1;
                tsel_reg <= left1_reg ? 2'b01 : 2'b00;
            end
        end
    end else if (m_axis_tready) begin
        m_valid_reg <= 1'b0;
    end

    // in the readout no point is taken (take needs !readout_reg), so the accumulation pipeline
    // only drains, and done_reg rises with the last word emitted (finish comes after it)
    armed_reg <= readout_reg && pipe_reg[3:0] == 4'd0 && !done_reg && !(emit && field == 3'd7 && trailer_reg);

    if (finish) begin
        readout_reg <= 1'b0;
        points_reg <= {CNT_WIDTH{1'b0}};
        dropped_reg <= {CNT_WIDTH{1'b0}};
    end

    if (rst) begin
        readout_reg <= 1'b0;
        done_reg <= 1'b0;
        armed_reg <= 1'b0;
        idx_reg <= {IW{1'b0}};
        sel_rec_reg <= {KIW{1'b0}};
        m_valid_reg <= 1'b0;
        m_last_reg <= 1'b0;
        points_reg <= {CNT_WIDTH{1'b0}};
        dropped_reg <= {CNT_WIDTH{1'b0}};
    end
end

`ifndef SYNTHESIS
// collect_stat_acc's header contract, checked in simulation (docs/verification.md): its clear (the
// last word taken) never comes while a point is in the accumulation pipeline. A design check: no
// point is taken during the readout, and the readout starts only once the pipeline is empty.
// In a formal run (read -formal defines FORMAL) the same rule is J6 of formal/collect_stat_props.vh.
`ifndef FORMAL
always @(posedge clk) begin
    if (!rst && finish && pipe_reg != 5'd0) begin
        $fatal(1, "collect_stat: contract broken: the accumulators cleared with a point in the pipeline (%m)");
    end
end
`endif
`endif

`ifdef FORMAL_COLLECT_STAT
// ---------------------------------------------------------------- formal (formal/collect_stat.sby)
`include "collect_stat_props.vh"
`endif

endmodule

`resetall
