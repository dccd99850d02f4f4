// Tile-table header: one 32-bit word a tile (docs/BIT_LAYOUTS.md).
//   bit  0     clear: the tile holds no data; every sample reads the clear value
//   bits 1-4   codec mode (0 = RAW)
//   bits 5-9   compressed size in 64-byte lines (0 = uncompressed, full size)
//   bits 10-31 reserved (0)
#pragma once
#include <cstdint>

namespace stochz {

struct TileHeader {
    bool clear = true;
    uint8_t mode = 0;
    uint8_t lines = 0;

    uint32_t pack() const {
        return (clear ? 1u : 0u) | (uint32_t(mode & 0xf) << 1) | (uint32_t(lines & 0x1f) << 5);
    }
    static TileHeader unpack(uint32_t w) {
        TileHeader h;
        h.clear = w & 1u;
        h.mode = (w >> 1) & 0xf;
        h.lines = (w >> 5) & 0x1f;
        return h;
    }
    static bool valid_word(uint32_t w) { return (w >> 10) == 0; }
};

constexpr uint32_t kTileHeaderBytes = 4;
constexpr uint32_t kCodecModeRaw = 0;

}  // namespace stochz
