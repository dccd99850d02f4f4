// Tile-table header: one 32-bit word a tile (docs/BIT_LAYOUTS.md).
//   bit  0     clear: the tile holds no data; every sample reads the clear value
//   bits 1-4   codec mode (0 = RAW)
//   bits 5-12  compressed size in 64-byte lines (0 = uncompressed, full size);
//              8 bits because a tile may be up to 4096 samples = 256 lines
//   bits 13-31 reserved (0)
// A codec's own per-tile data (depth-offset references, plane counts, the
// AHAM11 header) travels inside its compressed lines (docs/CODECS.md), so the
// header only says how to find and decode them.
#pragma once
#include <cstdint>

namespace stochz {

struct TileHeader {
    bool clear = true;
    uint8_t mode = 0;
    uint8_t lines = 0;

    uint32_t pack() const {
        return (clear ? 1u : 0u) | (uint32_t(mode & 0xf) << 1) | (uint32_t(lines) << 5);
    }
    static TileHeader unpack(uint32_t w) {
        TileHeader h;
        h.clear = w & 1u;
        h.mode = (w >> 1) & 0xf;
        h.lines = uint8_t((w >> 5) & 0xff);
        return h;
    }
    static bool valid_word(uint32_t w) { return (w >> 13) == 0; }
    bool operator==(const TileHeader& o) const { return clear == o.clear && mode == o.mode && lines == o.lines; }
    bool operator!=(const TileHeader& o) const { return !(*this == o); }
};

constexpr uint32_t kTileHeaderBytes = 4;
constexpr uint32_t kCodecModeRaw = 0;

}  // namespace stochz
