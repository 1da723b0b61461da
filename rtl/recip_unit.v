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
 *   zero = (s == 0); then e = 0 and q = 0
 * Output tdata = {2'b0, zero, e[4:0], q[15:0]}; tuser and tlast pass through unchanged.
 *
 * q is computed by a 16-stage restoring division: the partial remainder starts
 * at (2^31 - 1) >> 16 = 2^15 - 1 (< s_t) and every stage brings down one '1'
 * bit of the numerator. One input per clock; the whole pipe advances when the
 * output register is empty or being read (m_axis_tready), so backpressure
 * stalls it without losing or duplicating words.
 * Latency: 16 cycles, one per division stage (m_axis_tvalid rises 16 clock
 * edges after the edge that accepted the input; the normalisation is done
 * combinationally on the input side, in front of the first stage register).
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
);

localparam Q_WIDTH = 16;
localparam STAGES = Q_WIDTH;
localparam E_WIDTH = 5;
// one pipeline row: valid, zero, e, divisor s_t, remainder, quotient bits so far, {last, user}
localparam R_WIDTH = Q_WIDTH + 1;
localparam SIDE_WIDTH = USER_WIDTH + 1;
localparam ROW_WIDTH = 1 + 1 + E_WIDTH + Q_WIDTH + R_WIDTH + Q_WIDTH + SIDE_WIDTH;

initial begin
    if (S_WIDTH < 2 || S_WIDTH > 31) begin
        $error("S_WIDTH must be in 2..31 (instance %m)");
        $finish;
    end
end

// ---------------------------------------------------------------- normalise (combinational, input side)
reg [E_WIDTH-1:0] lead;
reg [Q_WIDTH-1:0] s_norm;
integer i;

always @* begin
    lead = {E_WIDTH{1'b0}};
    for (i = 0; i < S_WIDTH; i = i + 1) begin
        if (s_axis_tdata[i]) begin
            lead = i[E_WIDTH-1:0];
        end
    end
    if (lead >= 5'd15) begin
        s_norm = Q_WIDTH'({{(31-S_WIDTH){1'b0}}, s_axis_tdata} >> (lead - 5'd15));
    end else begin
        s_norm = Q_WIDTH'({{(31-S_WIDTH){1'b0}}, s_axis_tdata} << (5'd15 - lead));
    end
end

wire s_zero = s_axis_tdata == {S_WIDTH{1'b0}};

// ---------------------------------------------------------------- pipeline
wire advance = !m_axis_tvalid || m_axis_tready;

assign s_axis_tready = advance;

// row layout helpers
`define ROW_VALID(r) r[ROW_WIDTH-1]
wire [ROW_WIDTH-1:0] row_in = {s_axis_tvalid, s_zero, s_zero ? {E_WIDTH{1'b0}} : lead, s_norm,
                               R_WIDTH'((1 << 15) - 1), {Q_WIDTH{1'b0}}, s_axis_tlast, s_axis_tuser};

wire [ROW_WIDTH-1:0] row [0:STAGES];
assign row[0] = row_in;

genvar k;
generate
    for (k = 0; k < STAGES; k = k + 1) begin : gen_stage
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
assign m_axis_tdata = {2'b00, out_zero, out_e, out_zero ? {Q_WIDTH{1'b0}} : out_q};
assign m_axis_tuser = row_out[USER_WIDTH-1:0];
assign m_axis_tlast = row_out[USER_WIDTH];

`undef ROW_VALID

// the remainder of the last stage is not needed
// verilator lint_off UNUSED
wire unused = &{1'b0, row_out[SIDE_WIDTH + Q_WIDTH +: R_WIDTH], row_out[SIDE_WIDTH + Q_WIDTH + R_WIDTH +: Q_WIDTH]};
// verilator lint_on UNUSED

endmodule

`resetall
