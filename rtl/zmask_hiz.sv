// ZMASK HiZ coarse test and update (Paper IV, Listings 1-4), as the C++
// core rtl_models/hiz_zmask.{h,cpp} and zmask_update_rules of
// rtl_models/shader_core.cpp implement them: one operation takes one ZMASK
// tile's entry, the triangle's covered samples of that tile and its
// [lo, hi] order keys, and returns the coarse decision (Listing 1,
// generalised to L layers and every compare function) and the updated entry
// (Listing 3, Listing 4's prose merge rule, the direction switch of §4, the
// may-discard rule). docs/VERIFICATION.md describes the ports and timing.
//
// Entry: dir (0 Less, 1 Greater), single (Less: zmin; Greater: zmax),
// layer[0..3] (Less: zmax_i; Greater: zmin_i), selection bit planes sel0,
// sel1 (layer of sample s = sel0[s] | sel1[s] << 1). n_samples (1..128) and
// n_layers (2..4) are inputs, as they are fields of the C++ entry. The
// Greater representation is updated as the Less one on mirrored keys (~k),
// as in the C++ core, so tie-breaks mirror exactly.
//
// Handshake: the operation is taken in a cycle with in_valid && in_ready;
// out_valid is high for one cycle when its result is on the out_ ports.
// Stages: TEST (decision; direction switch; mirror), UPDATE (Listing 3:
// zmin, the triangle's layer mask, NotEqual raise), MERGE (free layer or
// Listing 4's closest pair; un-mirror; out_valid). An operation taken at
// clock edge k has its result valid after edge k + 3: 4 cycles a ZMASK tile.
//
// FAULT_MERGE_TIES (a compile-time fault for the verification flow's own
// tests): Listing 4 ties go to the earlier pair, not the later.
module zmask_hiz (
    input  logic         clk,
    input  logic         rst_n,
    input  logic         in_valid,
    output logic         in_ready,
    input  logic [2:0]   in_func,          // CompareFunc: 0 never 1 less 2 equal 3 lequal 4 greater 5 notequal 6 gequal 7 always
    input  logic         in_depth_write,
    input  logic         in_full_cover,    // HizRules::full_cover_update (0: the draw may discard)
    input  logic [7:0]   in_n_samples,
    input  logic [2:0]   in_n_layers,
    input  logic         in_dir,
    input  logic [31:0]  in_single,
    input  logic [31:0]  in_layer0, in_layer1, in_layer2, in_layer3,
    input  logic [127:0] in_sel0, in_sel1,
    input  logic [127:0] in_covered,
    input  logic [31:0]  in_lo, in_hi,
    output logic         out_valid,
    output logic [1:0]   out_decision,     // 0 ambiguous, 1 pass, 2 cull
    output logic         out_dir,
    output logic [31:0]  out_single,
    output logic [31:0]  out_layer0, out_layer1, out_layer2, out_layer3,
    output logic [127:0] out_sel0, out_sel1
);
    localparam logic [2:0] NEVER = 3'd0, LESS = 3'd1, EQUAL = 3'd2, LEQUAL = 3'd3, GREATER = 3'd4,
                           NOTEQUAL = 3'd5, GEQUAL = 3'd6, ALWAYS = 3'd7;
    localparam logic [1:0] AMBIGUOUS = 2'd0, PASS = 2'd1, CULL = 2'd2;
    typedef enum logic [1:0] {S_IDLE, S_TEST, S_UPDATE, S_MERGE} state_t;
    // Update kinds: none, the single bound only (may discard, Less/Greater
    // family), the full Less-view update with f_eff.
    typedef enum logic [1:0] {U_NONE, U_SINGLE, U_FULL} upd_t;

    state_t state;

    // Latched operation.
    logic [2:0]   f;
    logic         dw, full_cover;
    logic [7:0]   n;
    logic [2:0]   L;
    logic [127:0] cov, valid;
    logic [31:0]  lo, hi;
    // The working entry.
    logic         dir;
    logic [31:0]  single;
    logic [31:0]  layer [4];
    logic [127:0] sel0, sel1;
    // Between stages.
    logic [1:0]   decision;
    upd_t         upd;
    logic         mirrored;
    logic [2:0]   f_eff;
    logic [31:0]  lo_eff, hi_eff;
    logic [127:0] tri_mask;

    assign in_ready = state == S_IDLE;

    function automatic logic [127:0] valid_mask(input logic [7:0] count);
        logic [127:0] m;
        m = '0;
        for (int s = 0; s < 128; s++) if (s < int'(count)) m[s] = 1'b1;
        return m;
    endfunction

    function automatic logic [127:0] layer_mask(input int i, input logic [127:0] s0, input logic [127:0] s1,
                                                input logic [127:0] v);
        logic [127:0] m0, m1;
        m0 = (i & 1) != 0 ? s0 : ~s0;
        m1 = (i & 2) != 0 ? s1 : ~s1;
        return m0 & m1 & v;
    endfunction

    // hiz_core.cpp coarse_test on the interval [zmin, zmax].
    function automatic logic [1:0] coarse_test(input logic [2:0] fn, input logic [31:0] zmin, input logic [31:0] zmax,
                                               input logic [31:0] tlo, input logic [31:0] thi);
        case (fn)
            NEVER:    return CULL;
            ALWAYS:   return PASS;
            LESS:     return tlo >= zmax ? CULL : (thi < zmin ? PASS : AMBIGUOUS);
            LEQUAL:   return tlo > zmax ? CULL : (thi <= zmin ? PASS : AMBIGUOUS);
            GREATER:  return thi <= zmin ? CULL : (tlo > zmax ? PASS : AMBIGUOUS);
            GEQUAL:   return thi < zmin ? CULL : (tlo >= zmax ? PASS : AMBIGUOUS);
            EQUAL:    return (thi < zmin || tlo > zmax) ? CULL : AMBIGUOUS;
            default:  return (tlo == thi && zmin == zmax && tlo == zmin) ? CULL : AMBIGUOUS;  // NOTEQUAL
        endcase
    endfunction

    function automatic logic [2:0] mirror_func(input logic [2:0] fn);
        case (fn)
            LESS: return GREATER;
            LEQUAL: return GEQUAL;
            GREATER: return LESS;
            GEQUAL: return LEQUAL;
            default: return fn;
        endcase
    endfunction

    function automatic logic [31:0] absdiff(input logic [31:0] a, input logic [31:0] b);
        return a > b ? a - b : b - a;
    endfunction

    function automatic logic [31:0] umax(input logic [31:0] a, input logic [31:0] b);
        return a > b ? a : b;
    endfunction

    function automatic logic [31:0] umin(input logic [31:0] a, input logic [31:0] b);
        return a < b ? a : b;
    endfunction

    always_ff @(posedge clk or negedge rst_n) begin
        if (!rst_n) begin
            state <= S_IDLE;
            out_valid <= 1'b0;
        end else begin
            out_valid <= 1'b0;
            case (state)
                S_IDLE: if (in_valid) begin
                    f <= in_func;
                    dw <= in_depth_write;
                    full_cover <= in_full_cover;
                    n <= in_n_samples;
                    L <= in_n_layers;
                    valid <= valid_mask(in_n_samples);
                    cov <= in_covered & valid_mask(in_n_samples);
                    lo <= in_lo;
                    hi <= in_hi;
                    dir <= in_dir;
                    single <= in_single;
                    layer[0] <= in_layer0;
                    layer[1] <= in_layer1;
                    layer[2] <= in_layer2;
                    layer[3] <= in_layer3;
                    sel0 <= in_sel0;
                    sel1 <= in_sel1;
                    state <= S_TEST;
                end

                // Listing 1 on the entry as it came; then the direction the
                // update wants (convert_direction), and the Less view.
                S_TEST: begin : test
                    logic [127:0] pass, fail, m;
                    logic [31:0] zmin, zmax, tmin, tmax, l;
                    logic any;
                    upd_t u;
                    logic [2:0] opf;
                    logic want;
                    logic [31:0] s_n;
                    logic [31:0] lay_n [4];
                    pass = '0;
                    fail = '0;
                    for (int i = 0; i < 4; i++) begin
                        if (i < int'(L)) begin
                            m = cov & layer_mask(i, sel0, sel1, valid);
                            if (m != '0) begin
                                zmin = dir ? layer[i] : single;
                                zmax = dir ? single : layer[i];
                                case (coarse_test(f, zmin, zmax, lo, hi))
                                    PASS: pass = pass | m;
                                    CULL: fail = fail | m;
                                    default: ;
                                endcase
                            end
                        end
                    end
                    decision <= fail == cov ? CULL : (pass == cov ? PASS : AMBIGUOUS);

                    // zmask_update_rules: which update, with which function.
                    opf = f;
                    if (!dw || f == NEVER || f == EQUAL) u = U_NONE;
                    else if (full_cover) u = U_FULL;
                    else if (f == ALWAYS || f == NOTEQUAL) begin u = U_FULL; opf = NOTEQUAL; end
                    else u = U_SINGLE;
                    upd <= u;
                    // wanted_direction
                    want = (opf == LESS || opf == LEQUAL) ? 1'b0 : (opf == GREATER || opf == GEQUAL) ? 1'b1 : dir;
                    s_n = single;
                    for (int i = 0; i < 4; i++) lay_n[i] = layer[i];
                    if (u != U_NONE && want != dir) begin
                        // convert_direction: the tile interval over non-empty layers.
                        tmin = 32'hffffffff;
                        tmax = 32'h0;
                        any = 1'b0;
                        for (int i = 0; i < 4; i++) begin
                            if (i < int'(L) && layer_mask(i, sel0, sel1, valid) != '0) begin
                                zmin = dir ? layer[i] : single;
                                zmax = dir ? single : layer[i];
                                tmin = umin(tmin, zmin);
                                tmax = umax(tmax, zmax);
                                any = 1'b1;
                            end
                        end
                        if (!any) begin
                            tmin = dir ? layer[0] : single;
                            tmax = dir ? single : layer[0];
                        end
                        s_n = want ? tmax : tmin;
                        l = want ? tmin : tmax;
                        for (int i = 0; i < 4; i++) lay_n[i] = l;
                        sel0 <= '0;
                        sel1 <= '0;
                        dir <= want;
                    end
                    // The Less view: a Greater entry on mirrored keys.
                    if (u != U_NONE && want) begin
                        s_n = ~s_n;
                        for (int i = 0; i < 4; i++) if (i < int'(L)) lay_n[i] = ~lay_n[i];
                        f_eff <= mirror_func(opf);
                        lo_eff <= ~hi;
                        hi_eff <= ~lo;
                    end else begin
                        f_eff <= opf;
                        lo_eff <= lo;
                        hi_eff <= hi;
                    end
                    mirrored <= u != U_NONE && want;
                    single <= s_n;
                    for (int i = 0; i < 4; i++) layer[i] <= lay_n[i];
                    state <= S_UPDATE;
                end

                // Listing 3 on the Less view: zmin, then the triangle's layer.
                S_UPDATE: begin : update
                    logic [127:0] t, m;
                    logic [31:0] s_n;
                    t = '0;
                    s_n = single;
                    if (upd != U_NONE && cov != '0) begin
                        s_n = umin(single, lo_eff);
                        if (upd == U_FULL) begin
                            case (f_eff)
                                LESS, LEQUAL:
                                    for (int i = 0; i < 4; i++)
                                        if (i < int'(L) && hi_eff < layer[i]) t = t | (cov & layer_mask(i, sel0, sel1, valid));
                                ALWAYS: begin
                                    t = cov;
                                    if (cov == valid) s_n = lo_eff;
                                end
                                NOTEQUAL:
                                    for (int i = 0; i < 4; i++) begin
                                        m = cov & layer_mask(i, sel0, sel1, valid);
                                        if (i < int'(L) && m != '0) layer[i] <= umax(layer[i], hi_eff);
                                    end
                                default: ;
                            endcase
                        end
                    end
                    single <= s_n;
                    tri_mask <= t;
                    state <= S_MERGE;
                end

                // A layer the triangle's samples emptied takes them, else
                // Listing 4 merges the closest pair; then back from the Less view.
                S_MERGE: begin : merge
                    logic [31:0] lay_n [4];
                    logic [127:0] s0, s1, mb;
                    logic [31:0] d, best_d;
                    int free_slot, best_a, best_b;
                    logic best_tri;
                    s0 = sel0;
                    s1 = sel1;
                    for (int i = 0; i < 4; i++) lay_n[i] = layer[i];
                    if (tri_mask != '0) begin
                        free_slot = -1;
                        for (int i = 3; i >= 0; i--)
                            if (i < int'(L) && (layer_mask(i, sel0, sel1, valid) & ~tri_mask) == '0) free_slot = i;
                        if (free_slot >= 0) begin
                            lay_n[free_slot] = hi_eff;
                            if ((free_slot & 1) != 0) s0 = s0 | tri_mask; else s0 = s0 & ~tri_mask;
                            if ((free_slot & 2) != 0) s1 = s1 | tri_mask; else s1 = s1 & ~tri_mask;
                        end else begin
                            best_tri = 1'b1;
                            best_a = 0;
                            best_b = 0;
                            best_d = absdiff(hi_eff, layer[0]);
                            for (int i = 1; i < 4; i++) begin
                                d = absdiff(hi_eff, layer[i]);
`ifdef FAULT_MERGE_TIES
                                if (i < int'(L) && d < best_d) begin best_a = i; best_d = d; end
`else
                                if (i < int'(L) && d <= best_d) begin best_a = i; best_d = d; end
`endif
                            end
                            for (int a = 0; a < 4; a++)
                                for (int b = a + 1; b < 4; b++) begin
                                    d = absdiff(layer[a], layer[b]);
`ifdef FAULT_MERGE_TIES
                                    if (b < int'(L) && d < best_d) begin
`else
                                    if (b < int'(L) && d <= best_d) begin
`endif
                                        best_tri = 1'b0;
                                        best_a = a;
                                        best_b = b;
                                        best_d = d;
                                    end
                                end
                            if (best_tri) begin
                                lay_n[best_a] = umax(layer[best_a], hi_eff);
                                if ((best_a & 1) != 0) s0 = s0 | tri_mask; else s0 = s0 & ~tri_mask;
                                if ((best_a & 2) != 0) s1 = s1 | tri_mask; else s1 = s1 & ~tri_mask;
                            end else begin
                                mb = layer_mask(best_b, sel0, sel1, valid) & ~tri_mask;
                                lay_n[best_a] = umax(layer[best_a], layer[best_b]);
                                if ((best_a & 1) != 0) s0 = s0 | mb; else s0 = s0 & ~mb;
                                if ((best_a & 2) != 0) s1 = s1 | mb; else s1 = s1 & ~mb;
                                lay_n[best_b] = hi_eff;
                                if ((best_b & 1) != 0) s0 = s0 | tri_mask; else s0 = s0 & ~tri_mask;
                                if ((best_b & 2) != 0) s1 = s1 | tri_mask; else s1 = s1 & ~tri_mask;
                            end
                        end
                    end
                    if (mirrored) begin
                        out_single <= ~single;
                        for (int i = 0; i < 4; i++) lay_n[i] = i < int'(L) ? ~lay_n[i] : lay_n[i];
                    end else begin
                        out_single <= single;
                    end
                    out_layer0 <= lay_n[0];
                    out_layer1 <= lay_n[1];
                    out_layer2 <= lay_n[2];
                    out_layer3 <= lay_n[3];
                    out_sel0 <= s0;
                    out_sel1 <= s1;
                    out_dir <= dir;
                    out_decision <= decision;
                    out_valid <= 1'b1;
                    state <= S_IDLE;
                end

                default: state <= S_IDLE;
            endcase
        end
    end
endmodule
