`resetall
`timescale 1ns / 1ps
`default_nettype none

/*
 * AXI4-Stream FIFO (first-word fall-through, registered output).
 *
 * DEPTH words of RAM plus the output register: DEPTH + 1 words in flight.
 * Handshake: a transfer is tvalid && tready on each side. s_axis_tready is
 * high whenever the RAM is not full; m_axis_tvalid comes from a register.
 * Throughput: one word per clock in and out at the same time, no bubbles.
 * Latency: a word accepted on clock edge t is on m_axis at edge t + 2.
 * Pointers are one bit wider than the address: empty when equal, full when
 * only the top bit differs. The empty and full flags are registers of their own
 * (kept equal to the pointers' comparisons; the formal job asserts both), so
 * the RAM's read and write enables are one gate from registers: in a block RAM
 * they are the ports' clock and write enables, at the end of a long route, and
 * s_axis_tready is a register. A read and a write never address the
 * same word in one cycle (a read needs a word there, a write a free one; the
 * formal job asserts it), so the RAM carries no_rw_check: synthesis need not
 * add the bypass that models a collision, which would put a multiplexer after
 * the block RAM's output and keep its output register from being used.
 */
module axis_fifo #
(
    // width of tdata in bits
    parameter DATA_WIDTH = 8,
    // RAM words (a power of two, >= 2)
    parameter DEPTH = 16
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
`ifdef FORMAL_FIFO_WORDS
    ,
    // formal only (formal/axi_rd_dma.sby): the words held, RAM and output register
    output wire [$clog2(DEPTH)+1:0] f_words
`endif
);

localparam ADDR_WIDTH = $clog2(DEPTH);
localparam WORD_WIDTH = DATA_WIDTH + 1;

initial begin
    if (DEPTH < 2 || (1 << ADDR_WIDTH) != DEPTH) begin
        $error("DEPTH must be a power of two >= 2 (instance %m)");
        $finish;
    end
end

(* no_rw_check *) reg [WORD_WIDTH-1:0] mem [0:DEPTH-1];

reg [ADDR_WIDTH:0] wr_ptr_reg;
reg [ADDR_WIDTH:0] wr_ptr_next_reg;  // wr_ptr_reg + 1
reg [ADDR_WIDTH:0] rd_ptr_reg;
reg [ADDR_WIDTH:0] rd_ptr_next_reg;  // rd_ptr_reg + 1
reg                empty_reg;        // wr_ptr_reg == rd_ptr_reg
reg                full_reg;         // wr_ptr_reg == rd_ptr_reg + DEPTH

reg [WORD_WIDTH-1:0] m_word_reg;
reg                  m_valid_reg;

wire empty = empty_reg;
wire full = full_reg;

wire write = s_axis_tvalid && !full;
// move a word from RAM to the output register when it is empty or being taken
wire read = !empty && (!m_valid_reg || m_axis_tready);

assign s_axis_tready = !full;
assign m_axis_tdata = m_word_reg[DATA_WIDTH-1:0];
assign m_axis_tlast = m_word_reg[DATA_WIDTH];
assign m_axis_tvalid = m_valid_reg;

always @(posedge clk) begin
    if (write) begin
        mem[wr_ptr_reg[ADDR_WIDTH-1:0]] <= {s_axis_tlast, s_axis_tdata};
        wr_ptr_reg <= wr_ptr_next_reg;
        wr_ptr_next_reg <= wr_ptr_next_reg + 1'b1;
    end

    if (read) begin
        m_word_reg <= mem[rd_ptr_reg[ADDR_WIDTH-1:0]];
        m_valid_reg <= 1'b1;
        rd_ptr_reg <= rd_ptr_next_reg;
        rd_ptr_next_reg <= rd_ptr_next_reg + 1'b1;
    end else if (m_axis_tready) begin
        m_valid_reg <= 1'b0;
    end

    // empty after this edge: a write leaves a word in the RAM; a read alone empties it when it
    // takes the last word (the write pointer one ahead of the read pointer)
    if (write) begin
        empty_reg <= 1'b0;
    end else if (read) begin
        empty_reg <= wr_ptr_reg == rd_ptr_next_reg;
    end
    // full after this edge: a read leaves a free word; a write alone fills the RAM when it takes
    // the last free word (the write pointer then DEPTH ahead of the read pointer)
    if (read) begin
        full_reg <= 1'b0;
    end else if (write) begin
        full_reg <= wr_ptr_next_reg == {~rd_ptr_reg[ADDR_WIDTH], rd_ptr_reg[ADDR_WIDTH-1:0]};
    end

    if (rst) begin
        wr_ptr_reg <= {ADDR_WIDTH+1{1'b0}};
        wr_ptr_next_reg <= (ADDR_WIDTH+1)'(1);
        rd_ptr_reg <= {ADDR_WIDTH+1{1'b0}};
        rd_ptr_next_reg <= (ADDR_WIDTH+1)'(1);
        empty_reg <= 1'b1;
        full_reg <= 1'b0;
        m_valid_reg <= 1'b0;
    end
end

`ifdef FORMAL_FIFO_WORDS
// the words held, for a formal run of a module around the FIFO (formal/axi_rd_dma.sby) and for
// this module's own (formal/axis_fifo.sby defines both macros): one count of them
wire [ADDR_WIDTH:0] f_ram_words = wr_ptr_reg - rd_ptr_reg;  // modulo 2 DEPTH
assign f_words = (ADDR_WIDTH+2)'(f_ram_words) + (ADDR_WIDTH+2)'(m_valid_reg);
always @(*) begin
    if (!rst) begin
        assert(f_ram_words <= (ADDR_WIDTH+1)'(DEPTH));  // the pointers never overrun
        // the registered flags and pointers are what they stand for
        assert(empty_reg == (wr_ptr_reg == rd_ptr_reg));
        assert(full_reg == (wr_ptr_reg == {~rd_ptr_reg[ADDR_WIDTH], rd_ptr_reg[ADDR_WIDTH-1:0]}));
        assert(rd_ptr_next_reg == rd_ptr_reg + 1'b1);
        assert(wr_ptr_next_reg == wr_ptr_reg + 1'b1);
        // no read-write collision (the RAM's no_rw_check)
        assert(!(read && write && rd_ptr_reg[ADDR_WIDTH-1:0] == wr_ptr_reg[ADDR_WIDTH-1:0]));
    end
end
`endif

`ifdef FORMAL_AXIS_PIPE
// ---------------------------------------------------------------- formal (formal/axis_fifo.sby)
localparam F_CAPACITY = DEPTH + 1;
// f_words and its overrun assertion come from FORMAL_FIFO_WORDS, which formal/axis_fifo.sby defines
// too (without it f_words is undeclared, an error under `default_nettype none)
wire [7:0] f_occupancy = 8'(f_words);  // RAM words and the output register
wire [DATA_WIDTH:0] f_queue_word;
`include "axis_pipe_props.vh"
// the queue: the output register (if valid), then the RAM from rd_ptr on
wire [ADDR_WIDTH:0] f_ram_pos = rd_ptr_reg + (ADDR_WIDTH+1)'(f_ahead) - (ADDR_WIDTH+1)'(m_valid_reg);
assign f_queue_word = m_valid_reg && f_ahead == 8'd0 ? m_word_reg : mem[f_ram_pos[ADDR_WIDTH-1:0]];
`endif

endmodule

`resetall
