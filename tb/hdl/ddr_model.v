`resetall
`timescale 1ns / 1ps
`default_nettype none

/*
 * DDR model for whole-frame co-simulation: an AXI4 slave over a word array
 * the testbench reads and writes directly (mem, public), so the simulator
 * moves every beat without calling Python.
 *
 * One read burst and one write burst at a time, INCR only, a beat per clock
 * once a burst is accepted (one idle cycle between bursts), always OKAY.
 * Addresses are BASE-relative; an access outside the array is a simulation
 * error. Fault injection and channel pauses are the cocotbext-axi AxiSlave's
 * job (tb/kmem_ps.py); this model is for speed.
 */
module ddr_model #
(
    parameter DATA_WIDTH = 128,
    parameter ADDR_WIDTH = 40,
    parameter ID_WIDTH = 1,
    parameter WORDS = 65536
)
(
    input  wire                        clk,
    input  wire                        rst,

    input  wire [ID_WIDTH-1:0]         s_axi_awid,
    input  wire [ADDR_WIDTH-1:0]       s_axi_awaddr,
    input  wire [7:0]                  s_axi_awlen,
    input  wire                        s_axi_awvalid,
    output wire                        s_axi_awready,
    input  wire [DATA_WIDTH-1:0]       s_axi_wdata,
    input  wire [DATA_WIDTH/8-1:0]     s_axi_wstrb,
    input  wire                        s_axi_wlast,
    input  wire                        s_axi_wvalid,
    output wire                        s_axi_wready,
    output wire [ID_WIDTH-1:0]         s_axi_bid,
    output wire [1:0]                  s_axi_bresp,
    output wire                        s_axi_bvalid,
    input  wire                        s_axi_bready,
    input  wire [ID_WIDTH-1:0]         s_axi_arid,
    input  wire [ADDR_WIDTH-1:0]       s_axi_araddr,
    input  wire [7:0]                  s_axi_arlen,
    input  wire                        s_axi_arvalid,
    output wire                        s_axi_arready,
    output wire [ID_WIDTH-1:0]         s_axi_rid,
    output wire [DATA_WIDTH-1:0]       s_axi_rdata,
    output wire [1:0]                  s_axi_rresp,
    output wire                        s_axi_rlast,
    output wire                        s_axi_rvalid,
    input  wire                        s_axi_rready
);

localparam BYTES = DATA_WIDTH / 8;
localparam BSH = $clog2(BYTES);
localparam IW = $clog2(WORDS);

reg [DATA_WIDTH-1:0] mem [0:WORDS-1] /* verilator public_flat_rw */;

// ---------------------------------------------------------------- reads
reg rd_active_reg, rvalid_reg, rlast_reg;
reg [IW-1:0] rd_idx_reg;
reg [7:0] rd_left_reg;
reg [ID_WIDTH-1:0] rid_reg;
reg [DATA_WIDTH-1:0] rdata_reg;

assign s_axi_arready = !rd_active_reg;
assign s_axi_rid = rid_reg;
assign s_axi_rdata = rdata_reg;
assign s_axi_rresp = 2'b00;
assign s_axi_rlast = rlast_reg;
assign s_axi_rvalid = rvalid_reg;

always @(posedge clk) begin
    if (s_axi_arvalid && !rd_active_reg) begin
        if ((s_axi_araddr >> BSH) + ADDR_WIDTH'(s_axi_arlen) >= ADDR_WIDTH'(WORDS)) begin
            $error("ddr_model: read beyond the model at 0x%0h", s_axi_araddr);
        end
        rd_active_reg <= 1'b1;
        rd_idx_reg <= IW'(s_axi_araddr >> BSH);
        rd_left_reg <= s_axi_arlen;
        rid_reg <= s_axi_arid;
        rvalid_reg <= 1'b0;
    end else if (rd_active_reg && (!rvalid_reg || s_axi_rready)) begin
        if (rvalid_reg && rlast_reg) begin
            rd_active_reg <= 1'b0;
            rvalid_reg <= 1'b0;
        end else begin
            rdata_reg <= mem[rd_idx_reg];
            rlast_reg <= rd_left_reg == 8'd0;
            rvalid_reg <= 1'b1;
            rd_idx_reg <= rd_idx_reg + 1'b1;
            rd_left_reg <= rd_left_reg - 1'b1;
        end
    end
    if (rst) begin
        rd_active_reg <= 1'b0;
        rvalid_reg <= 1'b0;
        rlast_reg <= 1'b0;
    end
end

// ---------------------------------------------------------------- writes
reg wr_active_reg, bvalid_reg;
reg [IW-1:0] wr_idx_reg;
reg [ID_WIDTH-1:0] bid_reg;
wire [DATA_WIDTH-1:0] wmask;

genvar b;
generate
    for (b = 0; b < BYTES; b = b + 1) begin : gen_strb
        assign wmask[b*8 +: 8] = {8{s_axi_wstrb[b]}};
    end
endgenerate

assign s_axi_awready = !wr_active_reg && !bvalid_reg;
assign s_axi_wready = wr_active_reg;
assign s_axi_bid = bid_reg;
assign s_axi_bresp = 2'b00;
assign s_axi_bvalid = bvalid_reg;

always @(posedge clk) begin
    if (s_axi_awvalid && s_axi_awready) begin
        if ((s_axi_awaddr >> BSH) + ADDR_WIDTH'(s_axi_awlen) >= ADDR_WIDTH'(WORDS)) begin
            $error("ddr_model: write beyond the model at 0x%0h", s_axi_awaddr);
        end
        wr_active_reg <= 1'b1;
        wr_idx_reg <= IW'(s_axi_awaddr >> BSH);
        bid_reg <= s_axi_awid;
    end
    if (s_axi_wvalid && wr_active_reg) begin
        mem[wr_idx_reg] <= (mem[wr_idx_reg] & ~wmask) | (s_axi_wdata & wmask);
        wr_idx_reg <= wr_idx_reg + 1'b1;
        if (s_axi_wlast) begin
            wr_active_reg <= 1'b0;
            bvalid_reg <= 1'b1;
        end
    end
    if (bvalid_reg && s_axi_bready) begin
        bvalid_reg <= 1'b0;
    end
    if (rst) begin
        wr_active_reg <= 1'b0;
        bvalid_reg <= 1'b0;
    end
end

endmodule

`resetall
