`resetall
`timescale 1ns / 1ps
`default_nettype none

/*
 * CalProb (docs/numerics.md sections 3 and 5): K_MAX processing elements, one
 * point per clock.
 *
 * PE k (gen_pe[k], rtl/calprob_pe.v) computes, for the point z, g_k and the
 * far word L_k (EM) or the exact squared distance D_k (K-means), and the output
 * word k (BW_V bits) is {L_k, g_k} or D_k. Each PE makes three phi look-ups a
 * point; PHI_LOGIC of them (the last ones, j >= 3 - PHI_LOGIC) read a copy of
 * the table built from logic, one each (gen_pe[k].gen_lookup[j].gen_logic,
 * rtl/phi_rom_lut.v), and the other NB = 3 - PHI_LOGIC share block RAMs: the
 * NB * K_MAX look-ups, PE k's look-up j numbered k * NB + j, are served by
 * ceil(NB * K_MAX / 2) dual-port ROMs (gen_phi_rom[r], rtl/phi_rom.v: one block
 * RAM each), look-ups 2r and 2r + 1 on ROM r. With PHI_LOGIC = 1 (the default)
 * ROM k serves PE k's first two look-ups and its third is in logic: K_MAX
 * RAMB18s where all three in block RAM take 1.5 K_MAX, for about 80 LUTs a PE on
 * UltraScale+ (docs/synthesis.md), where the table's logic is one slice deep per
 * bit (LUT6, MUXF7, MUXF8, MUXF9). On a device of 4-input LUTs it is a tree of
 * several (ECP5: the core's worst path in two of five placements), so build
 * there with PHI_LOGIC = 0. Both ROMs read in two enabled cycles, so PHI_LOGIC
 * changes resources and paths, never a value or a cycle.
 * A = sat(rnd(w * rstd0 * rstd1 * rstd2, min(a_shift, SH_A_MAX)), 32) is formed
 * here when the parameters are written (param_wr_*), not per point, and stored
 * in the PE; a_shift (A_SHIFT) must be stable while they are written. mu, rstd
 * and w > 0 reach the PE on the write; A follows A_DELAY = 6 cycles later (its
 * first products, their operand registers for the second product, that product,
 * the shift's two stages and the rounding each get a register), which is in time:
 * the first point after the write reads A at its stage 14 (A_STAGE).
 * In K-means mode axis j's squared difference is shifted left by 2 * km_shift[j]
 * (KM_SHIFT: every axis in the finest axis' unit, docs/numerics.md section 5).
 * Parameters may be written only while no point is in the pipeline (the core
 * guarantees it). Components k >= k_active produce words that AllocateResp
 * ignores. g_shift and km_shift are copied into each PE when its parameters
 * are written (rtl/calprob_pe.v: no one register drives every PE's shifters),
 * so they must be set before the writes and hold until the pass's last point.
 * The pipeline advances when its output register is free (backpressure stalls
 * it, nothing is lost). tlast passes through.
 * Latency: 18 cycles (d; the |d| product, its operands registered first; u and
 * D; the phi look-up and the ROM's output register; two Phi products, each with
 * its operands registered and rounded in a stage of its own; A*Phi in two halves,
 * its operand registered, and their sum; its shift's coarse step; its rounding;
 * g saturated and selected),
 * from the input transfer to m_axis_tvalid (rtl/calprob_pe.v lists the stages).
 */
module calprob #
(
    // processing elements (components evaluated in parallel)
    parameter K_MAX = 4,
    // point coordinate bits (signed)
    parameter BW_Z = 8,
    // mean bits (signed), at most BW_Z
    parameter BW_MU = 8,
    // RStd = 1/sigma bits (unsigned)
    parameter BW_RSTD = 8,
    // weight bits (unsigned)
    parameter BW_PI = 8,
    // g bits (unsigned)
    parameter BW_G = 16,
    // K-means squared-distance bits, with room for the KM_SHIFT scale
    parameter BW_DIST = 20,
    // far-word bits (EM: L = the sum of the three table indices)
    parameter BW_L = 11,
    // mu LSB = 2^SH_MU grid units
    parameter SH_MU = 0,
    // u = rnd(|d| * rstd, SH_U); negative: shift left
    parameter SH_U = -4,
    // LUT index = u >> SH_LUT
    parameter SH_LUT = 5,
    // A = rnd(w * r0 * r1 * r2, min(a_shift, SH_A_MAX)); SH_A_MAX = max(0, BW_PI + 3 * BW_RSTD - 32)
    parameter SH_A_MAX = 0,
    // the PEs' A Phi: 1 for 27 x 18 multipliers (DSP48E2), 0 for 18 x 18 (rtl/calprob_pe.v)
    parameter A_DSP27 = 1,
    // phi look-ups a PE reads from a table in logic instead of block RAM, 0..3 (above)
    parameter PHI_LOGIC = 1
)
(
    input  wire                    clk,
    input  wire                    rst,

    // 0: EM, 1: K-means; the g shift (G_SHIFT, 0..47), the A shift (A_SHIFT) and the
    // per-axis K-means scale (KM_SHIFT: x [1:0], y [3:2], z [5:4]) of this pass
    input  wire                    alg,
    input  wire [5:0]              g_shift,
    input  wire [5:0]              a_shift,
    input  wire [5:0]              km_shift,

    /*
     * Parameter write port
     */
    input  wire                    param_wr_en,
    input  wire [KIW-1:0]          param_wr_k,
    input  wire [3*BW_MU-1:0]      param_wr_mu,
    input  wire [3*BW_RSTD-1:0]    param_wr_rstd,
    input  wire [BW_PI-1:0]        param_wr_w,

    /*
     * Points in
     */
    input  wire [3*BW_Z-1:0]       s_axis_tdata,
    input  wire                    s_axis_tlast,
    input  wire                    s_axis_tvalid,
    output wire                    s_axis_tready,

    /*
     * g or D per component out
     */
    output wire [K_MAX*BW_V-1:0]   m_axis_tdata,
    output wire                    m_axis_tlast,
    output wire                    m_axis_tvalid,
    input  wire                    m_axis_tready
);

// output word per component: {L, g} in EM, D in K-means
localparam BW_V = BW_G + BW_L > BW_DIST ? BW_G + BW_L : BW_DIST;
localparam KIW = K_MAX > 1 ? $clog2(K_MAX) : 1;
// the amplitude A: 32 bits, a window on the exact product of BW_AF bits
localparam BW_A = 32;
localparam BW_AF = BW_PI + 3 * BW_RSTD;
// the phi table's address and word width (rtl/phi_rom.v checks them against rtl/phi_lut.vh)
localparam PHI_AW = 9;
localparam PHI_BW = 16;
// the look-ups in block RAM: NB a PE, N_BLOOKUP in all, on N_ROM dual-port ROMs; the buses
// between the PEs and the ROMs one ROM wide when there is none (PHI_LOGIC = 3)
localparam NB = 3 - PHI_LOGIC;
localparam N_BLOOKUP = NB * K_MAX;
localparam N_ROM = (N_BLOOKUP + 1) / 2;
localparam N_ROM_W = N_ROM > 0 ? N_ROM : 1;
localparam STAGES = 18;
// the PE stage whose register takes A Phi (rtl/calprob_pe.v): a point reads A on entering it
localparam A_STAGE = 14;
// cycles from a parameter write to its A in a_new_q6, ready for the PE's register (the steps below)
localparam A_DELAY = 6;

initial begin
    if (K_MAX < 1) begin
        $error("K_MAX must be >= 1 (instance %m)");
        $finish;
    end
    if (PHI_LOGIC < 0 || PHI_LOGIC > 3) begin
        $error("PHI_LOGIC (%0d) must be 0..3: the phi look-ups of a PE in logic (instance %m)", PHI_LOGIC);
        $finish;
    end
    if (BW_MU > BW_Z) begin
        $error("BW_MU (%0d) must not exceed BW_Z (%0d) (instance %m)", BW_MU, BW_Z);
        $finish;
    end
    if (SH_A_MAX != (BW_AF > BW_A ? BW_AF - BW_A : 0)) begin
        $error("SH_A_MAX must be max(0, BW_PI + 3 * BW_RSTD - %0d) (instance %m)", BW_A);
        $finish;
    end
end

// ---------------------------------------------------------------- pipeline control
reg [STAGES-1:0] valid_reg;
reg [STAGES-1:0] last_reg;
wire advance = !valid_reg[STAGES-1] || m_axis_tready;
assign s_axis_tready = advance;
assign m_axis_tvalid = valid_reg[STAGES-1];
assign m_axis_tlast = last_reg[STAGES-1];

always @(posedge clk) begin
    if (advance) begin
        valid_reg <= {valid_reg[STAGES-2:0], s_axis_tvalid};
        last_reg <= {last_reg[STAGES-2:0], s_axis_tlast};
    end
    if (rst) begin
        valid_reg <= {STAGES{1'b0}};
    end
end

// amplitude of the parameters being written: the exact product, rounded by the A shift, saturated,
// in six registered steps (A_DELAY): w r0 and r1 r2; the same again, the second product's operand
// registers (a multiplier's input registers: no product feeds another unregistered); their
// product; its shift (rtl/rnd_shift.v's two registers); A = sat(rnd(a_full, a_sh), 32)
localparam BW_W1 = BW_PI + BW_RSTD;
localparam BW_W2 = 2 * BW_RSTD;
reg [BW_W1-1:0] a_p01_q1, a_p01_q2;
reg [BW_W2-1:0] a_p23_q1, a_p23_q2;
reg [BW_AF-1:0] a_full_q3;
wire [BW_A-1:0] a_rnd;
reg [BW_A-1:0] a_new_q6;
reg [A_DELAY-1:0] a_en_reg;
reg [A_DELAY*KIW-1:0] a_k_reg;
wire [5:0] a_sh = a_shift > 6'(SH_A_MAX) ? 6'(SH_A_MAX) : a_shift;

rnd_shift #(
    .IN_WIDTH(BW_AF),
    .OUT_WIDTH(BW_A),
    .SHIFT_WIDTH(6)
)
a_rnd_inst (
    .clk(clk),
    .en(1'b1),
    .x(a_full_q3),
    .shift(a_sh),
    .out(a_rnd)
);

always @(posedge clk) begin
    a_p01_q1 <= BW_W1'(param_wr_w) * BW_W1'(param_wr_rstd[0 +: BW_RSTD]);
    a_p23_q1 <= BW_W2'(param_wr_rstd[BW_RSTD +: BW_RSTD]) * BW_W2'(param_wr_rstd[2*BW_RSTD +: BW_RSTD]);
    a_p01_q2 <= a_p01_q1;
    a_p23_q2 <= a_p23_q1;
    a_full_q3 <= BW_AF'(a_p01_q2) * BW_AF'(a_p23_q2);
    a_new_q6 <= a_rnd;
    a_en_reg <= {a_en_reg[A_DELAY-2:0], param_wr_en};
    a_k_reg <= {a_k_reg[(A_DELAY-1)*KIW-1:0], param_wr_k};
    if (rst) begin
        a_en_reg <= {A_DELAY{1'b0}};
    end
end

// ---------------------------------------------------------------- processing elements
wire [2*N_ROM_W*PHI_AW-1:0] rom_addr;
wire [2*N_ROM_W*PHI_BW-1:0] rom_data;

genvar k, j, r;
generate
    for (k = 0; k < K_MAX; k = k + 1) begin : gen_pe
        wire [3*PHI_AW-1:0] phi_addr;
        wire [3*PHI_BW-1:0] phi_data;

        calprob_pe #(
            .BW_Z(BW_Z),
            .BW_MU(BW_MU),
            .BW_RSTD(BW_RSTD),
            .BW_G(BW_G),
            .BW_DIST(BW_DIST),
            .BW_L(BW_L),
            .BW_A(BW_A),
            .A_DSP27(A_DSP27),
            .SH_MU(SH_MU),
            .SH_U(SH_U),
            .SH_LUT(SH_LUT),
            .PHI_AW(PHI_AW),
            .PHI_BW(PHI_BW),
            .BW_V(BW_V)
        )
        pe_inst (
            .clk(clk),
            .advance(advance),
            .alg(alg),
            .g_shift(g_shift),
            .km_shift(km_shift),
            .wr_en(param_wr_en && param_wr_k == KIW'(k)),
            .wr_mu(param_wr_mu),
            .wr_rstd(param_wr_rstd),
            .wr_live(param_wr_w != {BW_PI{1'b0}}),
            .wr_a_en(a_en_reg[A_DELAY-1] && a_k_reg[(A_DELAY-1)*KIW +: KIW] == KIW'(k)),
            .wr_a(a_new_q6),
            .z(s_axis_tdata),
            .phi_addr(phi_addr),
            .phi_data(phi_data),
            .out(m_axis_tdata[k*BW_V +: BW_V])
        );

        for (j = 0; j < 3; j = j + 1) begin : gen_lookup
            if (j < NB) begin : gen_block
                // block-RAM look-up k * NB + j
                assign rom_addr[(k*NB+j)*PHI_AW +: PHI_AW] = phi_addr[j*PHI_AW +: PHI_AW];
                assign phi_data[j*PHI_BW +: PHI_BW] = rom_data[(k*NB+j)*PHI_BW +: PHI_BW];
            end else begin : gen_logic
                phi_rom_lut #(
                    .ADDR_WIDTH(PHI_AW),
                    .DATA_WIDTH(PHI_BW)
                )
                rom_inst (
                    .clk(clk),
                    .en(advance),
                    .addr(phi_addr[j*PHI_AW +: PHI_AW]),
                    .data(phi_data[j*PHI_BW +: PHI_BW])
                );
            end
        end
    end

    // the ports beyond the last block-RAM look-up read entry 0, unused: the last ROM's second
    // port when N_BLOOKUP is odd, the whole (ROM-less) bus when it is 0
    if (N_BLOOKUP < 2 * N_ROM_W) begin : gen_rom_tail
        assign rom_addr[2*N_ROM_W*PHI_AW-1 : N_BLOOKUP*PHI_AW] = {(2*N_ROM_W-N_BLOOKUP)*PHI_AW{1'b0}};
    end

    for (r = 0; r < N_ROM; r = r + 1) begin : gen_phi_rom
        phi_rom #(
            .ADDR_WIDTH(PHI_AW),
            .DATA_WIDTH(PHI_BW)
        )
        rom_inst (
            .clk(clk),
            .en(advance),
            .addr_a(rom_addr[2*r*PHI_AW +: PHI_AW]),
            .addr_b(rom_addr[(2*r+1)*PHI_AW +: PHI_AW]),
            .data_a(rom_data[2*r*PHI_BW +: PHI_BW]),
            .data_b(rom_data[(2*r+1)*PHI_BW +: PHI_BW])
        );
    end

    if (N_ROM == 0) begin : gen_no_rom
        assign rom_data = {2*PHI_BW{1'b0}};
        wire [2*PHI_AW+2*PHI_BW-1:0] rom_unused = {rom_addr, rom_data};
    end
endgenerate

// the last ROM's second port: unused when N_BLOOKUP is odd (otherwise PE K_MAX-1's last block look-up)
wire [PHI_BW-1:0] phi_unused = rom_data[2*N_ROM_W*PHI_BW-1 -: PHI_BW];

`ifndef SYNTHESIS
`ifndef FORMAL
// The header's contracts, checked in simulation (docs/verification.md): parameters are written only
// while no point is in the pipeline or entering it, A_SHIFT holds while they are written, a
// delayed A lands before any point has entered stage A_STAGE (where it is read), and a point enters
// with G_SHIFT and KM_SHIFT as they were at the last parameter write (the PEs' copies). Not compiled
// in a formal run (Yosys' read -formal defines FORMAL, not SYNTHESIS): the first and the third are
// assertions of the core's job there (below), the second and the fourth are not in any formal run.
reg contract_wr_reg;
reg [5:0] contract_a_shift_reg;
reg contract_copied_reg;
reg [11:0] contract_copy_reg;
// the window in which A_SHIFT is read: from the first write until the last one's A is shifted
wire contract_a_shift_read = param_wr_en || a_en_reg[2:0] != 3'd0;
always @(posedge clk) begin
    contract_wr_reg <= contract_a_shift_read && !rst;
    contract_a_shift_reg <= a_shift;
    if (!rst && param_wr_en && (valid_reg != {STAGES{1'b0}} || (s_axis_tvalid && advance))) begin
        $fatal(1, "calprob: contract broken: a parameter written while a point is in the pipeline (%m)");
    end
    if (!rst && contract_a_shift_read && contract_wr_reg && a_shift != contract_a_shift_reg) begin
        $fatal(1, "calprob: contract broken: A_SHIFT changed while the parameters were written (%m)");
    end
    if (!rst && a_en_reg[A_DELAY-1] && valid_reg[STAGES-1:A_STAGE-2] != {(STAGES-A_STAGE+2){1'b0}}) begin
        $fatal(1, "calprob: A written after a point passed the stage that reads it (%m)");
    end
    if (rst) begin
        contract_copied_reg <= 1'b0;
    end else if (param_wr_en) begin
        contract_copied_reg <= 1'b1;
        contract_copy_reg <= {g_shift, km_shift};
    end
    if (!rst && contract_copied_reg && s_axis_tvalid && advance && {g_shift, km_shift} != contract_copy_reg) begin
        $fatal(1, "calprob: contract broken: G_SHIFT or KM_SHIFT changed after the parameters were written (%m)");
    end
end
`endif
`endif

`ifdef FORMAL_KMEM_CORE
// The header's contracts in the core's formal run (formal/kmem_core.sby; the simulation checks
// above are not compiled in formal runs), where they follow from the core's contract: no parameter
// written while a point is in the pipeline or entering it, and a delayed A lands before any point
// has entered stage A_STAGE. CalProb's own job (formal/calprob.sby) leaves the parameter port free, so
// neither holds there.
reg f_cp_past_valid = 1'b0;
always @(posedge clk) f_cp_past_valid <= 1'b1;
always @(*) begin
    if (f_cp_past_valid && !rst) begin
        if (param_wr_en) begin
            assert(valid_reg == {STAGES{1'b0}} && !(s_axis_tvalid && advance));
        end
        if (a_en_reg[A_DELAY-1]) begin
            assert(valid_reg[STAGES-1:A_STAGE-2] == {(STAGES-A_STAGE+2){1'b0}});
        end
    end
end
`endif

`ifdef FORMAL_CALPROB
// ---------------------------------------------------------------- formal (formal/calprob.sby)
// the STAGES stages as one chain moved by advance; tlast is the sideband carried unchanged
localparam F_STAGES = STAGES;
localparam F_TAG_W = 1;
localparam F_PAY_W = K_MAX * BW_V + 1;
wire [F_STAGES-1:0] f_stage_valid = valid_reg;
wire [F_STAGES-1:0] f_stage_load = {F_STAGES{advance}};
wire [F_STAGES-1:0] f_stage_tag = last_reg;
wire f_in_tag = s_axis_tlast;
wire [F_PAY_W-1:0] f_out_payload = {m_axis_tlast, m_axis_tdata};
`include "shift_pipe_props.vh"
`endif

endmodule

`resetall
