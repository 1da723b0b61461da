`resetall
`timescale 1ns / 1ps
`default_nettype none

/*
 * AXI4-Stream register slice (skid buffer).
 *
 * Breaks every combinational path between the two sides: tdata/tvalid are
 * registered, and so is s_axis_tready (computed from an early term). When the
 * sink stalls, the word already accepted goes to a temporary register, so the
 * slice never drops a word and never needs tready to be combinational.
 * Throughput: one word per clock with m_axis_tready held high.
 * Latency: a word accepted on clock edge t is on m_axis after edge t (1 cycle).
 */
module axis_register #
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

reg [WORD_WIDTH-1:0] m_word_reg;
reg                  m_valid_reg, m_valid_next;
reg [WORD_WIDTH-1:0] temp_word_reg;
reg                  temp_valid_reg, temp_valid_next;
reg                  s_ready_reg;

reg store_input_to_output;
reg store_input_to_temp;
reg store_temp_to_output;

// ready next cycle if the output is free now, or nothing is held and no word can arrive to fill it
wire s_ready_early = m_axis_tready || (!temp_valid_reg && (!m_valid_reg || !s_axis_tvalid));

assign s_axis_tready = s_ready_reg;
assign m_axis_tdata = m_word_reg[DATA_WIDTH-1:0];
assign m_axis_tlast = m_word_reg[DATA_WIDTH];
assign m_axis_tvalid = m_valid_reg;

always @* begin
    m_valid_next = m_valid_reg;
    temp_valid_next = temp_valid_reg;
    store_input_to_output = 1'b0;
    store_input_to_temp = 1'b0;
    store_temp_to_output = 1'b0;

    if (s_ready_reg) begin
        if (m_axis_tready || !m_valid_reg) begin
            // output free: the input goes straight there
            m_valid_next = s_axis_tvalid;
            store_input_to_output = 1'b1;
        end else begin
            // output held: park the input
            temp_valid_next = s_axis_tvalid;
            store_input_to_temp = 1'b1;
        end
    end else if (m_axis_tready) begin
        // input blocked: drain the parked word
        m_valid_next = temp_valid_reg;
        temp_valid_next = 1'b0;
        store_temp_to_output = 1'b1;
    end
end

always @(posedge clk) begin
    m_valid_reg <= m_valid_next;
    temp_valid_reg <= temp_valid_next;
    s_ready_reg <= s_ready_early;

    if (store_input_to_output) begin
        m_word_reg <= {s_axis_tlast, s_axis_tdata};
    end else if (store_temp_to_output) begin
        m_word_reg <= temp_word_reg;
    end

    if (store_input_to_temp) begin
        temp_word_reg <= {s_axis_tlast, s_axis_tdata};
    end

    if (rst) begin
        m_valid_reg <= 1'b0;
        temp_valid_reg <= 1'b0;
        s_ready_reg <= 1'b0;
    end
end

`ifdef FORMAL_AXIS_PIPE
// ---------------------------------------------------------------- formal (formal/axis_register.sby)
localparam F_CAPACITY = 2;
wire [7:0] f_occupancy = 8'(m_valid_reg) + 8'(temp_valid_reg);
wire [DATA_WIDTH:0] f_queue_word;
`include "axis_pipe_props.vh"
// the queue: the output register, then the parked word
assign f_queue_word = f_ahead == 8'd0 ? m_word_reg : temp_word_reg;
always @(*) begin
    if (f_past_valid && !rst) begin
        assert(!temp_valid_reg || m_valid_reg);    // a word is parked only behind a held one
        assert(!temp_valid_reg || !s_ready_reg);   // and then the input is blocked
    end
end
`endif

endmodule

`resetall
