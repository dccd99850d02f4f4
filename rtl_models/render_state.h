// Per-draw render state that the depth pipeline obeys (thesis §3.2.4).
#pragma once
#include <cstdint>
#include <string>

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

// Names as used in scene JSON ("less", "back", ...). Return false if unknown.
bool parse_compare(const std::string& s, CompareFunc& out);
bool parse_cull(const std::string& s, CullMode& out);
const char* compare_name(CompareFunc c);
const char* cull_name(CullMode c);

}  // namespace stochz
