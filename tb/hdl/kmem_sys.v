`resetall
`timescale 1ns / 1ps
`default_nettype none

/*
 * Whole-frame co-simulation top: kmem_top with its AXI4 master wired to the
 * ddr_model (a Verilog memory the testbench fills and reads directly), so
 * only the register port and the interrupt reach Python. Used by
 * tb/kmem_top/frame.py (pymodel.cosim); the module testbenches use kmem_top
 * itself behind cocotbext-axi models.
 */
module kmem_sys #
(
    parameter K_MAX = 4,
    parameter BW_Z = 8,
    parameter BW_MU = 8,
    parameter BW_RSTD = 8,
    parameter BW_PI = 8,
    parameter BW_G = 16,
    parameter BW_DIST = 20,
    parameter BW_L = 11,
    parameter BW_R = 8,
    parameter BW_S = 24,
    parameter SH_MU = 0,
    parameter SH_U = -4,
    parameter SH_LUT = 5,
    parameter SH_A_MAX = 0,
    parameter SH_TAU = 0,
    parameter ACC_ETA = 28,
    parameter ACC_RHO = 36,
    parameter ACC_TAU = 42,
    parameter LOG2_N_MAX = 20,
    // AXI4 master
    parameter DATA_WIDTH = 128,
    parameter ADDR_WIDTH = 40,
    parameter ID_WIDTH = 1,
    parameter MAX_BURST_LEN = 64,
    parameter RD_FIFO_DEPTH = 256,
    // AXI-Lite slave (= REGS_ADDR_WIDTH)
    parameter AXIL_ADDR_WIDTH = 8,
    // DDR model size, DATA_WIDTH-bit words
    parameter DDR_WORDS = 65536
)
(
    input  wire                        clk,
    input  wire                        rst,
    output wire                        irq,

    input  wire [AXIL_ADDR_WIDTH-1:0]  s_axil_awaddr,
    input  wire [2:0]                  s_axil_awprot,
    input  wire                        s_axil_awvalid,
    output wire                        s_axil_awready,
    input  wire [31:0]                 s_axil_wdata,
    input  wire [3:0]                  s_axil_wstrb,
    input  wire                        s_axil_wvalid,
    output wire                        s_axil_wready,
    output wire [1:0]                  s_axil_bresp,
    output wire                        s_axil_bvalid,
    input  wire                        s_axil_bready,
    input  wire [AXIL_ADDR_WIDTH-1:0]  s_axil_araddr,
    input  wire [2:0]                  s_axil_arprot,
    input  wire                        s_axil_arvalid,
    output wire                        s_axil_arready,
    output wire [31:0]                 s_axil_rdata,
    output wire [1:0]                  s_axil_rresp,
    output wire                        s_axil_rvalid,
    input  wire                        s_axil_rready
);

wire [ID_WIDTH-1:0] axi_awid;
wire [ADDR_WIDTH-1:0] axi_awaddr;
wire [8-1:0] axi_awlen;
wire [3-1:0] axi_awsize;
wire [2-1:0] axi_awburst;
wire axi_awlock;
wire [4-1:0] axi_awcache;
wire [3-1:0] axi_awprot;
wire axi_awvalid;
wire axi_awready;
wire [DATA_WIDTH-1:0] axi_wdata;
wire [DATA_WIDTH/8-1:0] axi_wstrb;
wire axi_wlast;
wire axi_wvalid;
wire axi_wready;
wire [ID_WIDTH-1:0] axi_bid;
wire [2-1:0] axi_bresp;
wire axi_bvalid;
wire axi_bready;
wire [ID_WIDTH-1:0] axi_arid;
wire [ADDR_WIDTH-1:0] axi_araddr;
wire [8-1:0] axi_arlen;
wire [3-1:0] axi_arsize;
wire [2-1:0] axi_arburst;
wire axi_arlock;
wire [4-1:0] axi_arcache;
wire [3-1:0] axi_arprot;
wire axi_arvalid;
wire axi_arready;
wire [ID_WIDTH-1:0] axi_rid;
wire [DATA_WIDTH-1:0] axi_rdata;
wire [2-1:0] axi_rresp;
wire axi_rlast;
wire axi_rvalid;
wire axi_rready;

kmem_top #(
    .K_MAX(K_MAX),
    .BW_Z(BW_Z),
    .BW_MU(BW_MU),
    .BW_RSTD(BW_RSTD),
    .BW_PI(BW_PI),
    .BW_G(BW_G),
    .BW_DIST(BW_DIST),
    .BW_L(BW_L),
    .BW_R(BW_R),
    .BW_S(BW_S),
    .SH_MU(SH_MU),
    .SH_U(SH_U),
    .SH_LUT(SH_LUT),
    .SH_A_MAX(SH_A_MAX),
    .SH_TAU(SH_TAU),
    .ACC_ETA(ACC_ETA),
    .ACC_RHO(ACC_RHO),
    .ACC_TAU(ACC_TAU),
    .LOG2_N_MAX(LOG2_N_MAX),
    .DATA_WIDTH(DATA_WIDTH),
    .ADDR_WIDTH(ADDR_WIDTH),
    .ID_WIDTH(ID_WIDTH),
    .MAX_BURST_LEN(MAX_BURST_LEN),
    .RD_FIFO_DEPTH(RD_FIFO_DEPTH),
    .AXIL_ADDR_WIDTH(AXIL_ADDR_WIDTH)
) kmem_inst (
    .clk(clk), .rst(rst), .irq(irq),
    .s_axil_awaddr(s_axil_awaddr), .s_axil_awprot(s_axil_awprot), .s_axil_awvalid(s_axil_awvalid), .s_axil_awready(s_axil_awready), .s_axil_wdata(s_axil_wdata), .s_axil_wstrb(s_axil_wstrb), .s_axil_wvalid(s_axil_wvalid), .s_axil_wready(s_axil_wready), .s_axil_bresp(s_axil_bresp), .s_axil_bvalid(s_axil_bvalid), .s_axil_bready(s_axil_bready), .s_axil_araddr(s_axil_araddr), .s_axil_arprot(s_axil_arprot), .s_axil_arvalid(s_axil_arvalid), .s_axil_arready(s_axil_arready), .s_axil_rdata(s_axil_rdata), .s_axil_rresp(s_axil_rresp), .s_axil_rvalid(s_axil_rvalid), .s_axil_rready(s_axil_rready),
    .m_axi_awid(axi_awid), .m_axi_awaddr(axi_awaddr), .m_axi_awlen(axi_awlen), .m_axi_awsize(axi_awsize), .m_axi_awburst(axi_awburst), .m_axi_awlock(axi_awlock), .m_axi_awcache(axi_awcache), .m_axi_awprot(axi_awprot), .m_axi_awvalid(axi_awvalid), .m_axi_awready(axi_awready), .m_axi_wdata(axi_wdata), .m_axi_wstrb(axi_wstrb), .m_axi_wlast(axi_wlast), .m_axi_wvalid(axi_wvalid), .m_axi_wready(axi_wready), .m_axi_bid(axi_bid), .m_axi_bresp(axi_bresp), .m_axi_bvalid(axi_bvalid), .m_axi_bready(axi_bready), .m_axi_arid(axi_arid), .m_axi_araddr(axi_araddr), .m_axi_arlen(axi_arlen), .m_axi_arsize(axi_arsize), .m_axi_arburst(axi_arburst), .m_axi_arlock(axi_arlock), .m_axi_arcache(axi_arcache), .m_axi_arprot(axi_arprot), .m_axi_arvalid(axi_arvalid), .m_axi_arready(axi_arready), .m_axi_rid(axi_rid), .m_axi_rdata(axi_rdata), .m_axi_rresp(axi_rresp), .m_axi_rlast(axi_rlast), .m_axi_rvalid(axi_rvalid), .m_axi_rready(axi_rready)
);

ddr_model #(
    .DATA_WIDTH(DATA_WIDTH), .ADDR_WIDTH(ADDR_WIDTH), .ID_WIDTH(ID_WIDTH), .WORDS(DDR_WORDS)
) ddr (
    .clk(clk), .rst(rst),
    .s_axi_awid(axi_awid), .s_axi_awaddr(axi_awaddr), .s_axi_awlen(axi_awlen), .s_axi_awvalid(axi_awvalid), .s_axi_awready(axi_awready), .s_axi_wdata(axi_wdata), .s_axi_wstrb(axi_wstrb), .s_axi_wlast(axi_wlast), .s_axi_wvalid(axi_wvalid), .s_axi_wready(axi_wready), .s_axi_bid(axi_bid), .s_axi_bresp(axi_bresp), .s_axi_bvalid(axi_bvalid), .s_axi_bready(axi_bready), .s_axi_arid(axi_arid), .s_axi_araddr(axi_araddr), .s_axi_arlen(axi_arlen), .s_axi_arvalid(axi_arvalid), .s_axi_arready(axi_arready), .s_axi_rid(axi_rid), .s_axi_rdata(axi_rdata), .s_axi_rresp(axi_rresp), .s_axi_rlast(axi_rlast), .s_axi_rvalid(axi_rvalid), .s_axi_rready(axi_rready)
);

// burst type, size, lock, cache and protection are fixed by kmem_top (INCR, full beats)
// verilator lint_off UNUSED
wire unused = &{1'b0, axi_awsize, axi_awburst, axi_awlock, axi_awcache, axi_awprot, axi_arsize, axi_arburst, axi_arlock, axi_arcache, axi_arprot};
// verilator lint_on UNUSED

endmodule

`resetall
