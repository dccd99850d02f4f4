// Per-draw render state that the depth pipeline obeys (thesis §3.2.4).
#pragma once
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace stochz {

enum class CullMode : uint8_t { None = 0, Back = 1, Front = 2 };

// Numbering is the one of triangles.bin (CONTRACT.md) and of D3D/GL order.
enum class CompareFunc : uint8_t {
    Never = 0, Less = 1, Equal = 2, LessEqual = 3,
    Greater = 4, NotEqual = 5, GreaterEqual = 6, Always = 7
};

struct RenderState {
    CullMode cull = CullMode::Back;
    CompareFunc compare = CompareFunc::Less;
    bool depth_write = true;

    // triangles.bin render-state word: bits 0-1 cull, bits 2-4 compare, bit 5 write.
    uint32_t flags() const {
        return uint32_t(cull) | (uint32_t(compare) << 2) | (depth_write ? 1u << 5 : 0u);
    }
    static RenderState from_flags(uint32_t f) {
        RenderState s;
        s.cull = CullMode(f & 3u);
        s.compare = CompareFunc((f >> 2) & 7u);
        s.depth_write = (f >> 5) & 1u;
        return s;
    }
};

// An alpha mask (8-bit, row-major, row 0 at the top) for alpha-tested draws.
struct AlphaMask {
    int width = 0, height = 0;
    std::vector<uint8_t> alpha;
    std::string source;  // file it came from
    uint8_t at(int x, int y) const { return alpha[size_t(y) * size_t(width) + size_t(x)]; }
};

// What the draw's fragment shader does that the depth pipeline must respect
// (thesis §3.2.4, Fig. 13). Any of depth output, side effects or may-discard
// moves the depth test after the shader (late Z) and restricts what HiZ may
// do; rtl_models/shader_core.h has the rules and the shader's functions.
// Per draw (Draw::shader), not in RenderState::flags(): triangles.bin keeps
// its contract, and the blocks look the draw up by TriangleSetup::draw.
struct ShaderState {
    // Depth output: the shader replaces the interpolated depth d by
    // clamp(d + depth_offset + depth_jitter * (2 h - 1), 0, 1), h a per-sample
    // hash in [0, 1) (shader_core.h). HiZ must assume any value in [0, 1].
    bool depth_output = false;
    double depth_offset = 0.0;  // [-1, 1]
    double depth_jitter = 0.0;  // [0, 1]
    // Side effects (UAV writes): the shader runs for every covered sample
    // before any depth-based kill.
    bool side_effects = false;
    // Discard: a sample is discarded when hash(draw, pixel, sample) < rate ...
    double discard_rate = 0.0;  // [0, 1]
    // ... or when the alpha mask at the sample's screen position is < 0.5.
    // Texel (floor((X + ox) / step) mod W, floor((Y + oy) / step) mod H), X, Y
    // the sample position and ox, oy, step in 1/256 pixel; without an explicit
    // offset, ox and oy come from a hash of the draw index (so overlapping
    // draws do not share their holes).
    std::shared_ptr<const AlphaMask> alpha;
    int64_t alpha_step = 256;  // 1/256 px per texel (pixels_per_texel * 256), >= 1
    bool alpha_offset_set = false;
    int64_t alpha_offset_x = 0, alpha_offset_y = 0;  // 1/256 px
    // Shading cost: cycles of one shader lane per shaded sample.
    uint32_t shading_cycles = 1;

    bool may_discard() const { return discard_rate > 0.0 || alpha != nullptr; }
    // Fig. 13: early depth test unless any of the three properties holds.
    bool early_z() const { return !depth_output && !side_effects && !may_discard(); }
};

// Names as used in scene JSON ("less", "back", ...). Return false if unknown.
bool parse_compare(const std::string& s, CompareFunc& out);
bool parse_cull(const std::string& s, CullMode& out);
const char* compare_name(CompareFunc c);
const char* cull_name(CullMode c);

}  // namespace stochz
