// Bit-level writer and reader for codec layouts: LSB-first within
// little-endian bytes (bit k of a tile is bit k % 8 of byte k / 8), the
// order every layout in docs/CODECS.md is drawn in. The reader never reads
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
    // nothing) if it does not fit.
    bool put(uint32_t v, uint32_t bits) {
        if (pos_ + bits > cap_bits_) return false;
        if (bits < 32) v &= (1u << bits) - 1u;
        // A byte-sized chunk at a time: the bits left in the current byte.
        while (bits) {
            const uint32_t off = uint32_t(pos_ & 7), take = bits < 8 - off ? bits : 8 - off;
            buf_[pos_ >> 3] |= uint8_t((v & ((1u << take) - 1u)) << off);
            v >>= take;
            bits -= take;
            pos_ += take;
        }
        return true;
    }
    uint64_t bits_written() const { return pos_; }

private:
    uint8_t* buf_;
    uint64_t cap_bits_;
    uint64_t pos_ = 0;
};

class BitReader {
public:
    BitReader(const uint8_t* buf, uint32_t bytes) : buf_(buf), cap_bits_(uint64_t(bytes) * 8) {}
    // Reads `bits` bits (<= 32); past the end returns 0 and sets overrun().
    uint32_t get(uint32_t bits) {
        if (pos_ + bits > cap_bits_) {
            overrun_ = true;
            pos_ = cap_bits_;
            return 0;
        }
        uint32_t v = 0, got = 0;
        while (got < bits) {
            const uint32_t off = uint32_t(pos_ & 7), left = bits - got, take = left < 8 - off ? left : 8 - off;
            v |= uint32_t((buf_[pos_ >> 3] >> off) & ((1u << take) - 1u)) << got;
            got += take;
            pos_ += take;
        }
        return v;
    }
    bool overrun() const { return overrun_; }
    uint64_t bits_read() const { return pos_; }

private:
    const uint8_t* buf_;
    uint64_t cap_bits_;
    uint64_t pos_ = 0;
    bool overrun_ = false;
};

}  // namespace stochz
