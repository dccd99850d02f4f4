#include "codec.h"

#include <cstring>

namespace stochz {

CompressResult RawCodec::compress(const uint32_t* words, uint32_t n, uint8_t* out) {
    std::memcpy(out, words, size_t(n) * 4);  // host is little-endian (x86-64, checked in CMake)
    CompressResult r;
    r.ok = false;
    r.mode = 0;
    r.lines = (n * 4 + kLineBytes - 1) / kLineBytes;
    return r;
}

bool RawCodec::decompress(const uint8_t* in, uint32_t lines, uint8_t mode, uint32_t* words,
                          uint32_t n) {
    if (mode != 0 || (lines != 0 && uint64_t(lines) * kLineBytes < uint64_t(n) * 4)) return false;
    std::memcpy(words, in, size_t(n) * 4);
    return true;
}

std::unique_ptr<TileCodec> make_codec(const std::string& name) {
    if (name == "raw") return std::make_unique<RawCodec>();
    return nullptr;
}

}  // namespace stochz
