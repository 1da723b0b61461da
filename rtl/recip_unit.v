`resetall
`timescale 1ns / 1ps
`default_nettype none

/*
 * Reciprocal unit of AllocateResp (docs/numerics.md section 4): one per point,
 * no per-component divider.
 *
 * For each s on the input stream:
 *   e    = position of the leading one of s
 *   s_t  = s normalised to [2^15, 2^16)  (s >> (e - 15), or s << (15 - e))
 *   q    = floor((2^31 - 1) / s_t)       in [2^15, 2^16 - 1]
 *   zero = (s == 0); then e = 0 and q = 2^16 - 1 (s_t = 0: every division
 *          stage's compare succeeds). q means nothing there and is not forced:
 *          a consumer reads zero (AllocateResp does; its g are all 0 then), and
 *          q comes straight from the last stage's register, which a multiplier's
 *          input register can take (a forced 0 is a synchronous reset to synthesis)
 * Output tdata = {2'b0, zero, e[4:0], q[15:0]}; tuser and tlast pass through unchanged.
 *
 * q is computed by a 16-stage restoring division: the partial remainder starts
 * at (2^31 - 1) >> 16 = 2^15 - 1 (< s_t) and every stage brings down one '1'
 * bit of the numerator. One input per clock; the whole pipe advances when the
 * output register is empty or being read (m_axis_tready), so backpressure
 * stalls it without losing or duplicating words.
 * Latency: 18 cycles: three for the normalisation (the nibble of the leading
 * one; the shift by whole nibbles and the leading one inside the nibble; the
 * last shift, s_t = ({s, 15'b0} >> e)[15:0], one shifter for both directions,
 * together with the first division stage, which always takes) and one per
 * remaining division stage: m_axis_tvalid rises 18 clock edges after the edge
 * that accepted the input.
 */
module recip_unit #
(
    // width of s (numerics: s is 24-bit)
    parameter S_WIDTH = 24,
    // width of tuser, carried alongside (>= 1)
    parameter USER_WIDTH = 1
)
(
    input  wire                   clk,
    input  wire                   rst,

    /*
     * s in
     */
    input  wire [S_WIDTH-1:0]     s_axis_tdata,
    input  wire [USER_WIDTH-1:0]  s_axis_tuser,
    input  wire                   s_axis_tlast,
    input  wire                   s_axis_tvalid,
    output wire                   s_axis_tready,

    /*
     * {zero, e, q} out
     */
    output wire [23:0]            m_axis_tdata,
    output wire [USER_WIDTH-1:0]  m_axis_tuser,
    output wire                   m_axis_tlast,
    output wire                   m_axis_tvalid,
    input  wire                   m_axis_tready
`ifdef FORMAL_RECIP_ROWS
    ,
    // formal only (formal/recip_unit.sby, formal/allocate_resp.sby): each of the 18 stages' valid
    // and {tlast, tuser}, input side first (normalisation 1 and 2, then the 16 division rows)
    output wire [17:0]                    f_stage_valid,
    output wire [18*(USER_WIDTH+1)-1:0]   f_stage_side
