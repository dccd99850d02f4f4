// Where each stream lives in the memory model (docs/ARCHITECTURE.md):
//   depth tiles  [depth_base, +tile_count * tile_bytes)   tile i at depth_base + i * tile_bytes
//   HiZ coarse   [hiz_base, +tile_count * 8)              entry i: zmin key, zmax key (u32 LE)
//   tile table   [tile_table_base, +tile_count * 4)       header i (rtl_models/tile_table.h)
// Each region starts on a 4 kB boundary. The bus counts bytes per stream by region.
#pragma once
#include <array>
#include <cstdint>
#include <string>

#include "rtl_models/raster_core.h"

namespace stochz {

enum class Stream : uint8_t { Depth = 0, Hiz = 1, TileTable = 2 };
constexpr int kStreams = 3;
inline const char* stream_name(Stream s) {
    return s == Stream::Depth ? "depth" : s == Stream::Hiz ? "hiz" : "tile_table";
}

// Bytes moved per stream, [stream][0 = read, 1 = write]: counted by the built-in bus
// and by a pipeline's memory port alike.
using StreamBytes = std::array<std::array<uint64_t, 2>, kStreams>;

// The memory.bytes.* keys of stats.json (CONTRACT.md), from either counter.
template <class Json>
void report_stream_bytes(Json& st, const StreamBytes& b) {
    uint64_t total = 0;
    for (int s = 0; s < kStreams; ++s) {
        st[std::string("memory.bytes.") + stream_name(Stream(s)) + "_read"] = b[size_t(s)][0];
        st[std::string("memory.bytes.") + stream_name(Stream(s)) + "_write"] = b[size_t(s)][1];
        total += b[size_t(s)][0] + b[size_t(s)][1];
    }
    st["memory.bytes.total"] = total;
}

constexpr uint32_t kHizEntryBytes = 8;

struct MemoryMap {
    uint64_t tile_count = 0, tile_bytes = 0;
    uint64_t depth_base = 0, hiz_base = 0, tile_table_base = 0, end = 0;

    static uint64_t align(uint64_t v) { return (v + 4095) & ~uint64_t(4095); }
    uint64_t hiz_bytes = kHizEntryBytes;  // coarse-buffer bytes a tile (8 for FORWARD, more for ZMASK)

    explicit MemoryMap(const TileGeometry& g = TileGeometry{}, uint64_t hiz_bytes_per_tile = kHizEntryBytes) {
        tile_count = uint64_t(g.tile_count());
        tile_bytes = uint64_t(g.tile_bytes());
        hiz_bytes = hiz_bytes_per_tile;
        depth_base = 0;
        hiz_base = align(depth_base + tile_count * tile_bytes);
        tile_table_base = align(hiz_base + tile_count * hiz_bytes);
        end = align(tile_table_base + tile_count * 4);
    }
    uint64_t tile_addr(uint64_t tile) const { return depth_base + tile * tile_bytes; }
    uint64_t hiz_addr(uint64_t tile) const { return hiz_base + tile * hiz_bytes; }
    uint64_t header_addr(uint64_t tile) const { return tile_table_base + tile * 4; }
    Stream stream_of(uint64_t addr) const {
        if (addr >= tile_table_base) return Stream::TileTable;
        if (addr >= hiz_base) return Stream::Hiz;
        return Stream::Depth;
    }
};

}  // namespace stochz
