#include "codec_function.h"

#include <cmath>
#include <cstdio>
#include <cstring>

#include "bit_io.h"
#include "sample_pattern.h"

namespace stochz {

uint32_t index_bits(uint32_t v) {
    uint32_t b = 0;
    while (b < 32 && (uint64_t(1) << b) < v) ++b;
    return b;
}

namespace {

constexpr uint32_t kLineBits = kLineBytes * 8;


// xr * 256 as an unsigned field: exact when xr is on the 1/256 grid in
// [0, (2^23 - 1) / 256] (the rasterizer's reference point lies in [0, W],
// W <= 16384, so xr * 256 <= 2^22).
bool ref_point_field(float r, uint32_t& v) {
    const double d = double(r) * kSubpixelScale;
    if (!(d >= 0.0 && d <= double((1u << kRefPointBits) - 1)) || d != std::floor(d)) return false;
    v = uint32_t(d);
    return true;
}
float ref_point_value(uint32_t v) { return float(v) * (1.0f / kSubpixelScale); }  // exact: v < 2^24

// Descriptor origin / 8: the rasterizer re-bases on 8x8-pixel block corners.
bool origin_field(float o, uint32_t& v) {
    const double d = double(o) / 8.0;
    if (!(d >= 0.0 && d <= double((1u << kOriginBits) - 1)) || d != std::floor(d)) return false;
    v = uint32_t(d);
    return true;
}

// Local expansion points: t0 a multiple of 1/32 in [0, 31/32]; u0, v0 of 1/8 in [-1, 1].
bool t0_field(float t, uint32_t& v) {
    const double d = double(t) * 32.0;
    if (!(d >= 0.0 && d <= double((1u << kExpansionTBits) - 1)) || d != std::floor(d)) return false;
    v = uint32_t(d);
    return true;
}
bool lens0_field(float u, uint32_t& v) {
    const double d = double(u) * 8.0 + 8.0;
    if (!(d >= 0.0 && d <= 16.0) || d != std::floor(d)) return false;
    v = uint32_t(d);
    return true;
}
bool kind_moves(DepthFunctionKind k) {
    return k == DepthFunctionKind::Translation || k == DepthFunctionKind::VertexMotion ||
           k == DepthFunctionKind::MotionDefocus;
}
bool kind_lens(DepthFunctionKind k) {
    return k == DepthFunctionKind::Defocus8 || k == DepthFunctionKind::Defocus6 || k == DepthFunctionKind::MotionDefocus;
}
bool local_frame(const TileContext& ctx) { return ctx.globals && ctx.globals->origin == DescriptorOrigin::Local; }

bool valid_kind(uint32_t k) { return k < uint32_t(kDepthFunctionKinds); }

// Coefficient words of a non-static kind (static planes store A, B, C + xr, yr).
uint32_t kind_coefficients(DepthFunctionKind k) {
    return k == DepthFunctionKind::StaticPlane ? 3 : uint32_t(depth_function_coefficients(k));
}

void put_plane(BitWriter& w, const DepthPlane& p, uint32_t xr, uint32_t yr) {
    w.put(float_bits(p.A), kCoefBits);
    w.put(float_bits(p.B), kCoefBits);
    w.put(float_bits(p.C), kCoefBits);
    w.put(xr, kRefPointBits);
    w.put(yr, kRefPointBits);
}
void get_plane(BitReader& r, StoredFunction& f) {
    f = StoredFunction{};
    f.kind = DepthFunctionKind::StaticPlane;
    f.plane.A = bits_float(r.get(kCoefBits));
    f.plane.B = bits_float(r.get(kCoefBits));
    f.plane.C = bits_float(r.get(kCoefBits));
    f.plane.xr = ref_point_value(r.get(kRefPointBits));
    f.plane.yr = ref_point_value(r.get(kRefPointBits));
}

// The index part of both layouts: n codes of `ib` bits in tile order;
// code (2^ib - 1) is "cleared" when the layout keeps one for it.
void put_index(BitWriter& w, const TileFunctions& tf, uint32_t n, uint32_t ib) {
    const uint32_t clear_code = (1u << ib) - 1;
    for (uint32_t i = 0; i < n; ++i) w.put(tf.index[i] == kClearIndex ? clear_code : tf.index[i], ib);
}

// Deletes the functions no sample uses and renumbers the index (keeping
// order). False if a sample has no function (kNoFunction, out of range) or is
// marked cleared without holding the clear word: the tile then cannot be
// encoded losslessly and nothing is changed.
bool delete_unused(const TileContext& ctx, const uint32_t* words, TileFunctions& tf, bool& any_clear) {
    const uint32_t nf = uint32_t(tf.fns.size());
    bool used[256] = {};
    any_clear = false;
    for (uint32_t i = 0; i < ctx.n; ++i) {
        const uint8_t k = tf.index[i];
        if (k == kClearIndex) {
            if (words[i] != ctx.clear_word) return false;
            any_clear = true;
        } else if (k == kNoFunction || k >= nf) {
            return false;
        } else {
            used[k] = true;
        }
    }
    uint8_t remap[256];
    uint32_t kept = 0;
    for (uint32_t j = 0; j < nf && j < 256; ++j)
        if (used[j]) {
            remap[j] = uint8_t(kept);
            if (kept != j) tf.fns[kept] = tf.fns[j];
            ++kept;
        }
    tf.fns.resize(kept);
    if (kept != nf)
        for (uint32_t i = 0; i < ctx.n; ++i)
            if (tf.index[i] != kClearIndex) tf.index[i] = remap[tf.index[i]];
    return true;
}

CompressResult fail_raw(const TileContext& ctx, const TileSamples& in, uint8_t* out) {
    raw_store(in.words, ctx.n, out);
    CompressResult r;
    r.lines = ctx.raw_lines();
    return r;
}

// Rebuilds every word from the decoded functions and codes (codes already
// range-checked). `fns` may be out.fns->fns itself.
void rebuild_words(const TileContext& ctx, const std::vector<StoredFunction>& fns, const uint8_t* codes,
                   TileSamples& out) {
    for (uint32_t i = 0; i < ctx.n; ++i)
        out.words[i] = codes[i] == kClearIndex ? ctx.clear_word : fns[codes[i]].word_at(ctx.sites[i], ctx);
}

bool context_ok(const TileContext& ctx) { return ctx.n >= 1 && ctx.n <= kMaxCodecTileSamples; }

}  // namespace

// ---------------------------------------------------------------------------
// Plane encoding
// ---------------------------------------------------------------------------

uint32_t pe_capacity(uint32_t n, uint32_t lines, uint32_t max_planes) {
    const uint64_t budget = uint64_t(lines) * kLineBits;
    uint32_t best = 0;
    const uint32_t cap = max_planes < kMaxTileFunctions ? max_planes : kMaxTileFunctions;
    for (uint32_t p = 1; p <= cap; ++p)
        if (uint64_t(p) * kPlaneBits + uint64_t(n) * index_bits(p + 1) <= budget) best = p;
    return best;
}

uint32_t pe_max_lines(uint32_t raw_lines) { return raw_lines == 0 ? 0 : (raw_lines - 1 < 15 ? raw_lines - 1 : 15); }

PlaneCodec::PlaneCodec(uint32_t max_planes) : max_planes_(max_planes) {
    for (int m = 1; m < 16; ++m) names_[m] = "pe" + std::to_string(m);
}

void PlaneCodec::name_modes(uint32_t n) {
    if (n == named_n_) return;
    named_n_ = n;
    for (uint32_t m = 1; m < 16; ++m)
        names_[m] = "pe" + std::to_string(m) + "x" + std::to_string(pe_capacity(n, m, max_planes_));
}

const char* PlaneCodec::mode_name(uint8_t mode) const {
    if (mode == 0) return "raw";
    return mode < 16 ? names_[mode].c_str() : "invalid";
}

// Layout of mode L (L lines), P = pe_capacity(n, L): P plane slots of 142
// bits (unused ones zero), then n codes of index_bits(P + 1) bits; the
// all-ones code is "cleared". The plane count is not stored: the compressor
// deletes unused planes, so it is one more than the largest code in use.
CompressResult PlaneCodec::compress(const TileContext& ctx, TileSamples& in, uint8_t* out) {
    if (!context_ok(ctx) || !in.fns) return fail_raw(ctx, in, out);
    name_modes(ctx.n);
    TileFunctions& tf = *in.fns;
    bool any_clear;
    if (!delete_unused(ctx, in.words, tf, any_clear)) return fail_raw(ctx, in, out);
    const uint32_t f = uint32_t(tf.fns.size());
    uint32_t xr[kMaxTileFunctions], yr[kMaxTileFunctions];
    if (f > kMaxTileFunctions || f > max_planes_) return fail_raw(ctx, in, out);
    for (uint32_t j = 0; j < f; ++j) {
        const StoredFunction& s = tf.fns[j];
        if (s.kind != DepthFunctionKind::StaticPlane || !ref_point_field(s.plane.xr, xr[j]) ||
            !ref_point_field(s.plane.yr, yr[j]))
            return fail_raw(ctx, in, out);
    }
    const uint32_t last = pe_max_lines(ctx.raw_lines());
    for (uint32_t lines = 1; lines <= last; ++lines) {
        const uint32_t p = pe_capacity(ctx.n, lines, max_planes_);
        if (p < f) continue;
        BitWriter w(out, lines * kLineBytes);
        for (uint32_t j = 0; j < f; ++j) put_plane(w, tf.fns[j].plane, xr[j], yr[j]);
        for (uint32_t j = f; j < p; ++j)  // padding slots: zero
            for (uint32_t b = 0; b < kPlaneBits; b += 32) w.put(0, kPlaneBits - b < 32 ? kPlaneBits - b : 32);
        put_index(w, tf, ctx.n, index_bits(p + 1));
        return CompressResult{true, uint8_t(lines), lines};
    }
    return fail_raw(ctx, in, out);
}

bool PlaneCodec::decompress(const TileContext& ctx, const uint8_t* in, uint32_t lines, uint8_t mode,
                            TileSamples& out) {
    if (!context_ok(ctx) || !ctx.sites || !out.words) return false;
    name_modes(ctx.n);
    if (mode == 0 || mode > pe_max_lines(ctx.raw_lines()) || lines != mode) return false;
    const uint32_t p = pe_capacity(ctx.n, lines, max_planes_);
    const uint32_t ib = index_bits(p + 1), clear_code = (1u << ib) - 1;
    if (uint64_t(p) * kPlaneBits + uint64_t(ctx.n) * ib > uint64_t(lines) * kLineBits) return false;
    BitReader r(in, lines * kLineBytes);
    std::vector<StoredFunction> local;
    std::vector<StoredFunction>& fns = out.fns ? out.fns->fns : local;
    fns.resize(p);
    for (uint32_t j = 0; j < p; ++j) get_plane(r, fns[j]);
    uint8_t local_codes[kMaxCodecTileSamples];
    uint8_t* codes = out.fns ? out.fns->index : local_codes;
    uint32_t f = 0;
    for (uint32_t i = 0; i < ctx.n; ++i) {
        const uint32_t c = r.get(ib);
        if (c == clear_code) {
            codes[i] = kClearIndex;
        } else {
            if (c >= p) return false;  // a code no slot has
            codes[i] = uint8_t(c);
            if (c + 1 > f) f = c + 1;
        }
    }
    if (r.overrun()) return false;
    fns.resize(f);  // slots past the last code in use are padding
    rebuild_words(ctx, fns, codes, out);
    return true;
}

// ---------------------------------------------------------------------------
// Generalized plane encoding
// ---------------------------------------------------------------------------

uint32_t gpe_function_bits(DepthFunctionKind k, bool origin, bool local) {
    if (k == DepthFunctionKind::StaticPlane) return kKindBits + kPlaneBits;
    if (local)
        return kKindBits + 2 * kOriginBits + (kind_moves(k) ? kExpansionTBits : 0) +
               (kind_lens(k) ? 2 * kExpansionLensBits : 0) + kind_coefficients(k) * kCoefBits;
    return kKindBits + 1 + (origin ? 2 * kOriginBits : 0) + kind_coefficients(k) * kCoefBits;
}

bool gpe_valid_lines(uint32_t lines, uint32_t raw_lines) {
    return (lines == 1 || lines == 2 || lines == 3 || lines == 4 || lines == 8) && lines < raw_lines;
}

uint32_t gpe_capacity(uint32_t n, uint32_t lines, DepthFunctionKind k, bool clear, bool origin, bool local) {
    const uint64_t budget = uint64_t(lines) * kLineBits;
    uint32_t best = 0;
    for (uint32_t f = 1; f <= kMaxTileFunctions; ++f)
        if (kGpeHeaderBits + uint64_t(f) * gpe_function_bits(k, origin, local) +
                uint64_t(n) * index_bits(f + (clear ? 1 : 0)) <=
            budget)
            best = f;
    return best;
}

const char* GpeCodec::mode_name(uint8_t mode) const {
    static const char* names[16] = {"raw",  "gpe1", "gpe2", "gpe3", "gpe4",  "gpe5",  "gpe6",  "gpe7",
                                    "gpe8", "gpe9", "gpe10", "gpe11", "gpe12", "gpe13", "gpe14", "gpe15"};
    return mode < 16 ? names[mode] : "invalid";
}

// Layout: F (5 bits), c (1 bit), F functions (kind, then non-static:
// [origin flag, origin] or, in a frame of local descriptors, the expansion
// point (origin, [t0], [u0, v0]); then the coefficients), then n codes of
// index_bits(F + c) bits; with c = 1 the all-ones code is "cleared".
CompressResult GpeCodec::compress(const TileContext& ctx, TileSamples& in, uint8_t* out) {
    if (!context_ok(ctx) || !in.fns) return fail_raw(ctx, in, out);
    TileFunctions& tf = *in.fns;
    bool any_clear;
    if (!delete_unused(ctx, in.words, tf, any_clear)) return fail_raw(ctx, in, out);
    const uint32_t f = uint32_t(tf.fns.size());
    const uint32_t c = any_clear ? 1 : 0;
    if (f > kMaxTileFunctions || f + c > kMaxTileFunctions + 1 || f + c == 0) return fail_raw(ctx, in, out);
    const bool local = local_frame(ctx);
    struct Fields { uint32_t a, b, t, u, v; bool origin; } fld[kMaxTileFunctions];
    uint64_t bits = kGpeHeaderBits;
    for (uint32_t j = 0; j < f; ++j) {
        const StoredFunction& s = tf.fns[j];
        if (!valid_kind(uint32_t(s.kind))) return fail_raw(ctx, in, out);
        if (s.kind == DepthFunctionKind::StaticPlane) {
            if (!ref_point_field(s.plane.xr, fld[j].a) || !ref_point_field(s.plane.yr, fld[j].b))
                return fail_raw(ctx, in, out);
            fld[j].origin = false;
        } else {
            if (s.fn.kind != s.kind) return fail_raw(ctx, in, out);  // word_at evaluates fn.kind
            const DepthExpansion& e = s.fn.at;
            fld[j].a = fld[j].b = fld[j].t = fld[j].u = fld[j].v = 0;
            // Only what the layout can say: the local form's fields (and motion
            // vectors exactly for motion+defocus), or an origin alone.
            if (local) {
                if (s.fn.motion_vectors != (s.kind == DepthFunctionKind::MotionDefocus) ||
                    !origin_field(e.x, fld[j].a) || !origin_field(e.y, fld[j].b) ||
                    (kind_moves(s.kind) ? !t0_field(e.t, fld[j].t) : e.t != 0.0f) ||
                    (kind_lens(s.kind) ? !lens0_field(e.u, fld[j].u) || !lens0_field(e.v, fld[j].v)
                                       : e.u != 0.0f || e.v != 0.0f))
                    return fail_raw(ctx, in, out);
                fld[j].origin = true;
            } else {
                if (s.fn.motion_vectors || e.t != 0.0f || e.u != 0.0f || e.v != 0.0f) return fail_raw(ctx, in, out);
                fld[j].origin = e.x != 0.0f || e.y != 0.0f;
                if (fld[j].origin && (!origin_field(e.x, fld[j].a) || !origin_field(e.y, fld[j].b)))
                    return fail_raw(ctx, in, out);
            }
        }
        bits += gpe_function_bits(s.kind, fld[j].origin, local);
    }
    const uint32_t ib = index_bits(f + c);
    bits += uint64_t(ctx.n) * ib;
    for (uint32_t lines = 1; lines <= 8; ++lines) {
        if (!gpe_valid_lines(lines, ctx.raw_lines()) || uint64_t(lines) * kLineBits < bits) continue;
        BitWriter w(out, lines * kLineBytes);
        w.put(f, kGpeCountBits);
        w.put(c, 1);
        for (uint32_t j = 0; j < f; ++j) {
            const StoredFunction& s = tf.fns[j];
            w.put(uint32_t(s.kind), kKindBits);
            if (s.kind == DepthFunctionKind::StaticPlane) {
                put_plane(w, s.plane, fld[j].a, fld[j].b);
                continue;
            }
            if (local) {
                w.put(fld[j].a, kOriginBits);
                w.put(fld[j].b, kOriginBits);
                if (kind_moves(s.kind)) w.put(fld[j].t, kExpansionTBits);
                if (kind_lens(s.kind)) {
                    w.put(fld[j].u, kExpansionLensBits);
                    w.put(fld[j].v, kExpansionLensBits);
                }
            } else {
                w.put(fld[j].origin ? 1 : 0, 1);
                if (fld[j].origin) {
                    w.put(fld[j].a, kOriginBits);
                    w.put(fld[j].b, kOriginBits);
                }
            }
            for (uint32_t q = 0; q < kind_coefficients(s.kind); ++q) w.put(float_bits(s.fn.k[q]), kCoefBits);
        }
        put_index(w, tf, ctx.n, ib);
        return CompressResult{true, uint8_t(lines), lines};
    }
    return fail_raw(ctx, in, out);
}

bool GpeCodec::decompress(const TileContext& ctx, const uint8_t* in, uint32_t lines, uint8_t mode,
                          TileSamples& out) {
    if (!context_ok(ctx) || !ctx.sites || !out.words) return false;
    if (lines != mode || !gpe_valid_lines(lines, ctx.raw_lines())) return false;
    BitReader r(in, lines * kLineBytes);
    const uint32_t f = r.get(kGpeCountBits), c = r.get(1);
    if (f + c == 0) return false;  // no function and nothing cleared: no code can mean anything
    std::vector<StoredFunction> local;
    std::vector<StoredFunction>& fns = out.fns ? out.fns->fns : local;
    fns.resize(f);
    for (uint32_t j = 0; j < f; ++j) {
        const uint32_t kind = r.get(kKindBits);
        if (!valid_kind(kind) || r.overrun()) return false;
        StoredFunction& s = fns[j];
        if (DepthFunctionKind(kind) == DepthFunctionKind::StaticPlane) {
            get_plane(r, s);
            continue;
        }
        if (!ctx.globals) return false;  // descriptors need the frame's globals
        s = StoredFunction{};
        s.kind = s.fn.kind = DepthFunctionKind(kind);
        DepthExpansion& e = s.fn.at;
        if (local_frame(ctx)) {
            e.x = float(r.get(kOriginBits) * 8);
            e.y = float(r.get(kOriginBits) * 8);
            if (kind_moves(s.kind)) e.t = float(r.get(kExpansionTBits)) * (1.0f / 32.0f);
            if (kind_lens(s.kind)) {
                const uint32_t u = r.get(kExpansionLensBits), v = r.get(kExpansionLensBits);
                if (u > 16 || v > 16) return false;  // outside [-1, 1]
                e.u = float(int(u) - 8) * 0.125f;
                e.v = float(int(v) - 8) * 0.125f;
            }
            s.fn.motion_vectors = s.kind == DepthFunctionKind::MotionDefocus;
        } else if (r.get(1)) {
            e.x = float(r.get(kOriginBits) * 8);
            e.y = float(r.get(kOriginBits) * 8);
        }
        for (uint32_t q = 0; q < kind_coefficients(s.kind); ++q) s.fn.k[q] = bits_float(r.get(kCoefBits));
        if (r.overrun()) return false;
    }
    const uint32_t ib = index_bits(f + c), clear_code = (1u << ib) - 1;
    uint8_t local_codes[kMaxCodecTileSamples];
    uint8_t* codes = out.fns ? out.fns->index : local_codes;
    for (uint32_t i = 0; i < ctx.n; ++i) {
        const uint32_t code = r.get(ib);
        if (c && code == clear_code) {
            codes[i] = kClearIndex;
        } else {
            if (code >= f) return false;
            codes[i] = uint8_t(code);
        }
    }
    if (r.overrun()) return false;
    rebuild_words(ctx, fns, codes, out);
    return true;
}

}  // namespace stochz