`endif
);

localparam Q_WIDTH = 16;
localparam STAGES = Q_WIDTH;
localparam E_WIDTH = 5;
// one pipeline row: valid, zero, e, divisor s_t, remainder, quotient bits so far, {last, user}
localparam R_WIDTH = Q_WIDTH + 1;
localparam SIDE_WIDTH = USER_WIDTH + 1;
localparam ROW_WIDTH = 1 + 1 + E_WIDTH + Q_WIDTH + R_WIDTH + Q_WIDTH + SIDE_WIDTH;

initial begin
    // e = {e_hi (3 bits: 8 nibbles of a 32-bit s), e_lo (2 bits)}: the normalisation below is
    // written for E_WIDTH = 5
    if (E_WIDTH != 5) begin
        $error("the normalisation's nibble split needs E_WIDTH = 5 (instance %m)");
        $finish;
    end
    if (S_WIDTH < 2 || S_WIDTH > 31) begin
        $error("S_WIDTH must be in 2..31 (instance %m)");
        $finish;
    end
end

// ---------------------------------------------------------------- pipeline
wire advance = !m_axis_tvalid || m_axis_tready;

assign s_axis_tready = advance;

// normalisation, spread over three stages so that each is a few LUTs deep (the first division
// stage, whose compare always succeeds, is folded into the third):
//   1. the nibble of s that holds its leading one, e_hi (e = 4 e_hi + e_lo), written flat: nibble
//      g is the leading one's when it is non-zero and no higher nibble is;
//   2. {s, 15'b0} shifted right by 4 e_hi, and e_lo, the leading one inside that nibble;
//   3. s_t = that shifted right by e_lo (the leading one at bit 15 for every e), and division
//      stage 1: its trial, {2^15 - 1, 1} = 2^16 - 1, is at least any s_t < 2^16, so the stage
//      always takes: remainder 2^16 - 1 - s_t = ~s_t, quotient bit 1.
// s = 0 gives e_hi = e_lo = 0, s_t = 0, as the one-stage form did.
localparam S32_PAD = 32 - S_WIDTH;
wire [31:0] s32 = {{S32_PAD{1'b0}}, s_axis_tdata};
reg [7:0] nz;
reg [2:0] e_hi;
integer i, b;

always @* begin
    for (i = 0; i < 8; i = i + 1) begin
        nz[i] = s32[4*i +: 4] != 4'd0;
    end
    for (b = 0; b < 3; b = b + 1) begin
        e_hi[b] = 1'b0;
        for (i = 0; i < 8; i = i + 1) begin
            if ((i >> b) % 2 == 1) begin
                e_hi[b] = e_hi[b] | (nz[i] && (nz >> (i + 1)) == 8'd0);
            end
        end
    end
end

reg n1_valid_reg;
reg n1_zero_reg;
reg [2:0] n1_ehi_reg;
reg [S_WIDTH-1:0] n1_s_reg;
reg [SIDE_WIDTH-1:0] n1_side_reg;

// stage 2: the coarse shift and the leading one inside the nibble
wire [31:0] n1_s32 = {{S32_PAD{1'b0}}, n1_s_reg};
wire [46:0] n1_coarse = {n1_s32, 15'd0} >> {n1_ehi_reg, 2'b00};
// (bit 0 of the nibble never decides: it is the leading one only when it is the only one)
wire [3:1] n1_nib = n1_s32[{n1_ehi_reg, 2'b00} + 5'd1 +: 3];
wire [1:0] n1_elo = {n1_nib[3] || n1_nib[2], n1_nib[3] || (!n1_nib[2] && n1_nib[1])};

reg n2_valid_reg;
reg n2_zero_reg;
reg [2:0] n2_ehi_reg;
reg [1:0] n2_elo_reg;
reg [Q_WIDTH+2:0] n2_coarse_reg;  // the bits that the fine shift (0 to 3) can bring into s_t
reg [SIDE_WIDTH-1:0] n2_side_reg;

// stage 3: s_t and division stage 1
wire [Q_WIDTH+2:0] n2_fine = n2_coarse_reg >> n2_elo_reg;
wire [Q_WIDTH-1:0] n2_st = n2_fine[Q_WIDTH-1:0];
reg [ROW_WIDTH-1:0] n3_row_reg;

always @(posedge clk) begin
    if (advance) begin
        n1_valid_reg <= s_axis_tvalid;
        n1_zero_reg <= s_axis_tdata == {S_WIDTH{1'b0}};
        n1_ehi_reg <= e_hi;
        n1_s_reg <= s_axis_tdata;
        n1_side_reg <= {s_axis_tlast, s_axis_tuser};
        n2_valid_reg <= n1_valid_reg;
        n2_zero_reg <= n1_zero_reg;
        n2_ehi_reg <= n1_ehi_reg;
        n2_elo_reg <= n1_elo;
        n2_coarse_reg <= n1_coarse[Q_WIDTH+2:0];
        n2_side_reg <= n1_side_reg;
        n3_row_reg <= {n2_valid_reg, n2_zero_reg, n2_ehi_reg, n2_elo_reg, n2_st, 1'b0, ~n2_st,
                       Q_WIDTH'(1), n2_side_reg};
    end
    if (rst) begin
        n1_valid_reg <= 1'b0;
        n2_valid_reg <= 1'b0;
        n3_row_reg[ROW_WIDTH-1] <= 1'b0;
    end
end

// the bits of s shifted out below s_t, and the top of the fine shift's input
// verilator lint_off UNUSED
wire unused_shifted = &{1'b0, n1_coarse[46:Q_WIDTH+3], n2_fine[Q_WIDTH+2:Q_WIDTH]};
// verilator lint_on UNUSED

// ---------------------------------------------------------------- division
// row layout helpers
`define ROW_VALID(r) r[ROW_WIDTH-1]

// row[k] is the row after division stage k (stage 1 is folded into the normalisation)
wire [ROW_WIDTH-1:0] row [1:STAGES];
assign row[1] = n3_row_reg;

