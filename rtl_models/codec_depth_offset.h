// Depth offset codec (Paper I §3.2; Hasselgren & Akenine-Moller's survey):
// two references zmin, zmax over the tile's non-cleared samples, then per
// sample a selector bit m and an n-bit residual r:
//   z = zmin + r  (m = 0)      z = zmax - r  (m = 1)
// All arithmetic on order keys (depth_key), so every format works alike.
// Tile-table mode = number of 64-byte lines L (1 .. min(raw_lines-1, 15));
// n follows from the line budget. Layout and mode tables: docs/CODECS_SAMPLE.md.
#pragma once
#include "bit_io.h"
#include "codec.h"

namespace stochz {

// Width of a format's order keys: unorm16 16, unorm24 24, the rest 32 bits.
inline uint32_t key_bits(DepthFormat f) {
    return f == DepthFormat::Unorm16 ? 16u : f == DepthFormat::Unorm24 ? 24u : 32u;
}
inline uint32_t key_max(DepthFormat f) {
    return key_bits(f) == 32 ? 0xffffffffu : (1u << key_bits(f)) - 1u;
}
// Bits needed to hold v (0 for v == 0).
inline uint32_t bit_length(uint64_t v) { return v ? 64u - uint32_t(__builtin_clzll(v)) : 0u; }

class DepthOffsetCodec : public TileCodec {
public:
    // ref_bits: 16 (Paper I, refs quantised conservatively) or 32 (full key precision).
    explicit DepthOffsetCodec(uint32_t ref_bits = 16, bool opportunistic = false);

    const char* name() const override { return "depth_offset"; }
    // "do<n>" for the tile size this codec last saw (64 samples until then).
    const char* mode_name(uint8_t mode) const override;
    CompressResult compress(const TileContext& ctx, TileSamples& in, uint8_t* out) override;
    bool decompress(const TileContext& ctx, const uint8_t* in, uint32_t lines, uint8_t mode,
                    TileSamples& out) override;

    uint32_t ref_bits() const { return ref_bits_; }
    bool opportunistic() const { return opportunistic_; }

    // Residual bits n of the L-line mode for a tile of `samples` samples, or
    // -1 if the refs and selector bits alone do not fit:
    //   n = floor((512 L - 2 ref_bits) / samples) - 1
    static int residual_bits(uint32_t samples, uint32_t lines, uint32_t ref_bits);
    // Highest mode (= line count) for this tile size: min(raw_lines - 1, 15).
    static uint32_t max_mode(const TileContext& ctx);

    // Compresses with the given refs (keys; every non-cleared sample must lie
    // in [lo, hi]) into the fewest lines <= max_lines. For tests and for the
    // opportunistic path; compress() picks the refs.
    CompressResult compress_with_refs(const TileContext& ctx, const uint32_t* words, uint32_t lo, uint32_t hi,
                                      uint32_t max_lines, uint8_t* out);

    // Statistics (for reports): opportunistic compresses that used the hint,
    // and those whose hint did not bound the samples (fell back to brute force).
    uint64_t hinted_compresses() const { return hinted_; }
    uint64_t hint_violations() const { return hint_violations_; }

private:
    uint32_t ref_bits_;
    bool opportunistic_;
    mutable uint32_t last_samples_ = 64;
    mutable char name_buf_[16][8] = {};
    uint64_t hinted_ = 0, hint_violations_ = 0;
};

}  // namespace stochz
