`resetall
`timescale 1ns / 1ps
`default_nettype none

/*
 * Statistics writer: AXI4 write master storing a stream of 64-bit words (the
 * statistics block of docs/numerics.md section 9, trailer included) at `addr`.
 *
 * The words are packed little-endian into DATA_WIDTH-bit beats (word i of a
 * beat in bits 64*i +: 64); `beats` beats are written in INCR bursts split at
 * 4 KiB and at MAX_BURST_LEN, full strobes. The address channel runs ahead of
 * the data (several bursts outstanding); AW and W step through the same burst
 * sequence. The block must fill whole beats (true for (K+1)*64 bytes and beats
 * up to 64 bytes), and the address must be aligned to the beat.
 * `err` (sticky, cleared by start) is set by a SLVERR/DECERR write response;
 * the rest of the block is still written, so the pass ends normally and no write
 * leaves the block. busy is high from start until the cycle after the last
 * response. W leaves through a two-entry skid buffer (its output register and one spare, as
 * verilog-axis' axis_register with REG_TYPE 2): WREADY enables the output register and sets the
 * spare's flag, and no count of the writer waits for it.
 * start is honoured only while !busy. Input tlast is not needed (the count is).
 */
module stat_writer #
(
    // AXI data width in bits (a power-of-two number of 64-bit words)
    parameter DATA_WIDTH = 128,
    // AXI address width
    parameter ADDR_WIDTH = 40,
    // AXI ID width (one ID is used)
    parameter ID_WIDTH = 1,
    // width of the 64-bit word count of the block
    parameter LEN_WIDTH = 12,
    // 1..256 (AXI4 INCR)
    parameter MAX_BURST_LEN = 64
)
(
    input  wire                   clk,
    input  wire                   rst,

    /*
     * Command
     */
    input  wire                   start,
    input  wire [ADDR_WIDTH-1:0]  addr,
    input  wire [LEN_WIDTH-1:0]   beats,
    output wire                   busy,
    output wire                   err,

    /*
     * Words in
     */
    input  wire [63:0]            s_axis_tdata,
    input  wire                   s_axis_tlast,
    input  wire                   s_axis_tvalid,
    output wire                   s_axis_tready,

    /*
     * AXI4 write master
     */
    output wire [ID_WIDTH-1:0]    m_axi_awid,
    output wire [ADDR_WIDTH-1:0]  m_axi_awaddr,
    output wire [7:0]             m_axi_awlen,
    output wire [2:0]             m_axi_awsize,
    output wire [1:0]             m_axi_awburst,
    output wire                   m_axi_awvalid,
    input  wire                   m_axi_awready,
    output wire [DATA_WIDTH-1:0]  m_axi_wdata,
    output wire [DATA_WIDTH/8-1:0] m_axi_wstrb,
    output wire                   m_axi_wlast,
    output wire                   m_axi_wvalid,
    input  wire                   m_axi_wready,
    input  wire [ID_WIDTH-1:0]    m_axi_bid,
    input  wire [1:0]             m_axi_bresp,
    input  wire                   m_axi_bvalid,
    output wire                   m_axi_bready
);

localparam BYTES = DATA_WIDTH / 8;
localparam BSH = $clog2(BYTES);
localparam WPB = DATA_WIDTH / 64;
localparam LW = WPB > 1 ? $clog2(WPB) : 1;
localparam BLW = $clog2(MAX_BURST_LEN) + 1;
// PAGE_BEATS, PAGE_NEAR, PAGE_FROM, burst_lim() and burst_min(): the 4 KiB page and the next burst's length
`include "axi_burst_len.vh"

initial begin
    if (WPB * 64 != DATA_WIDTH || (1 << BSH) != BYTES || (WPB > 1 && (1 << LW) != WPB)) begin
        $error("DATA_WIDTH must be a power-of-two number of 64-bit words (instance %m)");
        $finish;
    end
    if (MAX_BURST_LEN < 1 || MAX_BURST_LEN > 256) begin
        $error("MAX_BURST_LEN must be 1..256 (AXI4 INCR) (instance %m)");
        $finish;
    end
end

// ---------------------------------------------------------------- AW
reg [ADDR_WIDTH-1:0] aw_addr_reg;
reg [LEN_WIDTH-1:0] aw_left_reg;
reg [ADDR_WIDTH-1:0] awaddr_reg;
reg [7:0] awlen_reg;
reg awvalid_reg;
// Each channel's next burst length is formed in two register steps from the address and the
// count, the page limit (*_lim_reg) and then the length (aw_len_reg, w_len_reg), and used two
// cycles after they settle (*_len_fresh_reg): the length arithmetic stays out of the request and
// data paths. AW may then issue every third cycle (it runs ahead); with two words a beat, W waits
// a cycle only when a burst of one beat is followed at once by another.
reg [BLW-1:0] aw_lim_reg, aw_len_reg;
reg aw_lim_fresh_reg, aw_len_fresh_reg;
wire [BLW-1:0] aw_len = aw_len_reg;
wire aw_issue = aw_len_fresh_reg && aw_left_reg != 0 && (!awvalid_reg || m_axi_awready);