genvar k;
generate
    for (k = 1; k < STAGES; k = k + 1) begin : gen_stage
        wire [SIDE_WIDTH-1:0] side_in = row[k][SIDE_WIDTH-1:0];
        wire [Q_WIDTH-1:0]    q_in    = row[k][SIDE_WIDTH +: Q_WIDTH];
        wire [R_WIDTH-1:0]    rem_in  = row[k][SIDE_WIDTH + Q_WIDTH +: R_WIDTH];
        wire [Q_WIDTH-1:0]    div_in  = row[k][SIDE_WIDTH + Q_WIDTH + R_WIDTH +: Q_WIDTH];
        wire [E_WIDTH+1:0]    head_in = row[k][ROW_WIDTH-1 -: E_WIDTH + 2];

        // bring down a '1' (the numerator's low 16 bits are all ones)
        wire [R_WIDTH:0]   trial = {rem_in, 1'b1};
        wire               take  = trial >= {2'b00, div_in};
        wire [R_WIDTH:0]   rem_t = take ? trial - {2'b00, div_in} : trial;

        reg [ROW_WIDTH-1:0] row_reg;

        always @(posedge clk) begin
            if (advance) begin
                row_reg <= {head_in, div_in, rem_t[R_WIDTH-1:0], q_in[Q_WIDTH-2:0], take, side_in};
            end
            if (rst) begin
                row_reg[ROW_WIDTH-1] <= 1'b0;
            end
        end

        assign row[k+1] = row_reg;

        // q_in's top bit is still the initial 0 when it is shifted out, and rem_t < 2^17
        // verilator lint_off UNUSED
        wire unused_stage = &{1'b0, q_in[Q_WIDTH-1], rem_t[R_WIDTH]};
        // verilator lint_on UNUSED
    end
endgenerate

wire [ROW_WIDTH-1:0] row_out = row[STAGES];
wire                 out_zero = row_out[ROW_WIDTH-2];
wire [E_WIDTH-1:0]   out_e = row_out[ROW_WIDTH-3 -: E_WIDTH];
wire [Q_WIDTH-1:0]   out_q = row_out[SIDE_WIDTH +: Q_WIDTH];

assign m_axis_tvalid = `ROW_VALID(row_out);
assign m_axis_tdata = {2'b00, out_zero, out_e, out_q};
assign m_axis_tuser = row_out[USER_WIDTH-1:0];
assign m_axis_tlast = row_out[USER_WIDTH];

`undef ROW_VALID

`ifdef FORMAL_RECIP_ROWS
assign f_stage_valid[0] = n1_valid_reg;
assign f_stage_side[0 +: SIDE_WIDTH] = n1_side_reg;
assign f_stage_valid[1] = n2_valid_reg;
assign f_stage_side[SIDE_WIDTH +: SIDE_WIDTH] = n2_side_reg;
generate
    for (k = 1; k <= STAGES; k = k + 1) begin : gen_f_stage
        assign f_stage_valid[k+1] = row[k][ROW_WIDTH-1];
        assign f_stage_side[(k+1)*SIDE_WIDTH +: SIDE_WIDTH] = row[k][SIDE_WIDTH-1:0];
    end
endgenerate
`endif

`ifdef FORMAL_RECIP_UNIT
// ---------------------------------------------------------------- formal (formal/recip_unit.sby)
// the 18 stages as one chain moved by advance; {tlast, tuser} is the sideband carried unchanged
// (formal/recip_unit.sby defines FORMAL_RECIP_ROWS too, for the stage vectors)
localparam F_STAGES = STAGES + 2;
localparam F_TAG_W = SIDE_WIDTH;
localparam F_PAY_W = 24 + SIDE_WIDTH;
wire [F_STAGES*F_TAG_W-1:0] f_stage_tag = f_stage_side;
wire [F_STAGES-1:0] f_stage_load = {F_STAGES{advance}};
wire [F_TAG_W-1:0] f_in_tag = {s_axis_tlast, s_axis_tuser};
wire [F_PAY_W-1:0] f_out_payload = {m_axis_tlast, m_axis_tuser, m_axis_tdata};
`include "shift_pipe_props.vh"
`endif

// the remainder of the last stage is not needed
// verilator lint_off UNUSED
wire unused = &{1'b0, row_out[SIDE_WIDTH + Q_WIDTH +: R_WIDTH], row_out[SIDE_WIDTH + Q_WIDTH + R_WIDTH +: Q_WIDTH]};
// verilator lint_on UNUSED

endmodule

`resetall
