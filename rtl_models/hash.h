// FNV-1a 64-bit hash of a byte stream (depth_buffer.hash in stats.json).
#pragma once
#include <cstddef>
#include <cstdint>
#include <string>

namespace stochz {

struct Fnv1a64 {
    uint64_t h = 0xcbf29ce484222325ull;
    void update(const void* data, size_t n) {
        const uint8_t* p = static_cast<const uint8_t*>(data);
        for (size_t i = 0; i < n; ++i) { h ^= p[i]; h *= 0x100000001b3ull; }
    }
    std::string hex() const;
};

}  // namespace stochz
