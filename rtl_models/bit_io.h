// Bit-level writer and reader for every codec and coarse-buffer layout:
// LSB-first within little-endian bytes (bit k of a tile is bit k % 8 of byte
// k / 8), the order every layout in docs/CODECS*.md is drawn in. Both keep a
// 64-bit accumulator and move whole bytes. The reader never reads
// past its buffer: it reports overrun instead, so decoders can reject
// malformed input.
#pragma once
#include <cstdint>
#include <cstring>

namespace stochz {

class BitWriter {
public:
    BitWriter(uint8_t* buf, uint32_t bytes) : buf_(buf), cap_bits_(uint64_t(bytes) * 8) { std::memset(buf, 0, bytes); }
    // Appends the low `bits` bits of v (bits <= 32). Returns false (and writes
    // nothing) if it does not fit. Bytes go out as they fill; the partial
    // last byte is stored too, so the buffer is current after every put.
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
        if (fill_) buf_[byte_] = uint8_t(acc_);
        return true;
    }
    uint64_t bits_written() const { return pos_; }

private:
    uint8_t* buf_;
    uint64_t cap_bits_, pos_ = 0, acc_ = 0;
    uint32_t fill_ = 0, byte_ = 0;
};

class BitReader {
public:
    BitReader(const uint8_t* buf, uint32_t bytes) : buf_(buf), cap_bits_(uint64_t(bytes) * 8) {}
    // Reads `bits` bits (<= 32); past the end returns 0 and sets overrun().
    // Never touches a byte past the ones the read needs.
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
    // Whether every bit after the ones read is 0 (decoders reject tiles whose
    // padding an encoder could not have written). Consumes them.
    bool rest_is_zero() {
        while (pos_ < cap_bits_) {
            const uint32_t chunk = uint32_t(cap_bits_ - pos_ < 32 ? cap_bits_ - pos_ : 32);
            if (get(chunk) != 0) return false;
        }
        return true;
    }

private:
    const uint8_t* buf_;
    uint64_t cap_bits_, pos_ = 0, acc_ = 0;
    uint32_t fill_ = 0, byte_ = 0;
    bool overrun_ = false;
};

}  // namespace stochz
