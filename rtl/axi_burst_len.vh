// The next AXI4 burst's length, shared by axi_rd_dma and stat_writer: `include it in the module
// body after the including module's BYTES (bytes per beat), BSH = log2(BYTES), BLW =
// clog2(MAX_BURST_LEN) + 1 and its parameters MAX_BURST_LEN and LEN_WIDTH.

// the 4 KiB page in beats; PAGE_NEAR: its boundary always limits a burst; else it does exactly
// from beat PAGE_FROM + 1 of a page on
localparam integer PAGE_BEATS = 4096 / BYTES;
localparam PAGE_NEAR = PAGE_BEATS <= MAX_BURST_LEN;
localparam integer PAGE_FROM = PAGE_NEAR ? 0 : PAGE_BEATS - MAX_BURST_LEN;

// beats of the next burst from beat bi of its 4 KiB page with `left` beats to go:
// min(left, MAX_BURST_LEN, beats to the boundary), in two steps that a module may register
// apart (burst_lim, then burst_min): the boundary is nearer than MAX_BURST_LEN beats exactly when
// bi is above a constant, and its distance then fits in BLW bits; `left` is compared in BLW bits
// when its higher bits are 0
function [BLW-1:0] burst_lim;  // min(MAX_BURST_LEN, beats to the boundary)
    input [11-BSH:0] bi;
    begin
        burst_lim = PAGE_NEAR || 32'(bi) > PAGE_FROM ? BLW'(PAGE_BEATS - 32'(bi)) : BLW'(MAX_BURST_LEN);
    end
endfunction

function [BLW-1:0] burst_min;  // min(left, lim)
    input [BLW-1:0] lim;
    input [LEN_WIDTH-1:0] left;
    begin
        burst_min = (left >> BLW) == 0 && BLW'(left) < lim ? BLW'(left) : lim;
    end
endfunction

function [BLW-1:0] burst_len;  // both steps in one (the writer's proof: its expected burst)
    input [11-BSH:0] bi;
    input [LEN_WIDTH-1:0] left;
    begin
        burst_len = burst_min(burst_lim(bi), left);
    end
endfunction
