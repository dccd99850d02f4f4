// Depth buffer formats and the mapping from depth d = z/w to stored words.
//
// Every stored sample is one 32-bit word (unorm16 and unorm24 use the low
// bits; D24 tiles cost 32 bits a sample, as Paper I notes for D24S8).
// Comparisons run on an order key that increases with d in every format, so
// the depth test and HiZ are format-agnostic:
//   unorm16/24/32, float32: key = stored word (non-negative floats order like
//                           their bit patterns; -0 is stored as +0)
//   float32_complementary:  stored word = bits of (1 - d), key = ~stored
// See docs/BIT_LAYOUTS.md.
#pragma once
#include <cstdint>
#include <cstring>
#include <string>

#include "render_state.h"

namespace stochz {

enum class DepthFormat : uint8_t { Unorm16, Unorm24, Unorm32, Float32, Float32Complementary };

// IEEE bits of a float and back (float formats store these; codecs and the
// coarse buffer keep fp32 values as raw bits).
inline uint32_t float_bits(float f) {
    uint32_t u;
    std::memcpy(&u, &f, 4);
    return u;
}
inline float bits_float(uint32_t u) {
    float f;
    std::memcpy(&f, &u, 4);
    return f;
}

const char* format_name(DepthFormat f);
bool parse_format(const std::string& s, DepthFormat& out);
inline bool is_complementary(DepthFormat f) { return f == DepthFormat::Float32Complementary; }

// Stored word of the value v the depth function produced. For complementary
// formats v is already 1 - d (the depth function is set up on 1 - d so the
// precision near the far plane is kept). Clamps to [0, 1]; NaN stores as the
// far value (never reaches the buffer as NaN).
uint32_t encode_depth(DepthFormat f, float v);

// Depth d in [0, 1] that a stored word represents (for images and error checks).
double decode_depth(DepthFormat f, uint32_t stored);

// Stored word of the clear depth d = 1.0 (far), i.e. 0 for complementary.
uint32_t clear_word(DepthFormat f);

// Order key: increases with d.
inline uint32_t depth_key(DepthFormat f, uint32_t stored) {
    return is_complementary(f) ? ~stored : stored;
}
inline uint32_t key_to_stored(DepthFormat f, uint32_t key) {
    return is_complementary(f) ? ~key : key;
}

// Size of one LSB of the format at depth d (for error reports).
double lsb_at(DepthFormat f, double d);

// The API compare function applied to order keys: pass(new, old).
inline bool depth_compare(CompareFunc c, uint32_t key_new, uint32_t key_old) {
    switch (c) {
        case CompareFunc::Never: return false;
        case CompareFunc::Less: return key_new < key_old;
        case CompareFunc::Equal: return key_new == key_old;
        case CompareFunc::LessEqual: return key_new <= key_old;
        case CompareFunc::Greater: return key_new > key_old;
        case CompareFunc::NotEqual: return key_new != key_old;
        case CompareFunc::GreaterEqual: return key_new >= key_old;
        case CompareFunc::Always: return true;
    }
    return false;
}

}  // namespace stochz
