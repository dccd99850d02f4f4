#include "shader_core.h"

#include <algorithm>

namespace stochz {

HizRules hiz_rules(const ShaderState& s) {
    HizRules r;
    r.early_z = s.early_z();
    r.cull_allowed = !s.side_effects && !s.depth_output;
    r.pass_allowed = !s.depth_output;
    r.triangle_bounds = !s.depth_output;
    r.full_cover_update = !s.may_discard();
    return r;
}

CoarseDecision legal_decision(const HizRules& r, CoarseDecision d) {
    if (d == CoarseDecision::Cull && !r.cull_allowed) return CoarseDecision::Ambiguous;
    if (d == CoarseDecision::Pass && !r.pass_allowed) return CoarseDecision::Ambiguous;
    return d;
}

CoarseEntry depth_output_range(DepthFormat f) {
    // A complementary format stores 1 - d, so take both ends' keys.
    const uint32_t a = depth_key(f, encode_depth(f, 0.0f)), b = depth_key(f, encode_depth(f, 1.0f));
    return {std::min(a, b), std::max(a, b)};
}

HizTileView hiz_view(const HizRules& r, DepthFormat f, uint32_t tri_zmin, uint32_t tri_zmax, bool full) {
    HizTileView v{tri_zmin, tri_zmax, full && r.full_cover_update};
    if (!r.triangle_bounds) {
        const CoarseEntry o = depth_output_range(f);
        v.zmin_key = o.zmin_key;
        v.zmax_key = o.zmax_key;
    }
    return v;
}

void zmask_update_rules(const HizRules& r, CompareFunc f, bool depth_write, ZMaskEntry& e,
                        const ZMaskSamples& covered, uint32_t lo, uint32_t hi) {
    if (r.full_cover_update) {
        zmask_update(f, depth_write, e, covered, lo, hi);
        return;
    }
    if (!depth_write) return;
    switch (f) {
        case CompareFunc::Never:
        case CompareFunc::Equal: return;
        case CompareFunc::Less:
        case CompareFunc::LessEqual:
        case CompareFunc::Greater:
        case CompareFunc::GreaterEqual: {
            // A written sample only moves towards the compare's direction, a
            // discarded one keeps its value: every layer bound stays valid and
            // only the single (far-side) bound moves.
            convert_direction(e, wanted_direction(f, e.dir));
            if ((covered & e.valid()).none()) return;
            if (e.dir == ZDirection::Less) e.single = std::min(e.single, lo);
            else e.single = std::max(e.single, hi);
            return;
        }
        case CompareFunc::Always:
        case CompareFunc::NotEqual:
            zmask_update(CompareFunc::NotEqual, true, e, covered, lo, hi);
            return;
    }
}

namespace {

constexpr uint32_t kSaltDiscard = 0x64697363u;  // "disc"
constexpr uint32_t kSaltDepth = 0x64657074u;    // "dept"
constexpr uint32_t kSaltAlphaX = 0x616c7078u;   // "alpx"
constexpr uint32_t kSaltAlphaY = 0x616c7079u;   // "alpy"

uint64_t shader_mix64(uint64_t z) {  // splitmix64 finaliser
    z += 0x9e3779b97f4a7c15ull;
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
}

int64_t floor_div(int64_t a, int64_t b) {  // b > 0
    int64_t q = a / b;
    return (a % b != 0 && a < 0) ? q - 1 : q;
}
int64_t pos_mod(int64_t a, int64_t m) {
    int64_t r = a % m;
    return r < 0 ? r + m : r;
}

}  // namespace

uint32_t shader_hash24(uint32_t draw, int px, int py, int sample, uint32_t salt) {
    uint64_t h = shader_mix64((uint64_t(draw) << 32) ^ salt);
    h = shader_mix64(h ^ (uint64_t(uint32_t(py)) << 40) ^ (uint64_t(uint32_t(px)) << 16) ^ uint64_t(uint16_t(sample)));
    return uint32_t(h >> 40);
}

void alpha_texel(const ShaderState& s, uint32_t draw, int64_t X, int64_t Y, int& tx, int& ty) {
    const AlphaMask& m = *s.alpha;
    const int64_t step = s.alpha_step;
    int64_t ox = s.alpha_offset_x, oy = s.alpha_offset_y;
    if (!s.alpha_offset_set) {
        ox = int64_t(shader_hash24(draw, 0, 0, 0, kSaltAlphaX)) % (int64_t(m.width) * step);
        oy = int64_t(shader_hash24(draw, 0, 0, 0, kSaltAlphaY)) % (int64_t(m.height) * step);
    }
    tx = int(pos_mod(floor_div(X + ox, step), m.width));
    ty = int(pos_mod(floor_div(Y + oy, step), m.height));
}

bool shader_discards(const ShaderState& s, uint32_t draw, int px, int py, int sample, const SamplePattern& pat) {
    if (s.discard_rate > 0.0) {
        const uint32_t rate24 = uint32_t(std::llround(s.discard_rate * double(1u << 24)));
        if (shader_hash24(draw, px, py, sample, kSaltDiscard) < rate24) return true;
    }
    if (s.alpha) {
        int tx, ty;
        alpha_texel(s, draw, int64_t(px) * kSubpixelScale + pat.sub_x(sample),
                    int64_t(py) * kSubpixelScale + pat.sub_y(sample), tx, ty);
        if (s.alpha->at(tx, ty) < 128) return true;  // alpha < 0.5 (alpha / 255 < 0.5 <=> alpha <= 127)
    }
    return false;
}

uint32_t shader_depth_output(const ShaderState& s, DepthFormat f, uint32_t w, uint32_t draw, int px, int py,
                             int sample) {
    const double h = double(shader_hash24(draw, px, py, sample, kSaltDepth)) / double(1u << 24);
    double d = decode_depth(f, w) + s.depth_offset + s.depth_jitter * (2.0 * h - 1.0);
    d = std::clamp(d, 0.0, 1.0);
    return encode_depth(f, float(is_complementary(f) ? 1.0 - d : d));
}

ShadeResult shade_tile(const ShaderState& s, const TriangleSetup& setup, const TileCoverage& cov,
                       const SamplePattern& pat, const TileGeometry& geo, DepthFormat f, TileCoverage& out,
                       uint32_t* words) {
    ShadeResult r;
    const int n = geo.samples_per_tile(), spp = geo.n();
    out.tile_x = cov.tile_x;
    out.tile_y = cov.tile_y;
    out.group = cov.group;
    out.tested = cov.tested;
    out.covered = 0;
    out.mask.clear(n);
    uint32_t lo = UINT32_MAX, hi = 0;
    const int tx0 = cov.tile_x * geo.tile_w, ty0 = cov.tile_y * geo.tile_h;
    const bool discard = s.may_discard();
    for (int wi = 0; wi < (n + 63) / 64; ++wi) {
        uint64_t bits = cov.mask.w[wi];
        while (bits) {
            const int idx = wi * 64 + __builtin_ctzll(bits);
            bits &= bits - 1;
            const int pix = idx / spp, i = geo.member(cov.group, idx % spp);
            const int px = tx0 + pix % geo.tile_w, py = ty0 + pix / geo.tile_w;
            ++r.shaded;
            if (discard && shader_discards(s, setup.draw, px, py, i, pat)) {
                ++r.discarded;
                continue;
            }
            out.mask.set(idx);
            ++out.covered;
            uint32_t w = triangle_sample_word(setup, pat, f, px, py, i);
            if (s.depth_output) {
                w = shader_depth_output(s, f, w, setup.draw, px, py, i);
                words[idx] = w;
            }
            const uint32_t k = depth_key(f, w);
            lo = std::min(lo, k);
            hi = std::max(hi, k);
        }
    }
    out.full = cov.full && r.discarded == 0;
    out.zmin_key = out.covered ? lo : 0;
    out.zmax_key = out.covered ? hi : 0;
    return r;
}

}  // namespace stochz
