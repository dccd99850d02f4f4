// Depth formats: stored words, order keys and the compare functions,
// checked against values computed by hand.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "rtl_models/depth_format.h"

using namespace stochz;

TEST(DepthFormat, UnormRoundsToNearest) {
    EXPECT_EQ(encode_depth(DepthFormat::Unorm16, 0.0f), 0u);
    EXPECT_EQ(encode_depth(DepthFormat::Unorm16, 1.0f), 65535u);
    EXPECT_EQ(encode_depth(DepthFormat::Unorm16, 0.5f), 32768u);  // 32767.5 rounds to even
    EXPECT_EQ(encode_depth(DepthFormat::Unorm24, 1.0f), 0xffffffu);
    EXPECT_EQ(encode_depth(DepthFormat::Unorm24, 0.25f), uint32_t(std::nearbyint(0.25 * 16777215.0)));
    EXPECT_EQ(encode_depth(DepthFormat::Unorm32, 1.0f), 0xffffffffu);
}

TEST(DepthFormat, ClampsAndNeverStoresNaN) {
    for (DepthFormat f : {DepthFormat::Unorm16, DepthFormat::Unorm24, DepthFormat::Float32,
                          DepthFormat::Float32Complementary}) {
        EXPECT_EQ(encode_depth(f, -0.5f), encode_depth(f, 0.0f));
        EXPECT_EQ(encode_depth(f, 7.0f), encode_depth(f, 1.0f));
        uint32_t w = encode_depth(f, std::nanf(""));
        double d = decode_depth(f, w);
        EXPECT_FALSE(std::isnan(d));
    }
    EXPECT_EQ(encode_depth(DepthFormat::Float32, -0.0f), 0u);  // -0 stored as +0
}

TEST(DepthFormat, KeysIncreaseWithDepthInEveryFormat) {
    for (DepthFormat f : {DepthFormat::Unorm16, DepthFormat::Unorm24, DepthFormat::Unorm32, DepthFormat::Float32,
                          DepthFormat::Float32Complementary}) {
        double prev_d = -1;
        uint32_t prev_k = 0;
        for (int i = 0; i <= 1000; ++i) {
            double d = i / 1000.0;
            float v = is_complementary(f) ? float(1.0 - d) : float(d);
            uint32_t k = depth_key(f, encode_depth(f, v));
            if (prev_d >= 0) {
                EXPECT_GE(k, prev_k) << format_name(f) << " d=" << d;
            }
            prev_d = d;
            prev_k = k;
        }
        // The clear word (far) has the largest key.
        EXPECT_EQ(depth_key(f, clear_word(f)), depth_key(f, encode_depth(f, is_complementary(f) ? 0.0f : 1.0f)));
    }
}

TEST(DepthFormat, ComplementaryStoresOneMinusD) {
    float v = 0.25f;  // 1 - d with d = 0.75
    uint32_t w = encode_depth(DepthFormat::Float32Complementary, v);
    uint32_t bits;
    std::memcpy(&bits, &v, 4);
    EXPECT_EQ(w, bits);
    EXPECT_DOUBLE_EQ(decode_depth(DepthFormat::Float32Complementary, w), 0.75);
    EXPECT_EQ(clear_word(DepthFormat::Float32Complementary), 0u);
}

TEST(DepthFormat, CompareFunctionsOnKeys) {
    EXPECT_TRUE(depth_compare(CompareFunc::Less, 1, 2));
    EXPECT_FALSE(depth_compare(CompareFunc::Less, 2, 2));
    EXPECT_TRUE(depth_compare(CompareFunc::LessEqual, 2, 2));
    EXPECT_TRUE(depth_compare(CompareFunc::Greater, 3, 2));
    EXPECT_FALSE(depth_compare(CompareFunc::Greater, 2, 2));
    EXPECT_TRUE(depth_compare(CompareFunc::GreaterEqual, 2, 2));
    EXPECT_TRUE(depth_compare(CompareFunc::Equal, 5, 5));
    EXPECT_TRUE(depth_compare(CompareFunc::NotEqual, 5, 6));
    EXPECT_FALSE(depth_compare(CompareFunc::Never, 0, 9));
    EXPECT_TRUE(depth_compare(CompareFunc::Always, 9, 0));
}

TEST(DepthFormat, LsbSizes) {
    EXPECT_DOUBLE_EQ(lsb_at(DepthFormat::Unorm16, 0.5), 1.0 / 65535.0);
    EXPECT_DOUBLE_EQ(lsb_at(DepthFormat::Float32, 0.5), std::ldexp(1.0, -24));
    // Complementary keeps fine steps near the far plane.
    EXPECT_LT(lsb_at(DepthFormat::Float32Complementary, 0.999), lsb_at(DepthFormat::Float32, 0.999) / 100);
}
