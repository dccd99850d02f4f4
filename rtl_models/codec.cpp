#include "codec.h"

#include <cstring>

#include "codec_aham.h"
#include "codec_anchor.h"
#include "codec_composite.h"
#include "codec_depth_offset.h"
#include "codec_function.h"

namespace stochz {

uint32_t StoredFunction::word_at(const SampleSite& s, const TileContext& ctx) const {
    if (kind == DepthFunctionKind::StaticPlane) return encode_depth(ctx.format, plane.eval(s.x, s.y));
    // Same evaluation as TriangleSetup::eval_depth (the expansion point is in fn).
    return encode_depth(ctx.format, fn.eval(s.x, s.y, s.t, s.u, s.v, *ctx.globals));
}

void raw_store(const uint32_t* words, uint32_t n, uint8_t* out) {
    std::memcpy(out, words, size_t(n) * 4);  // host is little-endian (x86-64, checked in CMake)
}

bool raw_load(const uint8_t* in, uint32_t lines, uint32_t* words, uint32_t n) {
    if (lines != 0 && uint64_t(lines) * kLineBytes < uint64_t(n) * 4) return false;
    std::memcpy(words, in, size_t(n) * 4);
    return true;
}

CompressResult RawCodec::compress(const TileContext& ctx, TileSamples& in, uint8_t* out) {
    raw_store(in.words, ctx.n, out);
    CompressResult r;
    r.ok = false;
    r.mode = 0;
    r.lines = ctx.raw_lines();
    return r;
}

bool RawCodec::decompress(const TileContext& ctx, const uint8_t* in, uint32_t lines, uint8_t mode,
                          TileSamples& out) {
    if (mode != 0) return false;
    return raw_load(in, lines, out.words, ctx.n);
}

std::unique_ptr<TileCodec> make_codec(const CodecOptions& opt) {
    if (opt.name == "raw") return std::make_unique<RawCodec>();
    if (opt.name == "plane") return std::make_unique<PlaneCodec>(opt.pe_max_planes);
    if (opt.name == "gpe") return std::make_unique<GpeCodec>();
    if (opt.name == "combined") {
        // Paper I's combined codec: plane encoding at <= 25% of the raw tile,
        // depth offset at <= 50% (composite modes 1 and 2; docs/CODECS_SAMPLE.md).
        if (opt.do_ref_bits != 16 && opt.do_ref_bits != 32) return nullptr;
        std::vector<CompositeMember> ms;
        CompositeMember pe = CompositeMember::by_lines(std::make_unique<PlaneCodec>(opt.pe_max_planes), 31, 25);
        pe.line_indexed_mode = 1;
        ms.push_back(std::move(pe));
        CompositeMember dm = CompositeMember::by_lines(
            std::make_unique<DepthOffsetCodec>(opt.do_ref_bits, opt.do_opportunistic), 31, 50);
        dm.line_indexed_mode = 2;
        ms.push_back(std::move(dm));
        return std::make_unique<CompositeCodec>("combined", std::move(ms));
    }
    if (opt.name == "depth_offset") {
        if (opt.do_ref_bits != 16 && opt.do_ref_bits != 32) return nullptr;  // Paper I: 16; full precision: 32
        if (opt.do_max_percent >= 100) return std::make_unique<DepthOffsetCodec>(opt.do_ref_bits, opt.do_opportunistic);
        // Paper I's depth offset configuration: only the 25% and 50% modes (6- and
        // 14-bit residuals at 8x8 samples); a one-member composite caps the lines.
        std::vector<CompositeMember> ms;
        CompositeMember dm = CompositeMember::by_lines(
            std::make_unique<DepthOffsetCodec>(opt.do_ref_bits, opt.do_opportunistic), 31, opt.do_max_percent);
        dm.line_indexed_mode = 1;
        ms.push_back(std::move(dm));
        return std::make_unique<CompositeCodec>("depth_offset", std::move(ms));
    }
    if (opt.name == "aham11") return std::make_unique<Aham11Codec>();
    if (opt.name == "anchor") return std::make_unique<AnchorCodec>();
    if (opt.name == "aham11_do") {
        if (opt.do_ref_bits != 16 && opt.do_ref_bits != 32) return nullptr;
        return make_aham11_do(opt.do_ref_bits, opt.do_opportunistic);
    }
    return nullptr;
}

}  // namespace stochz
