#include "depth_format.h"

#include <cmath>
#include <cstring>

namespace stochz {

static const char* kNames[5] = {"unorm16", "unorm24", "unorm32", "float32", "float32_complementary"};

const char* format_name(DepthFormat f) { return kNames[int(f)]; }

bool parse_format(const std::string& s, DepthFormat& out) {
    for (int i = 0; i < 5; ++i)
        if (s == kNames[i]) { out = DepthFormat(i); return true; }
    return false;
}

static int unorm_bits(DepthFormat f) {
    switch (f) {
        case DepthFormat::Unorm16: return 16;
        case DepthFormat::Unorm24: return 24;
        case DepthFormat::Unorm32: return 32;
        default: return 0;
    }
}

uint32_t encode_depth(DepthFormat f, float v) {
    if (!(v >= 0.0f)) v = std::isnan(v) ? (is_complementary(f) ? 0.0f : 1.0f) : 0.0f;
    if (v > 1.0f) v = 1.0f;
    int bits = unorm_bits(f);
    if (bits) {
        // round(d * (2^n - 1)): exact in double (24-bit mantissa times < 2^32).
        double scale = double((uint64_t(1) << bits) - 1);
        return uint32_t(std::nearbyint(double(v) * scale));
    }
    v += 0.0f;  // -0 -> +0 so bit order equals value order
    return float_bits(v);
}

double decode_depth(DepthFormat f, uint32_t stored) {
    int bits = unorm_bits(f);
    if (bits) return double(stored) / double((uint64_t(1) << bits) - 1);
    const float v = bits_float(stored);
    return is_complementary(f) ? 1.0 - double(v) : double(v);
}

uint32_t clear_word(DepthFormat f) { return encode_depth(f, is_complementary(f) ? 0.0f : 1.0f); }

double lsb_at(DepthFormat f, double d) {
    int bits = unorm_bits(f);
    if (bits) return 1.0 / double((uint64_t(1) << bits) - 1);
    double v = is_complementary(f) ? 1.0 - d : d;
    float fv = float(v);
    if (fv <= 0.0f) return double(std::nextafter(0.0f, 1.0f));
    return double(std::nextafter(fv, 2.0f)) - double(fv);
}

}  // namespace stochz
