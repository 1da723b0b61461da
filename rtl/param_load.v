`resetall
`timescale 1ns / 1ps
`default_nettype none

/*
 * Parameter load: DATA_WIDTH-bit beats of the parameter block (docs/numerics.md
 * section 9: per component mu_x, mu_y, mu_z, rstd_x, rstd_y, rstd_z, w, pad of
 * EB bytes each, little-endian) to the core's parameter write port, one
 * component per clock (param_wr_en registered). Each element's low bits are
 * used. The beat holding the last component is consumed whole. start (while
 * idle) loads k >= 1; busy until the k-th write has been issued.
 */
module param_load #
(
    // AXI data width in bits (whole parameter records per beat)
    parameter DATA_WIDTH = 128,
    // components the core holds
    parameter K_MAX = 4,
    // widths of mu, rstd and w (docs/numerics.md section 2)
    parameter BW_MU = 8,
    parameter BW_RSTD = 8,
    parameter BW_PI = 8,
    // bytes per element: 1 if every parameter width <= 8, else 2
    parameter EB = 1
)
(
    input  wire                   clk,
    input  wire                   rst,

    input  wire                   start,
    input  wire [KW-1:0]          k,
    output wire                   busy,

    /*
     * Beats in
     */
    input  wire [DATA_WIDTH-1:0]  s_axis_tdata,
    input  wire                   s_axis_tvalid,
    output wire                   s_axis_tready,

    /*
     * Parameter write port
     */
    output wire                   param_wr_en,
    output wire [KIW-1:0]         param_wr_k,
    output wire [3*BW_MU-1:0]     param_wr_mu,
    output wire [3*BW_RSTD-1:0]   param_wr_rstd,
    output wire [BW_PI-1:0]       param_wr_w
);

localparam KW = $clog2(K_MAX + 1);
localparam KIW = K_MAX > 1 ? $clog2(K_MAX) : 1;
localparam RW = 64 * EB;           // record bits
localparam EW = 8 * EB;            // element bits
localparam RPB = DATA_WIDTH / RW;  // records per beat
localparam LW = RPB > 1 ? $clog2(RPB) : 1;

initial begin
    if (RPB < 1 || RPB * RW != DATA_WIDTH || (RPB > 1 && (1 << LW) != RPB)) begin
        $error("DATA_WIDTH must hold a power-of-two number of 64*EB-bit parameter records (instance %m)");
        $finish;
    end
    if (BW_MU > EW || BW_RSTD > EW || BW_PI > EW) begin
        $error("BW_MU, BW_RSTD and BW_PI must fit an element of 8*EB bits (instance %m)");
        $finish;
    end
end

reg [KW-1:0] left_reg;
reg [KIW-1:0] idx_reg;
reg [LW-1:0] lane_reg;
reg wr_en_reg;
reg [KIW-1:0] wr_k_reg;
reg [3*BW_MU-1:0] wr_mu_reg;
reg [3*BW_RSTD-1:0] wr_rstd_reg;
reg [BW_PI-1:0] wr_w_reg;
// left_reg != 0 and left_reg == 1, in registers of their own (set with the count): TREADY, which
// the beat slice in front of this block fans out to its word registers' enables, is then one gate
// from registers, not behind two compares of the count
reg left_nz_reg, left_one_reg;

wire lane_last = RPB == 1 || lane_reg == LW'(RPB - 1) || left_one_reg;
wire take = left_nz_reg && s_axis_tvalid;
assign s_axis_tready = left_nz_reg && lane_last;
assign busy = left_nz_reg || wr_en_reg;

assign param_wr_en = wr_en_reg;
assign param_wr_k = wr_k_reg;
assign param_wr_mu = wr_mu_reg;
assign param_wr_rstd = wr_rstd_reg;
assign param_wr_w = wr_w_reg;

wire [RW-1:0] rec = s_axis_tdata[lane_reg * RW +: RW];

always @(posedge clk) begin
    wr_en_reg <= take;
    if (take) begin
        wr_k_reg <= idx_reg;
        wr_mu_reg <= {rec[2*EW +: BW_MU], rec[EW +: BW_MU], rec[0 +: BW_MU]};
        wr_rstd_reg <= {rec[5*EW +: BW_RSTD], rec[4*EW +: BW_RSTD], rec[3*EW +: BW_RSTD]};
        wr_w_reg <= rec[6*EW +: BW_PI];
        left_reg <= left_reg - 1'b1;
        left_nz_reg <= left_reg != 1;
        left_one_reg <= left_reg == 2;
        idx_reg <= idx_reg + 1'b1;
        lane_reg <= lane_last ? {LW{1'b0}} : lane_reg + 1'b1;
    end

    if (start && !busy) begin
        left_reg <= k;
        left_nz_reg <= k != 0;
        left_one_reg <= k == 1;
        idx_reg <= {KIW{1'b0}};
        lane_reg <= {LW{1'b0}};
    end

    if (rst) begin
        left_reg <= {KW{1'b0}};
        left_nz_reg <= 1'b0;
        left_one_reg <= 1'b0;
        lane_reg <= {LW{1'b0}};
        wr_en_reg <= 1'b0;
    end
end

// the pad element, and the high bits of elements wider than their field
// verilator lint_off UNUSED
wire unused = &{1'b0, rec};
// verilator lint_on UNUSED

`ifdef FORMAL_PARAM_LOAD
`include "param_load_props.vh"
`endif

endmodule

`resetall