assign m_axi_awid = {ID_WIDTH{1'b0}};
assign m_axi_awaddr = awaddr_reg;
assign m_axi_awlen = awlen_reg;
assign m_axi_awsize = 3'(BSH);
assign m_axi_awburst = 2'b01;
assign m_axi_awvalid = awvalid_reg;

// ---------------------------------------------------------------- W: pack words into beats
reg [ADDR_WIDTH-1:0] w_addr_reg;
reg [LEN_WIDTH-1:0] w_left_reg;     // beats not yet started in a burst
reg [BLW-1:0] w_burst_reg;          // beats left in the current burst
reg [LW-1:0] lane_reg;
reg [DATA_WIDTH-1:0] wdata_reg, skid_data_reg;
reg wlast_reg, wvalid_reg, skid_last_reg, skid_valid_reg;
reg [BLW-1:0] w_lim_reg, w_len_reg;
reg w_lim_fresh_reg, w_len_fresh_reg;
wire [BLW-1:0] w_len = w_len_reg;
// w_left_reg != 0 and w_burst_reg != 0, kept in registers of their own (set with the counts, from
// the values they take): the input's TREADY is then two gates from registers, not a compare of
// both counts in front of the take
reg w_left_nz_reg, w_burst_nz_reg;

wire beat_done = WPB == 1 || lane_reg == LW'(WPB - 1);
// W is a skid buffer: the output register (wvalid_reg, wdata_reg, wlast_reg) and a spare
// (skid_*). A beat is taken while the spare is empty (w_free, a register: WREADY is not in the
// take, so not in front of any count), into the output register when it is empty or being
// taken (w_out_free), else into the spare; the spare moves to the output register at the next
// WREADY, in a cycle that takes nothing. WREADY enables the output register alone, as it did the
// single W register before, and neither data register's enable is the take (the spare's: below).
// No beat reaches W later than with that single register, whose take waited for
// WREADY (w_free = !wvalid_reg || m_axi_wready, issue 12's ninth to thirteenth rounds); a beat
// completed while the one ahead of it waits can be sooner (with two words a beat, the second
// word is taken in the stall cycle instead of after it).
wire w_free = !skid_valid_reg;
wire w_out_free = !wvalid_reg || m_axi_wready;
wire active = w_left_nz_reg || w_burst_nz_reg;
// a beat that starts a burst needs its length
assign s_axis_tready = active && (!beat_done || (w_free && (w_burst_nz_reg || w_len_fresh_reg)));
wire take = s_axis_tvalid && s_axis_tready;
wire emit = take && beat_done;
// WLAST of the beat being emitted: the last of a new burst of one, or of the burst under way
wire beat_last = w_burst_reg == 0 ? w_len == 1 : w_burst_reg == 1;

assign m_axi_wdata = wdata_reg;
assign m_axi_wstrb = {BYTES{1'b1}};
assign m_axi_wlast = wlast_reg;
assign m_axi_wvalid = wvalid_reg;

// ---------------------------------------------------------------- B
reg [LEN_WIDTH-1:0] b_pending_reg;  // bursts issued, response not yet received
reg err_reg;
assign m_axi_bready = 1'b1;
assign err = err_reg;
// busy comes from a register, set by the start and cleared the cycle after the transfer's last
// response (busy_now, the condition itself, is one cycle ahead of it and never high without it):
// the start's acceptance, which every count's load depends on, is then one gate from registers
wire busy_now = aw_left_reg != 0 || awvalid_reg || active || wvalid_reg || skid_valid_reg
                || b_pending_reg != 0;
reg busy_reg;
assign busy = busy_reg;

// verilator lint_off UNUSED
wire unused = &{1'b0, s_axis_tlast, m_axi_bresp[0], m_axi_bid};
// verilator lint_on UNUSED

// words 0 .. WPB-2 of the beat being assembled wait in asm_reg (shifted down, so the first
// word of a beat ends in the low lane)
wire [DATA_WIDTH-1:0] beat_data;
generate
    if (WPB == 1) begin : gen_one
        assign beat_data = s_axis_tdata;
    end else if (WPB == 2) begin : gen_two
        // loaded in every cycle the beat's first word is due (lane 0): it is read only in lane 1,
        // after the take that moved the lane, so its enable is the lane register, not the take
        reg [63:0] asm_reg;
        assign beat_data = {s_axis_tdata, asm_reg};
        always @(posedge clk) begin
            if (lane_reg == 1'b0) begin
                asm_reg <= s_axis_tdata;
            end
        end
    end else begin : gen_pack
        reg [DATA_WIDTH-65:0] asm_reg;
        assign beat_data = {s_axis_tdata, asm_reg};
        always @(posedge clk) begin
            if (take) begin
                asm_reg <= {s_axis_tdata, asm_reg[DATA_WIDTH-65:64]};
            end
        end
    end
endgenerate

wire accept_start = start && !busy_reg;

always @(posedge clk) begin
    busy_reg <= accept_start || busy_now;
    aw_lim_reg <= burst_lim(aw_addr_reg[11:BSH]);
    aw_lim_fresh_reg <= !(aw_issue || accept_start);
    aw_len_reg <= burst_min(aw_lim_reg, aw_left_reg);
    aw_len_fresh_reg <= aw_lim_fresh_reg && !(aw_issue || accept_start);
    w_lim_reg <= burst_lim(w_addr_reg[11:BSH]);
    w_lim_fresh_reg <= !((emit && w_burst_reg == 0) || accept_start);
    w_len_reg <= burst_min(w_lim_reg, w_left_reg);
    w_len_fresh_reg <= w_lim_fresh_reg && !((emit && w_burst_reg == 0) || accept_start);

    b_pending_reg <= b_pending_reg + LEN_WIDTH'(aw_issue) - LEN_WIDTH'(m_axi_bvalid);
    if (m_axi_bvalid && m_axi_bresp[1]) begin
        err_reg <= 1'b1;
    end

    if (aw_issue) begin
        awaddr_reg <= aw_addr_reg;
        awlen_reg <= 8'(aw_len - 1'b1);
        awvalid_reg <= 1'b1;
        aw_addr_reg <= aw_addr_reg + (ADDR_WIDTH'(aw_len) << BSH);
        aw_left_reg <= aw_left_reg - LEN_WIDTH'(aw_len);
    end else if (m_axi_awready) begin
        awvalid_reg <= 1'b0;
    end

    if (take) begin
        lane_reg <= lane_reg + 1'b1;
    end

    if (w_out_free) begin
        wdata_reg <= skid_valid_reg ? skid_data_reg : beat_data;
        wlast_reg <= skid_valid_reg ? skid_last_reg : beat_last;
        wvalid_reg <= skid_valid_reg || emit;
    end
    // the spare loads in every cycle it is empty (its enable a register, not WREADY) and keeps the
    // beat emitted while the output register waits
    if (!skid_valid_reg) begin
        skid_data_reg <= beat_data;
        skid_last_reg <= beat_last;
    end
    skid_valid_reg <= !w_out_free && (skid_valid_reg || emit);
    if (emit) begin
        if (w_burst_reg == 0) begin
            w_burst_reg <= w_len - 1'b1;
            w_burst_nz_reg <= w_len != 1;
            w_addr_reg <= w_addr_reg + (ADDR_WIDTH'(w_len) << BSH);
            w_left_reg <= w_left_reg - LEN_WIDTH'(w_len);
            w_left_nz_reg <= w_left_reg != LEN_WIDTH'(w_len);
        end else begin
            w_burst_reg <= w_burst_reg - 1'b1;
            w_burst_nz_reg <= w_burst_reg != 1;
        end
    end

    if (accept_start) begin
        aw_addr_reg <= addr;
        aw_left_reg <= beats;
        w_addr_reg <= addr;
        w_left_reg <= beats;
        w_left_nz_reg <= beats != 0;
        w_burst_reg <= {BLW{1'b0}};
        w_burst_nz_reg <= 1'b0;
        lane_reg <= {LW{1'b0}};
        err_reg <= 1'b0;
    end

    if (rst) begin
        aw_left_reg <= {LEN_WIDTH{1'b0}};
        awvalid_reg <= 1'b0;
        w_left_reg <= {LEN_WIDTH{1'b0}};
        w_left_nz_reg <= 1'b0;
        w_burst_reg <= {BLW{1'b0}};
        w_burst_nz_reg <= 1'b0;
        lane_reg <= {LW{1'b0}};
        wvalid_reg <= 1'b0;
        skid_valid_reg <= 1'b0;
        busy_reg <= 1'b0;
        wlast_reg <= 1'b0;
        b_pending_reg <= {LEN_WIDTH{1'b0}};
        err_reg <= 1'b0;
        aw_lim_fresh_reg <= 1'b0;
        aw_len_fresh_reg <= 1'b0;
        w_lim_fresh_reg <= 1'b0;
        w_len_fresh_reg <= 1'b0;
    end
end

`ifdef FORMAL_STAT_WRITER
`include "stat_writer_props.vh"
`endif

endmodule

`resetall
