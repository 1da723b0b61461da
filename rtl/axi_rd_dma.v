`resetall
`timescale 1ns / 1ps
`default_nettype none

/*
 * AXI4 read engine of GetData and the parameter load: reads `beats` data beats
 * from `addr` and streams them out in order.
 *
 * INCR bursts of full-width beats, split at 4 KiB boundaries and at
 * MAX_BURST_LEN beats; the address must be aligned to the beat. Several reads
 * are outstanding at once: a burst is requested only when the FIFO has room for
 * all of its beats not already reserved, so R is never back-pressured by a full
 * FIFO and the read channel streams at full rate while memory answers.
 *
 * Output: one beat per transfer, from a register behind the FIFO (the RAM's
 * output register: see below); tlast on the last beat of the transfer; tuser
 * set on a beat whose response was SLVERR/DECERR. `err` is sticky per transfer
 * (cleared by start).
 * cancel: stop requesting, drop every beat still due and every beat in the FIFO
 * and its output register (the output stays idle) and go idle once all
 * requested beats have arrived and been dropped. busy (a register) is high from
 * the cycle after start until the cycle after the last beat has arrived (normal)
 * or all are dropped (cancel: the FIFO and the output register are then empty);
 * they may still hold beats for the consumer when busy falls in normal operation.
 * start is honoured only while !busy and not in a cycle with cancel.
 */
module axi_rd_dma #
(
    // AXI data width in bits (a power-of-two number of bytes)
    parameter DATA_WIDTH = 128,
    // AXI address width
    parameter ADDR_WIDTH = 40,
    // AXI ID width (one ID is used: responses in order)
    parameter ID_WIDTH = 1,
    // width of the beat count of a transfer
    parameter LEN_WIDTH = 20,
    // 1..256 (AXI4 INCR)
    parameter MAX_BURST_LEN = 64,
    // beats; at least MAX_BURST_LEN, a power of two
    parameter FIFO_DEPTH = 256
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
    input  wire                   cancel,
    output wire                   busy,
    output wire                   err,

    /*
     * Beats out
     */
    output wire [DATA_WIDTH-1:0]  m_axis_tdata,
    output wire                   m_axis_tuser,
    output wire                   m_axis_tlast,
    output wire                   m_axis_tvalid,
    input  wire                   m_axis_tready,

    /*
     * AXI4 read master
     */
    output wire [ID_WIDTH-1:0]    m_axi_arid,
    output wire [ADDR_WIDTH-1:0]  m_axi_araddr,
    output wire [7:0]             m_axi_arlen,
    output wire [2:0]             m_axi_arsize,
    output wire [1:0]             m_axi_arburst,
    output wire                   m_axi_arvalid,
    input  wire                   m_axi_arready,
    input  wire [ID_WIDTH-1:0]    m_axi_rid,
    input  wire [DATA_WIDTH-1:0]  m_axi_rdata,
    input  wire [1:0]             m_axi_rresp,
    input  wire                   m_axi_rlast,
    input  wire                   m_axi_rvalid,
    output wire                   m_axi_rready
);

localparam BYTES = DATA_WIDTH / 8;
localparam BSH = $clog2(BYTES);
localparam CW = $clog2(FIFO_DEPTH) + 1;
localparam BLW = $clog2(MAX_BURST_LEN) + 1;
// PAGE_BEATS, PAGE_NEAR, PAGE_FROM, burst_lim() and burst_min(): the 4 KiB page and the next burst's length
`include "axi_burst_len.vh"

