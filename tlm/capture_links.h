// What a capture record holds for each kind of link (docs/CAPTURE.md): the
// request and response fields of triangles, tiles, feedback messages, memory
// lines and the method-call links (flush, drop, codec load/store, ...). Used
// by the capture taps (tlm/capture.h) to write and by replay (tlm/replay.h)
// to drive, answer and compare.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include <systemc>
#include <tlm>

#include "tlm/capture_format.h"
#include "tlm/codec_port.h"
#include "tlm/payloads.h"

namespace stochz::cap {

using capfmt::Bytes;
using capfmt::Op;

// Kernel time as stored: sc_time::value() (time_resolution_ps in the header).
inline uint64_t tv(const sc_core::sc_time& t) { return t.value(); }
inline sc_core::sc_time ts(uint64_t v) { return sc_core::sc_time::from_value(v); }

// What a link carries.
enum class LinkKind : uint8_t { Triangle, Tile, Feedback, Line, Control, Codec };
const char* kind_name(LinkKind k);
LinkKind kind_of_link(const std::string& name);  // from the link's name (docs/CAPTURE.md)

// ---- triangles -------------------------------------------------------------------
template <class V> void req_fields(V& v, TriangleTxn& t) {
    capfmt::fields(v, t.tri);
    v.u("id", t.id);
}

// ---- tiles (TileTxn without its setup, which a link records once per triangle) ----
// Storage a decoded tile points into.
struct TileStore {
    TriangleSetup setup;
    TileCoverage cov;
    std::vector<uint32_t> shaded;
};
template <class V> void req_fields(V& v, TileTxn& t, TileStore* st, int spt) {
    v.u("tile_index", t.tile_index);
    v.u("triangle_id", t.triangle_id);
    v.u("decision", t.decision);
    v.s("samples_passed", t.samples_passed);
    uint64_t zd = tv(t.ztest_done);
    v.time("ztest_done", zd);
    TileCoverage& cov = V::reading ? st->cov : const_cast<TileCoverage&>(*t.cov);
    capfmt::fields(v, cov, spt);
    bool shaded = t.shaded_words != nullptr;
    v.flag("has_shaded_words", shaded);
    if (V::reading) {
        t.ztest_done = ts(zd);
        t.cov = &st->cov;
        st->shaded.resize(size_t(spt));
        t.shaded_words = shaded ? st->shaded.data() : nullptr;
    }
    if (shaded) v.words("shaded_words", const_cast<uint32_t*>(t.shaded_words), size_t(spt));
}
// What the callee wrote back into the tile (the depth unit's passing samples and done time).
template <class V> void resp_fields(V& v, TileTxn& t) {
    v.s("samples_passed", t.samples_passed);
    uint64_t zd = tv(t.ztest_done);
    v.time("ztest_done", zd);
    if (V::reading) t.ztest_done = ts(zd);
    v.u("decision", t.decision);
}

// ---- feedback --------------------------------------------------------------------
template <class V> void req_fields(V& v, FeedbackTxn& f) {
    v.u("tile_index", f.msg.tile_index);
    v.u("zmin_key", f.msg.zmin_key);
    v.u("zmax_key", f.msg.zmax_key);
    v.u("triangle_id", f.msg.triangle_id);
}

// ---- memory lines (tlm_generic_payload) -------------------------------------------
// Request: command, address, length, streaming width, byte enables (never
// used: flag), the data of a write. Response: status and the data of a read
// (transport), or the returned length and the data of a read (debug).
struct LineReq {
    uint64_t command = 0, address = 0, length = 0, streaming_width = 0;
    bool byte_enables = false;
    Bytes data;
};
template <class V> void req_fields(V& v, LineReq& r) {
    v.u("command", r.command);
    v.u("address", r.address);
    v.u("length", r.length);
    v.u("streaming_width", r.streaming_width);
    v.flag("byte_enables", r.byte_enables);
    if (r.command == tlm::TLM_WRITE_COMMAND) {
        if (V::reading) {
            if (r.length > (1u << 20)) throw capfmt::DecodeError("line length out of range");
            r.data.resize(size_t(r.length));
        }
        v.bytes("data", r.data.data(), r.data.size());
    }
}
struct LineResp {
    int64_t status = 0;      // transport: tlm_response_status
    uint64_t returned = 0;   // debug: bytes transport_dbg returned
    Bytes data;              // read data
};
template <class V> void resp_fields(V& v, LineResp& r, const LineReq& q, bool debug) {
    if (debug) v.u("returned", r.returned);
    else v.s("response_status", r.status);
    if (q.command == tlm::TLM_READ_COMMAND) {
        if (V::reading) r.data.resize(size_t(q.length));
        v.bytes("data", r.data.data(), r.data.size());
    }
}
LineReq line_req_of(const tlm::tlm_generic_payload& gp);
LineResp line_resp_of(const tlm::tlm_generic_payload& gp, bool debug, unsigned returned);

// ---- method-call links -------------------------------------------------------------
// One struct for every call, the fields each op uses (docs/CAPTURE.md lists them).
struct CallArgs {
    uint64_t at = 0;           // Flush, WriteTiming, Evict, Load, Store: a time
    uint64_t address = 0;      // WriteTiming, Drop, Evict
    uint64_t line_bytes = 0;   // Evict
    uint64_t tile = 0;         // Load, Store, BeginTile, MergeFunction
    TileHeader header;         // Load: the header; Store: the old header
    bool has_fns = false;      // Load, Store: the depth unit keeps functions
    std::vector<uint32_t> words;  // Store: the tile's words
    TileFunctions fns;            // Store: its functions
    bool has_hint = false;     // Store: opportunistic depth offset hint
    RefHint hint;
    bool has_function = false; // MergeFunction: the triangle's function (else depth output)
    StoredFunction function;
    std::vector<uint8_t> written;  // MergeFunction: per sample
};
struct CallResult {
    uint64_t time = 0;         // Flush, Finish: end; Load: ready; Store: done
    std::vector<uint32_t> words;  // Load: decoded words; Store: the words after
    TileFunctions fns;            // Load, Store: functions after
    bool refs_valid = false;   // Load
    uint32_t ref_lo = 0, ref_hi = 0;
    TileHeader now;            // Store: the new header
};
template <class V> void req_fields(V& v, CallArgs& a, Op op, uint32_t n) {
    switch (op) {
        case Op::Flush: v.time("at", a.at); break;
        case Op::WriteTiming: v.u("address", a.address); v.time("at", a.at); break;
        case Op::Drop: v.u("address", a.address); break;
        case Op::Evict: v.u("address", a.address); v.u("line_bytes", a.line_bytes); v.time("at", a.at); break;
        case Op::Load:
            v.u("tile", a.tile);
            capfmt::fields(v, a.header, "header");
            v.time("at", a.at);
            v.flag("has_functions", a.has_fns);
            break;
        case Op::Store:
            v.u("tile", a.tile);
            capfmt::fields(v, a.header, "old_header");
            v.time("at", a.at);
            if (V::reading) a.words.resize(n);
            v.words("words", a.words.data(), n);
            v.flag("has_functions", a.has_fns);
            if (a.has_fns) capfmt::fields(v, a.fns, n, "functions");
            v.flag("has_hint", a.has_hint);
            if (a.has_hint) {
                v.flag("hint.prev_valid", a.hint.prev_valid);
                v.u("hint.prev_lo", a.hint.prev_lo);
                v.u("hint.prev_hi", a.hint.prev_hi);
                v.flag("hint.tri_valid", a.hint.tri_valid);
                v.u("hint.tri_lo", a.hint.tri_lo);
                v.u("hint.tri_hi", a.hint.tri_hi);
                v.flag("hint.tri_covers_tile", a.hint.tri_covers_tile);
            }
            break;
        case Op::BeginTile: v.u("tile", a.tile); break;
        case Op::MergeFunction:
            v.u("tile", a.tile);
            v.flag("has_function", a.has_function);
            if (a.has_function) capfmt::fields(v, a.function, "function");
            if (V::reading) a.written.resize(n);
            v.bytes("written", a.written.data(), n);
            break;
        default: break;  // Finish, EndTile: no arguments
    }
}
template <class V> void resp_fields(V& v, CallResult& r, Op op, const CallArgs& a, uint32_t n) {
    switch (op) {
        case Op::Flush:
        case Op::Finish: v.time("end", r.time); break;
        case Op::Load:
            if (V::reading) r.words.resize(n);
            v.words("words", r.words.data(), n);
            if (a.has_fns) capfmt::fields(v, r.fns, n, "functions");
            v.flag("refs_valid", r.refs_valid);
            v.u("ref_lo", r.ref_lo);
            v.u("ref_hi", r.ref_hi);
            v.time("ready", r.time);
            break;
        case Op::Store:
            v.time("done", r.time);
            capfmt::fields(v, r.now, "new_header");
            if (V::reading) r.words.resize(n);
            v.words("words", r.words.data(), n);
            if (a.has_fns) capfmt::fields(v, r.fns, n, "functions");
            break;
        default: break;
    }
}

// Encode / decode / list helpers over the descriptions above.
template <class F> Bytes encode(F&& f) {
    Bytes b;
    capfmt::Put p{capfmt::Enc{b}};
    f(p);
    return b;
}
template <class F> void decode(const Bytes& b, F&& f) {
    capfmt::Get g{capfmt::Dec{b.data(), b.data() + b.size()}};
    f(g);
    if (!g.d.done()) throw capfmt::DecodeError("bytes left over at the end of a field list");
}
template <class F> capfmt::Fields list(F&& f) {
    capfmt::Fields out;
    capfmt::List l{out, ""};
    f(l);
    return out;
}

// The frame's constants every block of a replay needs (the binary context of
// every file): depth-function globals and per-draw shader states; the
// memory's initial image (fast clear) in the files of links into `memory`.
struct Context {
    DepthGlobals globals;
    std::vector<ShaderState> shaders;
    struct Range { uint64_t address; Bytes bytes; };
    std::vector<Range> memory;
};
Bytes encode_context(const Context& c);
Context decode_context(const Bytes& b);

}  // namespace stochz::cap
