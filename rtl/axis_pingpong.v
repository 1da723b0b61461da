`resetall
`timescale 1ns / 1ps
`default_nettype none

/*
 * AXI4-Stream ping-pong buffer: a two-word FIFO of registers.
 *
 * The same handshake as axis_register, cycle for cycle (two words held,
 * s_axis_tready a register that is high while fewer than two are held, one
 * word per clock with m_axis_tready held high, 1-cycle latency), built so that
 * the sink's m_axis_tready reaches only narrow state: it moves the read
 * pointer and the two occupancy flags. The words are written by the source
 * side alone (s_axis_tvalid, the full flag and the write pointer, all
 * registers), and the output is the word the read pointer selects. In
 * axis_register the sink's TREADY is the load enable of the whole output word
 * (DATA_WIDTH + 1 flip-flops), at the end of the sink's own ready logic; here
 * that enable is one gate from registers and the sink's TREADY drives three
 * flip-flops. The price is one 2:1 multiplexer, with a registered select,
 * between the words and m_axis_tdata.
 * The one difference from axis_register: s_axis_tready is high in the first
 * cycle after reset (axis_register's is low for that cycle).
 */
module axis_pingpong #
(
    // width of tdata in bits
    parameter DATA_WIDTH = 8
)
(
    input  wire                   clk,
    input  wire                   rst,

    /*
     * AXI stream input
     */
    input  wire [DATA_WIDTH-1:0]  s_axis_tdata,
    input  wire                   s_axis_tlast,
    input  wire                   s_axis_tvalid,
    output wire                   s_axis_tready,

    /*
     * AXI stream output
     */
    output wire [DATA_WIDTH-1:0]  m_axis_tdata,
    output wire                   m_axis_tlast,
    output wire                   m_axis_tvalid,
    input  wire                   m_axis_tready
);

localparam WORD_WIDTH = DATA_WIDTH + 1;

reg [WORD_WIDTH-1:0] word0_reg, word1_reg;
reg wr_sel_reg;   // the word the next write fills
reg rd_sel_reg;   // the word on m_axis
reg valid_reg;    // one or two words held
reg full_reg;     // two words held

wire write = s_axis_tvalid && !full_reg;
wire read = valid_reg && m_axis_tready;
wire [WORD_WIDTH-1:0] m_word = rd_sel_reg ? word1_reg : word0_reg;

assign s_axis_tready = !full_reg;
assign m_axis_tdata = m_word[DATA_WIDTH-1:0];
assign m_axis_tlast = m_word[DATA_WIDTH];
assign m_axis_tvalid = valid_reg;

always @(posedge clk) begin
    if (write && !wr_sel_reg) begin
        word0_reg <= {s_axis_tlast, s_axis_tdata};
    end
    if (write && wr_sel_reg) begin
        word1_reg <= {s_axis_tlast, s_axis_tdata};
    end
    if (write) begin
        wr_sel_reg <= !wr_sel_reg;
    end
    if (read) begin
        rd_sel_reg <= !rd_sel_reg;
    end

    // occupancy after this edge: a write alone adds a word, a read alone takes one
    if (write && !read) begin
        valid_reg <= 1'b1;
        full_reg <= valid_reg;
    end else if (read && !write) begin
        valid_reg <= full_reg;
        full_reg <= 1'b0;
    end

    if (rst) begin
        wr_sel_reg <= 1'b0;
        rd_sel_reg <= 1'b0;
        valid_reg <= 1'b0;
        full_reg <= 1'b0;
    end
end

`ifdef FORMAL_AXIS_PIPE
// ---------------------------------------------------------------- formal (formal/axis_pingpong.sby)
localparam F_CAPACITY = 2;
wire [7:0] f_occupancy = 8'(valid_reg) + 8'(full_reg);
wire [DATA_WIDTH:0] f_queue_word;
`include "axis_pipe_props.vh"
// the queue: the word the read pointer selects, then the other one
assign f_queue_word = (f_ahead == 8'd0) == !rd_sel_reg ? word0_reg : word1_reg;
always @(*) begin
    if (f_past_valid && !rst) begin
        assert(!full_reg || valid_reg);                       // full only with a word held
        assert(wr_sel_reg == (rd_sel_reg ^ (valid_reg ^ full_reg)));  // the pointers differ by the count
    end
end
`endif

endmodule

`resetall