initial begin
    if (BYTES * 8 != DATA_WIDTH || (1 << BSH) != BYTES) begin
        $error("DATA_WIDTH must be a power-of-two number of bytes (instance %m)");
        $finish;
    end
    if (ADDR_WIDTH <= 12) begin
        $error("ADDR_WIDTH must exceed 12 (the 4 KiB page offset) (instance %m)");
        $finish;
    end
    if (BYTES > 4096) begin
        $error("DATA_WIDTH must not exceed 4 KiB a beat (bursts are split at 4 KiB) (instance %m)");
        $finish;
    end
    if (MAX_BURST_LEN < 1 || MAX_BURST_LEN > 256) begin
        $error("MAX_BURST_LEN must be 1..256 (AXI4 INCR) (instance %m)");
        $finish;
    end
    if (FIFO_DEPTH < MAX_BURST_LEN || (1 << (CW - 1)) != FIFO_DEPTH) begin
        $error("FIFO_DEPTH must be a power of two >= MAX_BURST_LEN (instance %m)");
        $finish;
    end
end

reg [ADDR_WIDTH-1:0] addr_reg;
reg [LEN_WIDTH-1:0] req_left_reg;   // beats not yet requested
reg [LEN_WIDTH-1:0] rcv_left_reg;   // beats of the transfer not yet arrived (tlast)
reg [CW-1:0] pending_reg;           // requested, not yet arrived: <= FIFO_DEPTH (the credit), so CW bits
reg [CW-1:0] credit_reg;            // FIFO slots neither filled nor reserved
reg flush_reg;
reg landed_reg;  // a beat taken from R in the cycle before: in the FIFO's RAM, not yet at its output
reg err_reg;

reg [ADDR_WIDTH-1:0] araddr_reg;
reg [7:0] arlen_reg;
reg arvalid_reg;

