`resetall
`timescale 1ns / 1ps
`default_nettype none

/*
 * GetData's unpacking stage: DATA_WIDTH-bit beats of the point buffer
 * (docs/numerics.md section 9: records x, y, z, pad of EB bytes each,
 * little-endian) to one point per clock, x in the low BW_Z bits, tlast on the
 * n-th point. The beat holding the last point is consumed whole (its padding
 * records are dropped). Registered output; one point per clock while beats are
 * available and the output is not stalled. start (while idle) loads n >= 1;
 * busy until the n-th point has been taken.
 */
module point_unpack #
(
    // AXI data width in bits (whole point records per beat)
    parameter DATA_WIDTH = 128,
    // point coordinate width (docs/numerics.md section 1)
    parameter BW_Z = 8,
    // bytes per element: 1 if BW_Z <= 8, else 2
    parameter EB = 1,
    // width of the point count
    parameter N_WIDTH = 21
)
(
    input  wire                   clk,
    input  wire                   rst,

    input  wire                   start,
    input  wire [N_WIDTH-1:0]     n,
    output wire                   busy,

    /*
     * Beats in
     */
    input  wire [DATA_WIDTH-1:0]  s_axis_tdata,
    input  wire                   s_axis_tvalid,
    output wire                   s_axis_tready,

    /*
     * Points out
     */
    output wire [3*BW_Z-1:0]      m_axis_tdata,
    output wire                   m_axis_tlast,
    output wire                   m_axis_tvalid,
    input  wire                   m_axis_tready
);

localparam RW = 32 * EB;           // record bits
localparam PPB = DATA_WIDTH / RW;  // points per beat
localparam LW = PPB > 1 ? $clog2(PPB) : 1;

initial begin
    if (PPB < 1 || PPB * RW != DATA_WIDTH || (PPB > 1 && (1 << LW) != PPB)) begin
        $error("DATA_WIDTH must hold a power-of-two number of 32*EB-bit point records (instance %m)");
        $finish;
    end
    if (BW_Z > 8 * EB) begin
        $error("BW_Z must fit an element of 8*EB bits (instance %m)");
        $finish;
    end
end

reg [N_WIDTH-1:0] left_reg;
reg [LW-1:0] lane_reg;
reg [3*BW_Z-1:0] m_data_reg;
reg m_last_reg, m_valid_reg;
// left_reg != 0 and left_reg == 1, kept in registers of their own (set with the count, from the
// value it takes): TREADY, which GetData's beat path waits on, is not behind the count's compares
reg left_nz_reg, left_one_reg;

wire advance = !m_valid_reg || m_axis_tready;
wire lane_last = PPB == 1 || lane_reg == LW'(PPB - 1) || left_one_reg;
wire take = advance && left_nz_reg && s_axis_tvalid;

assign s_axis_tready = advance && left_nz_reg && lane_last;
assign m_axis_tdata = m_data_reg;
assign m_axis_tlast = m_last_reg;
assign m_axis_tvalid = m_valid_reg;
assign busy = left_nz_reg || m_valid_reg;

wire [RW-1:0] rec = s_axis_tdata[lane_reg * RW +: RW];

always @(posedge clk) begin
    if (take) begin
        m_data_reg <= {rec[2*8*EB +: BW_Z], rec[8*EB +: BW_Z], rec[0 +: BW_Z]};
        m_last_reg <= left_one_reg;
        m_valid_reg <= 1'b1;
        left_reg <= left_reg - 1'b1;
        left_nz_reg <= !left_one_reg;
        left_one_reg <= left_reg == 2;
        lane_reg <= lane_last ? {LW{1'b0}} : lane_reg + 1'b1;
    end else if (m_axis_tready) begin
        m_valid_reg <= 1'b0;
    end

    if (start && !busy) begin
        left_reg <= n;
        left_nz_reg <= n != 0;
        left_one_reg <= n == 1;
        lane_reg <= {LW{1'b0}};
    end

    if (rst) begin
        left_reg <= {N_WIDTH{1'b0}};
        left_nz_reg <= 1'b0;
        left_one_reg <= 1'b0;
        lane_reg <= {LW{1'b0}};
        m_valid_reg <= 1'b0;
        m_last_reg <= 1'b0;
    end
end

// the pad element, and the high bits of elements wider than their field
// verilator lint_off UNUSED
wire unused = &{1'b0, rec};

`ifdef FORMAL_POINT_UNPACK
`include "point_unpack_props.vh"
`endif
// verilator lint_on UNUSED

endmodule

`resetall
