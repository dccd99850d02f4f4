// Depth offset codec (Paper I §3.2; Hasselgren & Akenine-Moller's survey):
// two references zmin, zmax over the tile's non-cleared samples, then per
// sample a selector bit m and an n-bit residual r:
//   z = zmin + r  (m = 0)      z = zmax - r  (m = 1)
// All arithmetic on order keys (depth_key), so every format works alike.
// Tile-table mode = number of 64-byte lines L (1 .. min(raw_lines-1, 15));
// n follows from the line budget. Layout and mode tables: docs/CODECS_SAMPLE.md.
#pragma once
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

// Byte-at-a-time versions of BitWriter/BitReader (bit_io.h) for the sample
// codecs: the same LSB-first layout and overrun rules, ~8x fewer steps than
// a loop per bit (a 256-sample tile is up to 8 kbit). Checked against
// bit_io.h in test_codec_sample.cpp.
class PackedBitWriter {
public:
    PackedBitWriter(uint8_t* buf, uint32_t bytes) : buf_(buf), cap_bits_(uint64_t(bytes) * 8) {
        for (uint32_t i = 0; i < bytes; ++i) buf_[i] = 0;
    }
    ~PackedBitWriter() { flush(); }
    // Appends the low `bits` bits of v (bits <= 32); false (nothing written) if it does not fit.
    bool put(uint32_t v, uint32_t bits) {
        if (pos_ + bits > cap_bits_) return false;
        acc_ |= (uint64_t(v) & ((uint64_t(1) << bits) - 1)) << fill_;
        fill_ += bits;
        pos_ += bits;
        while (fill_ >= 8) {
            buf_[byte_++] = uint8_t(acc_);
            acc_ >>= 8;
            fill_ -= 8;
        }
        return true;
    }
    // Writes the partial last byte (also done on destruction).
    void flush() {
        if (fill_) buf_[byte_] = uint8_t(acc_);
    }
    uint64_t bits_written() const { return pos_; }

private:
    uint8_t* buf_;
    uint64_t cap_bits_, pos_ = 0, acc_ = 0;
    uint32_t fill_ = 0, byte_ = 0;
};

class PackedBitReader {
public:
    PackedBitReader(const uint8_t* buf, uint32_t bytes) : buf_(buf), cap_bits_(uint64_t(bytes) * 8) {}
    // Reads `bits` bits (<= 32); past the end returns 0 and sets overrun(). Never
    // touches a byte past the ones the read needs.
    uint32_t get(uint32_t bits) {
        if (pos_ + bits > cap_bits_) {
            overrun_ = true;
            pos_ = cap_bits_;
            fill_ = 0;
            return 0;
        }
        while (fill_ < bits) {
            acc_ |= uint64_t(buf_[byte_++]) << fill_;
            fill_ += 8;
        }
        const uint32_t v = uint32_t(acc_ & ((uint64_t(1) << bits) - 1));
        acc_ >>= bits;
        fill_ -= bits;
        pos_ += bits;
        return v;
    }
    bool overrun() const { return overrun_; }
    uint64_t bits_read() const { return pos_; }

private:
    const uint8_t* buf_;
    uint64_t cap_bits_, pos_ = 0, acc_ = 0;
    uint32_t fill_ = 0, byte_ = 0;
    bool overrun_ = false;
};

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