assign m_axi_arid = {ID_WIDTH{1'b0}};  // one ID: responses in order
assign m_axi_araddr = araddr_reg;
assign m_axi_arlen = arlen_reg;
assign m_axi_arsize = 3'(BSH);
assign m_axi_arburst = 2'b01;
assign m_axi_arvalid = arvalid_reg;

assign err = err_reg;

// ---------------------------------------------------------------- burst length
// The next burst's length, min(beats left, MAX_BURST_LEN, beats to the 4 KiB boundary), is
// formed in two register steps from addr_reg and req_left_reg: the page limit (lim_reg, fresh a
// cycle after they settle: lim_fresh_reg), then the length (len_reg, fresh a cycle after that:
// len_fresh_reg). A burst can be requested every third cycle at most, which keeps the length
// arithmetic out of the request path and costs nothing while bursts are longer than three beats;
// the first request comes three cycles after the start (burst_lim(), burst_min():
// axi_burst_len.vh, included above).
reg [BLW-1:0] lim_reg;
reg lim_fresh_reg;
reg [BLW-1:0] len_reg;
reg len_fresh_reg;
wire [BLW-1:0] len = len_reg;

// The request's other conditions come from registers set a cycle ahead too, exact or safe
// whenever len_fresh_reg is high (no request, start or cancel in the two cycles before, so neither
// req_left_reg nor the credit fell since): req_left_nz_reg is req_left_reg != 0; credit_ok_reg
// says the credit was at least MAX_BURST_LEN (>= len) a cycle ago. A burst then waits for room
// for the longest burst, not for its own length: the same at full rate, where the FIFO has room.
reg req_left_nz_reg, credit_ok_reg;

// The address update: a burst never crosses a 4 KiB page, so its bytes are added to the page
// offset alone (13 bits with the carry out of the page) and the page number above takes its
// increment, formed a cycle ahead (addr_hi_inc_reg, current whenever lim_fresh_reg is high, and so
// whenever len_fresh_reg is: addr_reg did not change at the last edge), when the burst ends on the
// boundary: the length's register is in front of a 13-bit carry chain and a multiplexer, not a
// 40-bit chain.
localparam HW = ADDR_WIDTH - 12;
reg [HW-1:0] addr_hi_inc_reg;
wire [12:0] page_sum = {1'b0, addr_reg[11:0]} + 13'(32'(len) << BSH);
wire [ADDR_WIDTH-1:0] addr_after = {page_sum[12] ? addr_hi_inc_reg : addr_reg[ADDR_WIDTH-1:12], page_sum[11:0]};

wire issue = len_fresh_reg && !flush_reg && req_left_nz_reg && (!arvalid_reg || m_axi_arready)
             && credit_ok_reg;
wire accept_start = start && !busy_reg && !cancel;

// ---------------------------------------------------------------- R into the FIFO
wire fifo_in_ready;
wire r_take = m_axi_rvalid && fifo_in_ready;
assign m_axi_rready = fifo_in_ready;

wire [DATA_WIDTH-1:0] fifo_data;
wire fifo_user, fifo_last, fifo_valid;
// the output register (below) takes a beat when it is empty or being taken
wire out_load;
wire fifo_pop = fifo_valid && (flush_reg || out_load);
`ifdef FORMAL_AXI_RD_DMA
wire [CW:0] f_fifo_words;  // the FIFO's words (formal only: formal/axi_rd_dma_props.vh)
`endif

axis_fifo #(
    .DATA_WIDTH(DATA_WIDTH + 1), .DEPTH(FIFO_DEPTH)
) fifo_inst (
    .clk(clk), .rst(rst),
    .s_axis_tdata({m_axi_rresp[1], m_axi_rdata}), .s_axis_tlast(rcv_left_reg == 1),
    .s_axis_tvalid(m_axi_rvalid), .s_axis_tready(fifo_in_ready),
    .m_axis_tdata({fifo_user, fifo_data}), .m_axis_tlast(fifo_last), .m_axis_tvalid(fifo_valid),
    .m_axis_tready(fifo_pop)
`ifdef FORMAL_AXI_RD_DMA
    , .f_words(f_fifo_words)
`endif
);

// ---------------------------------------------------------------- output register
// The FIFO's output word is its block RAM's read register, whose clock-to-out is long (5.8 ns on
// ECP5 speed 6 without REGMODE OUTREG; a RAMB36 without DOB_REG is slow too): it feeds no logic
// here but this one plain register, one enable and no reset, which a synthesis tool can pack into
// the RAM's own output register (Lattice's and Xilinx's do; `make timing` does for Yosys). It is
// a pipeline stage: one beat a clock at full rate, a stall holds it, one cycle more latency.
reg [DATA_WIDTH+1:0] out_word_reg;
reg out_valid_reg;
assign out_load = !out_valid_reg || m_axis_tready;

assign m_axis_tdata = out_word_reg[DATA_WIDTH-1:0];
assign m_axis_tuser = out_word_reg[DATA_WIDTH];
assign m_axis_tlast = out_word_reg[DATA_WIDTH+1];
assign m_axis_tvalid = out_valid_reg && !flush_reg;

// while flushing, busy until the FIFO is empty: a beat taken on the last edge is in the FIFO's RAM
// one cycle before its output shows it (busy once fell there and left the beat for the next
// transfer's consumer: found by formal/kmem_top.sby). The output register is emptied in the
// flush's first cycle, which busy covers (a cancel sets it).
// busy comes from a register, set by the start or a cancel (a flush of beats left in the FIFO)
// and cleared the cycle after busy_now (the condition itself) falls, so it is high whenever
// busy_now is: the consumer's control (the sequencer's parameter-to-points step, which starts
// point_unpack) and the start's acceptance are one gate from registers, not behind the counts'
// zero tests
wire busy_now = req_left_reg != 0 || pending_reg != 0 || arvalid_reg
                || (flush_reg && (fifo_valid || landed_reg));
// busy_now while flushing: a cancel cleared req_left_reg, and nothing loads it until the flush ends
wire flush_busy = pending_reg != 0 || arvalid_reg || fifo_valid || landed_reg;
reg busy_reg;
assign busy = busy_reg;

// the R channel's rlast is implied by the beat count; one ID
// verilator lint_off UNUSED
wire unused = &{1'b0, m_axi_rlast, m_axi_rresp[0], m_axi_rid};
// verilator lint_on UNUSED

always @(posedge clk) begin
    if (out_load) begin
        out_word_reg <= {fifo_last, fifo_user, fifo_data};
    end
    // a flush empties it (the beat is dropped, as the FIFO's)
    if (flush_reg) begin
        out_valid_reg <= 1'b0;
    end else if (out_load) begin
        out_valid_reg <= fifo_valid;
    end
    if (rst) begin
        out_valid_reg <= 1'b0;
    end
end

// The credit: its sum is formed from registers and the request only selects, so the request logic
// is not in front of an adder. A slot popped from the FIFO returns to the credit a cycle later
// (pop_d_reg), which keeps the pop's handshake logic out of the adder too: the credit is then at
// most one slot low, never high. The outstanding count likewise: its sum with the length is formed
// from registers and selected by the request; R's handshake, which arrives late, stays its last
// term (a selected sum with it in front measured a worse path).
reg pop_d_reg;
wire [CW-1:0] credit_back = credit_reg + CW'(pop_d_reg);
wire [CW-1:0] pending_up = pending_reg + CW'(len);

always @(posedge clk) begin
    pop_d_reg <= fifo_pop;
    credit_reg <= issue ? credit_back - CW'(len) : credit_back;
    pending_reg <= (issue ? pending_up : pending_reg) - CW'(r_take);
    landed_reg <= r_take;

    // The AR register's address and length follow the next request's whenever the register is free,
    // so they are taken on the issue edge without the issue as their enable (48 loads fewer on the
    // request's net); they are read only with ARVALID, and held with it.
    if (!arvalid_reg || m_axi_arready) begin
        araddr_reg <= addr_reg;
        arlen_reg <= 8'(len - 1'b1);
    end
    if (issue) begin
        arvalid_reg <= 1'b1;
        addr_reg <= addr_after;
        req_left_reg <= req_left_reg - LEN_WIDTH'(len);
    end else if (m_axi_arready) begin
        arvalid_reg <= 1'b0;
    end

    if (r_take) begin
        rcv_left_reg <= rcv_left_reg - 1'b1;
        if (m_axi_rresp[1]) begin
            err_reg <= 1'b1;
        end
    end

    if (cancel) begin
        flush_reg <= 1'b1;
        req_left_reg <= {LEN_WIDTH{1'b0}};
    end else if (flush_reg && !flush_busy) begin
        flush_reg <= 1'b0;
    end
    busy_reg <= accept_start || cancel || busy_now;  // the two ways busy_now can rise

    addr_hi_inc_reg <= addr_reg[ADDR_WIDTH-1:12] + 1'b1;
    lim_reg <= burst_lim(addr_reg[11:BSH]);
    lim_fresh_reg <= !(issue || accept_start || cancel);
    len_reg <= burst_min(lim_reg, req_left_reg);
    len_fresh_reg <= lim_fresh_reg && !(issue || accept_start || cancel);
    req_left_nz_reg <= req_left_reg != 0;
    credit_ok_reg <= credit_reg >= CW'(MAX_BURST_LEN);

    // a cancel in the same cycle wins: a start beside it would leave flush set with beats to
    // request, which nothing would ever request (found by formal/axi_rd_dma.sby)
    if (accept_start) begin
        addr_reg <= addr;
        req_left_reg <= beats;
        rcv_left_reg <= beats;
        err_reg <= 1'b0;
    end

    if (rst) begin
        req_left_reg <= {LEN_WIDTH{1'b0}};
        rcv_left_reg <= {LEN_WIDTH{1'b0}};
        pending_reg <= {CW{1'b0}};
        credit_reg <= CW'(FIFO_DEPTH);
        arvalid_reg <= 1'b0;
        flush_reg <= 1'b0;
        busy_reg <= 1'b0;
        landed_reg <= 1'b0;
        pop_d_reg <= 1'b0;
        err_reg <= 1'b0;
        lim_fresh_reg <= 1'b0;
        len_fresh_reg <= 1'b0;
        req_left_nz_reg <= 1'b0;
        credit_ok_reg <= 1'b0;
    end
end

`ifdef FORMAL_AXI_RD_DMA
`include "axi_rd_dma_props.vh"
`endif

endmodule

`resetall
