`default_nettype none

// formal/axis_pingpong.sby, task bmc_equiv (bounded, depth 20, from reset): axis_pingpong and axis_register, fed the same
// stream and the same sink ready, show the same handshake and the same words in every cycle,
// except that the ping-pong buffer is ready in the first cycle after a reset (the one difference
// its header states): the source is assumed to offer nothing in that cycle, as kmem_top's read
// engine and core do (each is reset with the buffer or empty when it leaves reset).
module axis_pingpong_equiv #
(
    parameter DATA_WIDTH = 4
)
(
    input wire                  clk,
    input wire                  rst,
    input wire [DATA_WIDTH-1:0] s_axis_tdata,
    input wire                  s_axis_tlast,
    input wire                  s_axis_tvalid,
    input wire                  m_axis_tready
);

wire [DATA_WIDTH-1:0] a_tdata, b_tdata;
wire a_tlast, b_tlast, a_tvalid, b_tvalid, a_tready, b_tready;

axis_register #(.DATA_WIDTH(DATA_WIDTH)) ref_inst (
    .clk(clk), .rst(rst),
    .s_axis_tdata(s_axis_tdata), .s_axis_tlast(s_axis_tlast), .s_axis_tvalid(s_axis_tvalid),
    .s_axis_tready(a_tready),
    .m_axis_tdata(a_tdata), .m_axis_tlast(a_tlast), .m_axis_tvalid(a_tvalid), .m_axis_tready(m_axis_tready)
);

axis_pingpong #(.DATA_WIDTH(DATA_WIDTH)) dut_inst (
    .clk(clk), .rst(rst),
    .s_axis_tdata(s_axis_tdata), .s_axis_tlast(s_axis_tlast), .s_axis_tvalid(s_axis_tvalid),
    .s_axis_tready(b_tready),
    .m_axis_tdata(b_tdata), .m_axis_tlast(b_tlast), .m_axis_tvalid(b_tvalid), .m_axis_tready(m_axis_tready)
);

reg f_past_valid = 1'b0;
reg f_rst_d = 1'b1;
always @(posedge clk) begin
    f_past_valid <= 1'b1;
    f_rst_d <= rst;
end

always @(*) begin
    if (!f_past_valid) begin
        assume(rst);
    end
    if (f_rst_d) begin
        assume(!s_axis_tvalid);  // nothing offered in the cycle after a reset
    end
    if (f_past_valid && !rst) begin
        assert(a_tvalid == b_tvalid);
        assert(!a_tvalid || (a_tdata == b_tdata && a_tlast == b_tlast));
        assert(f_rst_d || a_tready == b_tready);
    end
end

endmodule
