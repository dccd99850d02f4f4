// Depth codec interface (Papers I-III): a tile of stored words in, a whole
// number of 64-byte lines out, losslessly. Placement (pre- or post-cache) is
// the cache organisation's business, not the codec's (as in ATTILA).
#pragma once
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace stochz {

constexpr uint32_t kLineBytes = 64;

struct CompressResult {
    bool ok = false;      // false: the tile does not fit any mode; store RAW
    uint8_t mode = 0;     // tile-table mode bits
    uint32_t lines = 0;   // 64-byte lines written to `out`
};

class TileCodec {
public:
    virtual ~TileCodec() = default;
    virtual const char* name() const = 0;
    // words: n stored words in tile order; out: room for the raw size.
    virtual CompressResult compress(const uint32_t* words, uint32_t n, uint8_t* out) = 0;
    // Decodes `lines` lines of mode `mode`; false on malformed input (never crashes).
    virtual bool decompress(const uint8_t* in, uint32_t lines, uint8_t mode, uint32_t* words,
                            uint32_t n) = 0;
};

// RAW: words little-endian, the tile's full size; never compresses.
class RawCodec : public TileCodec {
public:
    const char* name() const override { return "raw"; }
    CompressResult compress(const uint32_t* words, uint32_t n, uint8_t* out) override;
    bool decompress(const uint8_t* in, uint32_t lines, uint8_t mode, uint32_t* words,
                    uint32_t n) override;
};

// Codec by config name; nullptr if not implemented.
std::unique_ptr<TileCodec> make_codec(const std::string& name);

}  // namespace stochz
