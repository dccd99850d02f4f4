// Function codecs (plane encoding, Paper I §3.1; GPE, Paper III) against a
// plain brute-force depth test: tiles are built by rasterizing random static,
// moving and defocused triangles with a per-sample LESS test that records each
// sample's last writer; the codec must rebuild every word bit for bit, and the
// index must name the function that wrote the sample. Mode capacities are
// checked against counts worked out by hand from docs/CODECS_FUNCTION.md.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <map>
#include <random>
#include <vector>

#include "rtl_models/codec.h"
#include "rtl_models/codec_function.h"
#include "rtl_models/depth_function.h"
#include "rtl_models/raster_core.h"
#include "rtl_models/scene.h"
#include "rtl_models/tile_sites.h"

using namespace stochz;

namespace {

struct Shape {
    int tile_w, tile_h, tile_n, spp;
};
const Shape kShapes[] = {{8, 8, 1, 1}, {8, 8, 1, 4}, {4, 4, 4, 4}, {4, 4, 4, 16}, {8, 8, 4, 16}, {16, 16, 1, 4}};
const DepthFormat kFormats[] = {DepthFormat::Unorm24, DepthFormat::Unorm16, DepthFormat::Float32,
                                DepthFormat::Float32Complementary};

bool same_bits(float a, float b) { return std::memcmp(&a, &b, 4) == 0; }

// Same function (the fields word_at reads), compared bit for bit.
bool same_function(const StoredFunction& a, const StoredFunction& b) {
    if (a.kind != b.kind) return false;
    if (a.kind == DepthFunctionKind::StaticPlane)
        return same_bits(a.plane.A, b.plane.A) && same_bits(a.plane.B, b.plane.B) && same_bits(a.plane.C, b.plane.C) &&
               a.plane.xr == b.plane.xr && a.plane.yr == b.plane.yr;
    if (a.fn.kind != b.fn.kind || a.fn.at != b.fn.at || a.fn.motion_vectors != b.fn.motion_vectors) return false;
    for (int i = 0; i < depth_function_coefficients(a.kind); ++i)
        if (!same_bits(a.fn.k[i], b.fn.k[i])) return false;
    return true;
}

// A frame, its projection and lens, and one tile in it.
struct Rig {
    static constexpr int W = 64, H = 48;
    glm::dmat4 proj = make_perspective_d3d(0.9, double(W) / H, 0.5, 80.0);
    double R = 0.08, F = 6.0;
    Shape shape;
    DepthFormat fmt;
    bool defocus6 = false;
    DescriptorOrigin origin = DescriptorOrigin::Screen;
    SamplePattern pat;
    TileGeometry geo;
    DepthGlobals g;
    int tx = 1, ty = 1, group = 0;
    std::vector<SampleSite> sites;
    TileContext ctx;

    Rig(Shape s, DepthFormat f, uint64_t seed) : shape(s), fmt(f), pat(s.spp, seed) {
        geo.width = W;
        geo.height = H;
        geo.tile_w = s.tile_w;
        geo.tile_h = s.tile_h;
        geo.spp = s.spp;
        geo.tile_samples = s.tile_n;
        geo.init_groups(pat);
        const double c0 = -proj[0][0] * R, c1 = proj[0][0] * R / F;
        g = make_depth_globals(proj, c0, c1, proj[1][1] / proj[0][0], W, H, fmt);
        if (s.tile_w == 16) tx = ty = 1;
        set_tile(1, 1, 0);
    }
    void set_tile(int x, int y, int gr) {
        tx = x;
        ty = y;
        group = gr;
        sites.resize(geo.samples_per_tile());
        tile_sample_sites(pat, geo, tx, ty, group, sites.data());
        ctx.format = fmt;
        ctx.clear_word = clear_word(fmt);
        ctx.n = uint32_t(geo.samples_per_tile());
        ctx.tile_w = uint32_t(geo.tile_w);
        ctx.tile_h = uint32_t(geo.tile_h);
        ctx.tile_n = uint32_t(geo.n());
        ctx.sites = sites.data();
        g.origin = origin;
        ctx.globals = &g;
    }
    double c0() const { return -proj[0][0] * R; }
    double c1() const { return proj[0][0] * R / F; }

    // A clip-space vertex at screen (sx, sy) and clip w.
    glm::vec4 clip(double sx, double sy, double w) const {
        double z = -proj[2][2] * w + proj[3][2];
        return glm::vec4(float((2.0 * sx / W - 1.0) * w), float((1.0 - 2.0 * sy / H) * w), float(z), float(w));
    }
};

enum class Motion { Static, Translation, PerVertex, Defocus, MotionDefocus };

// A triangle around the rig's tile (overlapping it, usually partly).
ClipTriangle random_triangle(std::mt19937& rng, const Rig& r, Motion m) {
    std::uniform_real_distribution<double> U(0, 1);
    const double x0 = r.tx * r.geo.tile_w - 6, y0 = r.ty * r.geo.tile_h - 6;
    const double span_x = r.geo.tile_w + 12, span_y = r.geo.tile_h + 12;
    ClipTriangle t;
    RenderState rs;
    rs.cull = CullMode::None;
    rs.compare = CompareFunc::Less;
    t.flags = rs.flags();
    const double dx = (U(rng) - 0.5) * 8, dy = (U(rng) - 0.5) * 8, dw = (U(rng) - 0.5) * 1.0;
    for (int k = 0; k < 3; ++k) {
        double sx = x0 + U(rng) * span_x, sy = y0 + U(rng) * span_y, w = 2.0 + U(rng) * 6.0;
        t.open[k] = r.clip(sx, sy, w);
        t.close[k] = t.open[k];
        if (m == Motion::Translation) {
            t.close[k] = r.clip(sx + dx, sy + dy, w + dw);
        } else if (m == Motion::PerVertex || m == Motion::MotionDefocus) {
            t.close[k] = r.clip(sx + (U(rng) - 0.5) * 8, sy + (U(rng) - 0.5) * 8, w + (U(rng) - 0.5));
        }
        if (m == Motion::Defocus || m == Motion::MotionDefocus) {
            t.coc_open[k] = float(r.c0() + r.c1() * t.open[k].w);
            t.coc_close[k] = float(r.c0() + r.c1() * t.close[k].w);
        }
    }
    if (m == Motion::Translation) {  // equal fp32 motion vectors (z follows w)
        glm::vec4 d = t.close[0] - t.open[0];
        for (int k = 1; k < 3; ++k) {
            t.close[k] = t.open[k] + d;
            t.close[k].z = t.close[k].w * float(-r.proj[2][2]) + float(r.proj[3][2]);
        }
    }
    return t;
}

// The brute-force tile: words and the last writer of every sample.
struct BruteTile {
    std::vector<uint32_t> words;
    TileFunctions fns;
    int written = 0;
};

// Rasterizes the triangles into the rig's tile with a plain per-sample LESS
// test. Every triangle gets a StoredFunction (with grid8 and local: one per
// 8x8 block it writes, re-based or expanded there with the rtl_models
// functions the rasterizer uses), appended in draw order even if all its
// samples are overwritten later (the codec deletes those).
BruteTile brute_force(Rig& r, const std::vector<ClipTriangle>& tris) {
    BruteTile bt;
    const int n = r.geo.samples_per_tile(), slots = r.geo.n();
    bt.words.assign(n, r.ctx.clear_word);
    std::memset(bt.fns.index, kClearIndex, sizeof bt.fns.index);
    for (const ClipTriangle& tri : tris) {
        TriangleSetup s;
        if (setup_triangle(tri, r.geo, r.fmt, s, &r.g, r.defocus6) != SetupResult::Ok) continue;
        TileCoverage cov;
        if (!rasterize_tile(s, r.pat, r.geo, r.fmt, r.tx, r.ty, cov, r.group)) continue;
        std::map<std::pair<int, int>, uint8_t> ids;  // (block x, block y) -> function id
        for (int i = 0; i < n; ++i) {
            if (!cov.mask.test(i)) continue;
            const int pix = i / slots, slot = i % slots;
            const int px = r.tx * r.geo.tile_w + pix % r.geo.tile_w, py = r.ty * r.geo.tile_h + pix / r.geo.tile_w;
            const int si = r.geo.member(r.group, slot);
            const uint32_t w = triangle_sample_word(s, r.pat, r.fmt, px, py, si);
            if (!(depth_key(r.fmt, w) < depth_key(r.fmt, bt.words[i]))) continue;
            bt.words[i] = w;
            ++bt.written;
            const bool grid8 = r.g.origin == DescriptorOrigin::Grid8, local = r.g.origin == DescriptorOrigin::Local;
            const bool rebase = s.stochastic && ((grid8 && s.fn.kind != DepthFunctionKind::MotionDefocus) || local);
            std::pair<int, int> key = rebase ? std::make_pair(px & ~7, py & ~7) : std::make_pair(0, 0);
            auto it = ids.find(key);
            if (it == ids.end()) {
                StoredFunction f;
                if (!s.stochastic) {
                    f.kind = DepthFunctionKind::StaticPlane;
                    f.plane = s.plane;
                } else {
                    f.kind = s.fn.kind;
                    if (local) {
                        const DepthExpansion e = local_expansion(s.fn.kind, s.hom, r.g, make_depth_windows(s.hom, r.g),
                                                                 key.first, key.second);
                        f.fn = make_local_depth_function(s.fn.kind, s.hom, r.g, e);
                    } else {
                        f.fn = rebase ? s.fn.rebased(key.first, key.second) : s.fn;
                    }
                }
                it = ids.emplace(key, uint8_t(bt.fns.fns.size())).first;
                bt.fns.fns.push_back(f);
            }
            bt.fns.index[i] = it->second;
        }
    }
    return bt;
}

// Bits of a GPE tile as docs/CODECS_FUNCTION.md draws it (restated here, not
// taken from the codec): 6 header bits, per function its kind and
// coefficients, n index codes.
uint32_t doc_gpe_bits(const TileFunctions& tf, uint32_t n, bool any_clear, bool local = false) {
    uint32_t bits = 6, used = 0;
    for (const StoredFunction& f : tf.fns) {
        ++used;
        if (f.kind == DepthFunctionKind::StaticPlane) {
            bits += 3 + 96 + 46;
        } else if (local) {  // kind, origin, t0 (moving kinds), u0 v0 (lens kinds), coefficients
            const bool moves = f.kind == DepthFunctionKind::Translation || f.kind == DepthFunctionKind::VertexMotion ||
                               f.kind == DepthFunctionKind::MotionDefocus;
            const bool lens = f.kind == DepthFunctionKind::Defocus8 || f.kind == DepthFunctionKind::Defocus6 ||
                              f.kind == DepthFunctionKind::MotionDefocus;
            bits += 3 + 22 + (moves ? 5 : 0) + (lens ? 10 : 0) + 32 * depth_function_coefficients(f.kind);
        } else {
            bits += 3 + 1 + 32 * depth_function_coefficients(f.kind);
            if (f.fn.at.x != 0 || f.fn.at.y != 0) bits += 22;
        }
    }
    uint32_t codes = used + (any_clear ? 1 : 0), ib = 0;
    while ((1u << ib) < codes) ++ib;
    return bits + n * ib;
}

struct RoundTripStats {
    int tiles = 0, compressed = 0, samples_written = 0, functions = 0, lines = 0;
    int kinds[kDepthFunctionKinds] = {};
};

// Compresses the brute-force tile, and if it fits, checks the decoded words
// against the brute-force words and the decoded index against the writers.
void round_trip(TileCodec& codec, Rig& r, const BruteTile& bt, RoundTripStats& st, int expect_lines = -1) {
    const uint32_t n = r.ctx.n;
    std::vector<uint32_t> words = bt.words;
    TileFunctions fns = bt.fns;
    TileSamples in;
    in.words = words.data();
    in.fns = &fns;
    std::vector<uint8_t> buf(r.ctx.raw_lines() * kLineBytes + 64, 0xcd);
    CompressResult cr = codec.compress(r.ctx, in, buf.data());
    ++st.tiles;
    // The words themselves are never touched by compress.
    ASSERT_EQ(0, std::memcmp(words.data(), bt.words.data(), n * 4));
    if (expect_lines >= 0) {
        if (expect_lines == 0) {
            ASSERT_FALSE(cr.ok);
        } else {
            ASSERT_TRUE(cr.ok);
            ASSERT_EQ(cr.lines, uint32_t(expect_lines));
        }
    }
    if (!cr.ok) {
        // Failure stores the tile RAW.
        EXPECT_EQ(cr.mode, 0);
        EXPECT_EQ(cr.lines, r.ctx.raw_lines());
        EXPECT_EQ(0, std::memcmp(buf.data(), bt.words.data(), n * 4));
        return;
    }
    ++st.compressed;
    st.lines += int(cr.lines);
    for (uint32_t i = 0; i < n; ++i) st.samples_written += bt.fns.index[i] != kClearIndex;
    st.functions += int(fns.fns.size());
    for (const StoredFunction& f : fns.fns) ++st.kinds[int(f.kind)];
    ASSERT_GE(cr.lines, 1u);
    ASSERT_LT(cr.lines, r.ctx.raw_lines());
    ASSERT_EQ(cr.mode, cr.lines);
    std::vector<uint32_t> dec(n, 0x12345678);
    TileFunctions dfns;
    dfns.fns.resize(7);  // stale contents must be replaced
    TileSamples out;
    out.words = dec.data();
    out.fns = &dfns;
    ASSERT_TRUE(codec.decompress(r.ctx, buf.data(), cr.lines, cr.mode, out));
    int distinct_writers = 0;
    {
        std::vector<bool> seen(bt.fns.fns.size());
        for (uint32_t i = 0; i < n; ++i)
            if (bt.fns.index[i] != kClearIndex && !seen[bt.fns.index[i]]) {
                seen[bt.fns.index[i]] = true;
                ++distinct_writers;
            }
    }
    EXPECT_EQ(int(dfns.fns.size()), distinct_writers);  // unused functions deleted
    for (uint32_t i = 0; i < n; ++i) {
        ASSERT_EQ(dec[i], bt.words[i]) << "sample " << i << " of " << n;
        if (bt.fns.index[i] == kClearIndex) {
            ASSERT_EQ(dfns.index[i], kClearIndex);
        } else {
            ASSERT_LT(dfns.index[i], dfns.fns.size());
            ASSERT_TRUE(same_function(dfns.fns[dfns.index[i]], bt.fns.fns[bt.fns.index[i]])) << "sample " << i;
        }
        // The compressor's in-place deletion agrees with the decoded tile.
        ASSERT_EQ(fns.index[i], dfns.index[i]);
    }
    // Decoding without out.fns gives the same words.
    std::vector<uint32_t> dec2(n);
    TileSamples out2;
    out2.words = dec2.data();
    ASSERT_TRUE(codec.decompress(r.ctx, buf.data(), cr.lines, cr.mode, out2));
    ASSERT_EQ(dec2, bt.words);
}

std::vector<ClipTriangle> random_scene(std::mt19937& rng, const Rig& r, int count, bool static_only) {
    std::vector<ClipTriangle> tris;
    for (int k = 0; k < count; ++k) {
        Motion m = Motion::Static;
        if (!static_only) m = Motion(rng() % 5);
        tris.push_back(random_triangle(rng, r, m));
    }
    return tris;
}

}  // namespace

// --- Round trips on rasterized tiles ----------------------------------------

TEST(PlaneCodec, RoundTripOnRasterizedStaticTiles) {
    uint64_t seed = 1;
    for (const Shape& sh : kShapes)
        for (DepthFormat fmt : kFormats) {
            Rig r(sh, fmt, seed++);
            PlaneCodec codec(4);
            std::mt19937 rng(uint32_t(seed * 977));
            RoundTripStats st;
            for (int it = 0; it < 60; ++it) {
                r.set_tile(1 + it % 2, 1, int(rng() % r.geo.groups()));
                BruteTile bt = brute_force(r, random_scene(rng, r, 1 + it % 6, true));
                round_trip(codec, r, bt, st);
                if (HasFatalFailure()) return;
            }
            // Tiles of one or two planes must compress in every shape.
            EXPECT_GT(st.compressed, 0) << sh.tile_w << "x" << sh.tile_h << "x" << sh.tile_n << " " << format_name(fmt);
            std::printf("[pe] %2dx%2dx%d spp %2d %-22s: %2d/%d compressed, %.1f lines, %d planes, %d samples\n",
                        sh.tile_w, sh.tile_h, sh.tile_n, sh.spp, format_name(fmt), st.compressed, st.tiles,
                        st.compressed ? double(st.lines) / st.compressed : 0.0, st.functions, st.samples_written);
        }
}

TEST(GpeCodec, RoundTripOnRasterizedMovingAndDefocusedTiles) {
    uint64_t seed = 100;
    for (const Shape& sh : kShapes)
        for (DepthFormat fmt : kFormats)
            for (int variant = 0; variant < 5; ++variant) {  // screen; grid8; defocus6; local; local + defocus6
                Rig r(sh, fmt, seed++);
                r.origin = variant == 1 ? DescriptorOrigin::Grid8 : variant >= 3 ? DescriptorOrigin::Local : DescriptorOrigin::Screen;
                r.defocus6 = variant == 2 || variant == 4;
                GpeCodec codec;
                std::mt19937 rng(uint32_t(seed * 131));
                RoundTripStats st;
                for (int it = 0; it < 30; ++it) {
                    r.set_tile(1 + it % 2, 1, int(rng() % r.geo.groups()));
                    BruteTile bt = brute_force(r, random_scene(rng, r, 1 + it % 5, false));
                    // The fewest lines the documented layout needs, among 1, 2, 3, 4, 8 below RAW.
                    TileFunctions used = bt.fns;
                    bool any_clear = false;
                    {
                        std::vector<int> count(used.fns.size());
                        for (uint32_t i = 0; i < r.ctx.n; ++i) {
                            if (used.index[i] == kClearIndex) any_clear = true;
                            else ++count[used.index[i]];
                        }
                        std::vector<StoredFunction> kept;
                        for (size_t j = 0; j < used.fns.size(); ++j)
                            if (count[j]) kept.push_back(used.fns[j]);
                        used.fns = kept;
                    }
                    const uint32_t bits = doc_gpe_bits(used, r.ctx.n, any_clear, r.origin == DescriptorOrigin::Local);
                    int expect = 0;
                    if (used.fns.size() <= 31)
                        for (int l : {1, 2, 3, 4, 8})
                            if (uint32_t(l) < r.ctx.raw_lines() && uint32_t(l) * 512 >= bits) {
                                expect = l;
                                break;
                            }
                    round_trip(codec, r, bt, st, expect);
                    if (HasFatalFailure()) return;
                }
                EXPECT_GT(st.compressed, 0) << sh.tile_w << "x" << sh.tile_h << "x" << sh.tile_n << " "
                                            << format_name(fmt) << " variant " << variant;
                // Non-vacuous: moving/defocused functions were in the compressed tiles.
                EXPECT_GT(st.functions - st.kinds[0], 0) << sh.tile_w << "x" << sh.tile_h << "x" << sh.tile_n;
                std::printf("[gpe] %2dx%2dx%d spp %2d %-22s v%d: %2d/%d compressed, %.1f lines, %d fns "
                            "(static %d tr %d vm %d d8 %d d6 %d md %d), %d samples\n",
                            sh.tile_w, sh.tile_h, sh.tile_n, sh.spp, format_name(fmt), variant, st.compressed, st.tiles,
                            st.compressed ? double(st.lines) / st.compressed : 0.0, st.functions, st.kinds[0],
                            st.kinds[1], st.kinds[2], st.kinds[3], st.kinds[4], st.kinds[5], st.samples_written);
            }
}

// GPE holds static planes too (Paper III: the static case falls back to plane encoding).
TEST(GpeCodec, RoundTripOnStaticTiles) {
    Rig r({16, 16, 1, 4}, DepthFormat::Unorm24, 7);
    GpeCodec codec;
    std::mt19937 rng(5);
    RoundTripStats st;
    for (int it = 0; it < 40; ++it) {
        BruteTile bt = brute_force(r, random_scene(rng, r, 1 + it % 8, true));
        round_trip(codec, r, bt, st);
        if (HasFatalFailure()) return;
    }
    EXPECT_GT(st.compressed, 20);
}

// --- Adversarial tiles --------------------------------------------------------

namespace {
StoredFunction static_plane(float A, float B, float C, float xr, float yr) {
    StoredFunction f;
    f.kind = DepthFunctionKind::StaticPlane;
    f.plane.A = A;
    f.plane.B = B;
    f.plane.C = C;
    f.plane.xr = xr;
    f.plane.yr = yr;
    return f;
}
// A hand-made tile: words are whatever each function gives (brute force = word_at).
BruteTile hand_tile(const Rig& r, const std::vector<StoredFunction>& fns, const std::vector<uint8_t>& index) {
    BruteTile bt;
    bt.fns.fns = fns;
    bt.words.resize(r.ctx.n);
    for (uint32_t i = 0; i < r.ctx.n; ++i) {
        bt.fns.index[i] = index[i];
        bt.words[i] = index[i] == kClearIndex ? r.ctx.clear_word : fns[index[i]].word_at(r.sites[i], r.ctx);
    }
    return bt;
}
}  // namespace

TEST(FunctionCodecs, AllClearedAndOneSampleWritten) {
    for (const Shape& sh : kShapes) {
        Rig r(sh, DepthFormat::Unorm24, 3);
        PlaneCodec pe(4);
        GpeCodec gpe;
        RoundTripStats st;
        std::vector<uint8_t> idx(r.ctx.n, kClearIndex);
        BruteTile cleared = hand_tile(r, {}, idx);
        round_trip(pe, r, cleared, st, 1);
        round_trip(gpe, r, cleared, st, 1);
        idx[r.ctx.n / 2] = 0;
        BruteTile one = hand_tile(r, {static_plane(0.001f, -0.002f, 0.5f, 9.5f, 10.25f)}, idx);
        round_trip(pe, r, one, st);
        round_trip(gpe, r, one, st);
        EXPECT_EQ(st.compressed, 4) << sh.tile_w << "x" << sh.tile_h << "x" << sh.tile_n;
    }
}

TEST(FunctionCodecs, EverySampleADifferentFunctionFailsCleanly) {
    Rig r({8, 8, 1, 1}, DepthFormat::Float32, 4);
    std::vector<StoredFunction> fns;
    std::vector<uint8_t> idx(r.ctx.n);
    for (uint32_t i = 0; i < r.ctx.n; ++i) {
        fns.push_back(static_plane(1e-3f * float(i), 2e-3f, 0.25f + 0.001f * float(i), 8.0f, 8.0f));
        idx[i] = uint8_t(i);
    }
    BruteTile bt = hand_tile(r, fns, idx);
    RoundTripStats st;
    PlaneCodec pe(31);
    GpeCodec gpe;
    round_trip(pe, r, bt, st, 0);
    round_trip(gpe, r, bt, st, 0);
}

// Paper I: the compressor works with one plane more than the format holds.
TEST(PlaneCodec, DeletesTheUnusedPlaneOfFivePlusOne) {
    Rig r({8, 8, 1, 1}, DepthFormat::Unorm24, 5);
    std::vector<StoredFunction> fns;
    for (int j = 0; j < 5; ++j) fns.push_back(static_plane(0.01f * j, -0.003f, 0.2f + 0.1f * j, 12.0f, 11.5f));
    std::vector<uint8_t> idx(r.ctx.n);
    for (uint32_t i = 0; i < r.ctx.n; ++i) idx[i] = uint8_t(i % 5 == 1 ? 0 : i % 5);  // plane 1 unused
    BruteTile bt = hand_tile(r, fns, idx);
    PlaneCodec pe(4);
    RoundTripStats st;
    round_trip(pe, r, bt, st, 2);  // 4 planes: 2 lines at 8x8x1
    // Without the deletion five planes exceed pe_max_planes = 4.
    for (uint32_t i = 0; i < r.ctx.n; ++i) idx[i] = uint8_t(i % 5);
    round_trip(pe, r, hand_tile(r, fns, idx), st, 0);
    // An index naming no function (or kNoFunction) never compresses.
    idx[3] = kNoFunction;
    BruteTile bad = hand_tile(r, fns, std::vector<uint8_t>(r.ctx.n, 0));
    bad.fns.index[3] = kNoFunction;
    round_trip(pe, r, bad, st, 0);
    bad.fns.index[3] = 9;
    round_trip(pe, r, bad, st, 0);
}

TEST(FunctionCodecs, PlaneCodecRejectsNonStaticAndOffGridReferencePoints) {
    Rig r({8, 8, 1, 1}, DepthFormat::Unorm24, 6);
    PlaneCodec pe(4);
    GpeCodec gpe;
    RoundTripStats st;
    std::vector<uint8_t> idx(r.ctx.n, 0);
    // Reference point off the 1/256 grid, negative, or past 2^23 / 256: not exact in 23 bits.
    for (float xr : {8.001f, -1.0f, 32768.0f}) {
        BruteTile bt = hand_tile(r, {static_plane(0.01f, 0.0f, 0.5f, xr, 8.0f)}, idx);
        round_trip(pe, r, bt, st, 0);
        round_trip(gpe, r, bt, st, 0);
    }
    // The largest exact reference point.
    BruteTile edge = hand_tile(r, {static_plane(1e-6f, 0.0f, 0.5f, 16384.0f, 32767.99609375f)}, idx);
    round_trip(pe, r, edge, st, 1);
    StoredFunction t;
    t.kind = t.fn.kind = DepthFunctionKind::Translation;
    t.fn.k[0] = 1e-3f; t.fn.k[1] = 1e-3f; t.fn.k[2] = -1.0f; t.fn.k[3] = -2.0f; t.fn.k[4] = 0.1f;
    BruteTile moving = hand_tile(r, {t}, idx);
    round_trip(pe, r, moving, st, 0);
    round_trip(gpe, r, moving, st, 1);
    // kind and fn.kind disagreeing: not encodable (word_at evaluates fn.kind).
    t.fn.kind = DepthFunctionKind::Defocus8;
    round_trip(gpe, r, hand_tile(r, {t}, idx), st, 0);
    // An origin off the 8-pixel grid is not encodable either.
    t.fn.kind = DepthFunctionKind::Translation;
    t.fn.at.x = 4.0f;
    round_trip(gpe, r, hand_tile(r, {t}, idx), st, 0);
    t.fn.at.x = 16376.0f;
    t.fn.at.y = 8.0f;
    round_trip(gpe, r, hand_tile(r, {t}, idx), st, 1);
    // Outside a frame of local descriptors an expansion in time, or motion vectors, have no field.
    t.fn.at.t = 0.5f;
    round_trip(gpe, r, hand_tile(r, {t}, idx), st, 0);
    t.fn.at.t = 0.0f;
    t.fn.motion_vectors = true;
    round_trip(gpe, r, hand_tile(r, {t}, idx), st, 0);
    t.fn.motion_vectors = false;
    // In one: t0 off its 1/32 grid, a lens point off the 1/8 grid or outside [-1, 1], a
    // lens point on a kind without lens, or raw motion+defocus vertices are not encodable.
    r.origin = DescriptorOrigin::Local;
    r.set_tile(1, 1, 0);
    round_trip(gpe, r, hand_tile(r, {t}, idx), st, 1);
    t.fn.at.t = 31.0f / 32.0f;
    round_trip(gpe, r, hand_tile(r, {t}, idx), st, 1);
    for (float bad : {1.0f, 0.3f, -0.125f}) {
        t.fn.at.t = bad;
        round_trip(gpe, r, hand_tile(r, {t}, idx), st, 0);
    }
    t.fn.at.t = 0.5f;
    t.fn.at.u = 0.25f;
    round_trip(gpe, r, hand_tile(r, {t}, idx), st, 0);
    StoredFunction d = t;
    d.kind = d.fn.kind = DepthFunctionKind::Defocus8;
    d.fn.at.t = 0.0f;
    round_trip(gpe, r, hand_tile(r, {d}, idx), st, 1);
    for (float bad : {0.3f, 1.125f, -1.5f}) {
        d.fn.at.v = bad;
        round_trip(gpe, r, hand_tile(r, {d}, idx), st, 0);
    }
    StoredFunction m = t;
    m.kind = m.fn.kind = DepthFunctionKind::MotionDefocus;
    round_trip(gpe, r, hand_tile(r, {m}, idx), st, 0);  // motion_vectors false
    m.fn.motion_vectors = true;
    round_trip(gpe, r, hand_tile(r, {m}, idx), st, 2);  // 6 + 616 bits, one function: no index bits
}

TEST(FunctionCodecs, ExtremeCoefficientsRoundTrip) {
    const float inf = std::numeric_limits<float>::infinity(), nan = std::numeric_limits<float>::quiet_NaN();
    const float big = std::numeric_limits<float>::max(), tiny = std::numeric_limits<float>::denorm_min();
    const float vals[] = {big, -big, tiny, -tiny, inf, -inf, nan, 0.0f, -0.0f, 1.0f, 0.5f};
    for (DepthFormat fmt : kFormats) {
        Rig r({8, 8, 4, 16}, fmt, 8);
        GpeCodec gpe;
        PlaneCodec pe(4);
        RoundTripStats st;
        std::mt19937 rng(int(fmt) + 1);
        for (int it = 0; it < 200; ++it) {
            std::vector<StoredFunction> fns;
            const int nf = 1 + int(rng() % 3);
            bool all_static = true;
            for (int j = 0; j < nf; ++j) {
                StoredFunction f;
                f.kind = DepthFunctionKind(rng() % kDepthFunctionKinds);
                all_static = all_static && f.kind == DepthFunctionKind::StaticPlane;
                f.fn.kind = f.kind;
                for (int q = 0; q < 18; ++q) f.fn.k[q] = vals[rng() % 11];
                f.plane = DepthPlane{vals[rng() % 11], vals[rng() % 11], vals[rng() % 11], 8.0f, 8.5f};
                if (f.kind != DepthFunctionKind::StaticPlane && rng() % 2) {
                    f.fn.at.x = 8.0f;
                    f.fn.at.y = 8.0f;
                }
                fns.push_back(f);
            }
            std::vector<uint8_t> idx(r.ctx.n);
            for (auto& v : idx) v = uint8_t(rng() % (nf + 1) == uint32_t(nf) ? kClearIndex : rng() % nf);
            BruteTile bt = hand_tile(r, fns, idx);
            round_trip(gpe, r, bt, st);
            if (all_static) round_trip(pe, r, bt, st);
            if (HasFatalFailure()) return;
        }
        EXPECT_GT(st.compressed, 150);
    }
}

// --- Mode tables --------------------------------------------------------------

TEST(FunctionCodecs, PlaneModeCapacitiesMatchHandCounts) {
    // A plane is 3 x 32 coefficient bits + 2 x 23 reference-point bits = 142;
    // P planes take index_bits(P + 1) a sample (the all-ones code: cleared).
    EXPECT_EQ(kPlaneBits, 142u);
    // 8x8x1 (64 samples, 4 lines RAW):
    //   1 line:  2 * 142 + 64 * 2 = 412 <= 512;  3 * 142 + 64 * 2 = 554 > 512
    //   2 lines: 5 * 142 + 64 * 3 = 902 <= 1024; 6 * 142 + 64 * 3 = 1044 > 1024
    //   3 lines: 9 * 142 + 64 * 4 = 1534 <= 1536; 10 * 142 + 64 * 4 = 1676 > 1536
    EXPECT_EQ(pe_capacity(64, 1, 31), 2u);
    EXPECT_EQ(pe_capacity(64, 2, 31), 5u);
    EXPECT_EQ(pe_capacity(64, 3, 31), 9u);
    EXPECT_EQ(pe_capacity(64, 2, 4), 4u);  // Paper I's 4 planes: 2 lines (Paper I: 1 line, 96-bit planes)
    // 16x16x1 (256 samples, 16 lines RAW):
    //   1 line:  1 * 142 + 256 * 1 = 398;  2 * 142 + 256 * 2 = 796 > 512
    //   2 lines: 3 * 142 + 256 * 2 = 938;  4 * 142 + 256 * 3 = 1336 > 1024
    //   3 lines: 5 * 142 + 256 * 3 = 1478; 6 * 142 + 768 = 1620 > 1536
    //   4 lines: 7 * 142 + 768 = 1762;     8 * 142 + 256 * 4 = 2160 > 2048
    //   8 lines: 19 * 142 + 256 * 5 = 3978; 20 * 142 + 1280 = 4120 > 4096
    EXPECT_EQ(pe_capacity(256, 1, 31), 1u);
    EXPECT_EQ(pe_capacity(256, 2, 31), 3u);
    EXPECT_EQ(pe_capacity(256, 3, 31), 5u);
    EXPECT_EQ(pe_capacity(256, 4, 31), 7u);
    EXPECT_EQ(pe_capacity(256, 8, 31), 19u);
    EXPECT_EQ(pe_max_lines(4), 3u);
    EXPECT_EQ(pe_max_lines(16), 15u);
    EXPECT_EQ(pe_max_lines(64), 15u);  // the tile table has 15 modes
    PlaneCodec pe(4);
    EXPECT_STREQ(pe.mode_name(0), "raw");
    Rig r({8, 8, 1, 1}, DepthFormat::Unorm24, 1);
    std::vector<uint8_t> idx(r.ctx.n, kClearIndex);
    RoundTripStats st;
    round_trip(pe, r, hand_tile(r, {}, idx), st, 1);
    EXPECT_STREQ(pe.mode_name(1), "pe1x2");
    EXPECT_STREQ(pe.mode_name(2), "pe2x4");
}

TEST(FunctionCodecs, GpeModeCapacitiesMatchHandCounts) {
    // Per function: kind 3 bits; non-static + 1 origin flag (+ 22 origin bits);
    // coefficients 32 bits each; static planes A, B, C + 2 x 23. Header 6 bits.
    EXPECT_EQ(gpe_function_bits(DepthFunctionKind::StaticPlane, false), 3u + 142u);
    EXPECT_EQ(gpe_function_bits(DepthFunctionKind::Translation, false), 4u + 160u);
    EXPECT_EQ(gpe_function_bits(DepthFunctionKind::VertexMotion, false), 4u + 416u);
    EXPECT_EQ(gpe_function_bits(DepthFunctionKind::Defocus8, true), 4u + 22u + 256u);
    EXPECT_EQ(gpe_function_bits(DepthFunctionKind::Defocus6, false), 4u + 192u);
    EXPECT_EQ(gpe_function_bits(DepthFunctionKind::MotionDefocus, false), 4u + 576u);
    using K = DepthFunctionKind;
    // 16x16x1 (256 samples), Paper III Table 3 rows:
    //   mode 17 (1 vertex motion, c = 0, 1 line): 6 + 420 + 0 = 426 <= 512      -> 1
    //   mode 16 (1 translation, c = 1, 1 line):   6 + 164 + 256 = 426           -> 1
    //   mode 15 (2 static, c = 0, 1 line): 6 + 290 + 256 = 552 > 512            -> 1 (paper 2)
    //   mode 12 (4 static, c = 0, 2 lines): 6 + 580 + 512 = 1098 > 1024; 3: 6 + 435 + 512 = 953 -> 3
    //   mode 4 (10 static, c = 1, 4 lines): 7: 6 + 1015 + 768 = 1789; 8: 6 + 1160 + 1024 = 2190 -> 7
    //   mode 5 (8 translation, c = 0, 4 lines): 8: 6 + 1312 + 768 = 2086 > 2048; 7: 1922 -> 7
    //   mode 7 (3 vertex motion, c = 1, 4 lines): 3: 6 + 1260 + 512 = 1778; 4: 6 + 1680 + 768 > 2048 -> 3
    //   mode 0 (29 static, c = 1, 8 lines): 23: 6 + 3335 + 1280 = 4621 > 4096; 20: 6 + 2900 + 1280 = 4186 > 4096;
    //                                       19: 6 + 2755 + 1280 = 4041 -> 19
    //   mode 2 (8 vertex motion, c = 0, 8 lines): 8: 6 + 3360 + 768 = 4134 > 4096; 7: 6 + 2940 + 768 = 3714 -> 7
    EXPECT_EQ(gpe_capacity(256, 1, K::VertexMotion, false), 1u);
    EXPECT_EQ(gpe_capacity(256, 1, K::VertexMotion, true), 0u);
    EXPECT_EQ(gpe_capacity(256, 1, K::Translation, true), 1u);
    EXPECT_EQ(gpe_capacity(256, 1, K::StaticPlane, false), 1u);
    EXPECT_EQ(gpe_capacity(256, 2, K::StaticPlane, false), 3u);
    EXPECT_EQ(gpe_capacity(256, 4, K::StaticPlane, true), 7u);
    EXPECT_EQ(gpe_capacity(256, 4, K::Translation, false), 7u);
    EXPECT_EQ(gpe_capacity(256, 4, K::VertexMotion, true), 3u);
    EXPECT_EQ(gpe_capacity(256, 8, K::StaticPlane, true), 19u);
    EXPECT_EQ(gpe_capacity(256, 8, K::VertexMotion, false), 7u);
    // Table 4 (defocus, 8 coefficients): mode 5 (1, c = 1, 1 line): 6 + 260 + 256 = 522 > 512 -> 0;
    // with Defocus6: 6 + 196 + 256 = 458 -> 1. Mode 1 (5, c = 1, 4 lines): 5: 6 + 1300 + 768 = 2074 > 2048;
    // 4: 6 + 1040 + 768 = 1814 -> 4.
    EXPECT_EQ(gpe_capacity(256, 1, K::Defocus8, true), 0u);
    EXPECT_EQ(gpe_capacity(256, 1, K::Defocus8, false), 1u);
    EXPECT_EQ(gpe_capacity(256, 1, K::Defocus6, true), 1u);
    EXPECT_EQ(gpe_capacity(256, 4, K::Defocus8, true), 4u);
    // 8x8x1 (64 samples): 1 line static c = 1: 2: 6 + 290 + 128 = 424; 3: 6 + 435 + 128 = 569 -> 2.
    EXPECT_EQ(gpe_capacity(64, 1, K::StaticPlane, true), 2u);
    // Frames of local descriptors: kind 3 + origin 22, t0 5 (moving kinds), u0 v0 10 (lens kinds), no flag.
    EXPECT_EQ(gpe_function_bits(K::StaticPlane, false, true), 145u);
    EXPECT_EQ(gpe_function_bits(K::Translation, false, true), 3u + 22u + 5u + 160u);
    EXPECT_EQ(gpe_function_bits(K::VertexMotion, true, true), 3u + 22u + 5u + 416u);
    EXPECT_EQ(gpe_function_bits(K::Defocus8, false, true), 3u + 22u + 10u + 256u);
    EXPECT_EQ(gpe_function_bits(K::Defocus6, false, true), 3u + 22u + 10u + 192u);
    EXPECT_EQ(gpe_function_bits(K::MotionDefocus, false, true), 3u + 22u + 15u + 576u);
    //   256 samples, 8 lines, vertex motion: 7: 6 + 3122 + 768 = 3896; 8: 6 + 3568 + 768 > 4096 -> 7
    //   translation, 8 lines, c = 1: 15: 6 + 2850 + 1024 = 3880; 16: 6 + 3040 + 1280 > 4096 -> 15
    //   defocus8, 1 line, c = 0: 6 + 291 = 297 -> 1; c = 1: 6 + 291 + 256 = 553 > 512 -> 0
    //   64 samples, 1 line, translation c = 1: 1: 6 + 190 + 64 = 260; 2: 6 + 380 + 128 = 514 > 512 -> 1
    EXPECT_EQ(gpe_capacity(256, 8, K::VertexMotion, false, false, true), 7u);
    EXPECT_EQ(gpe_capacity(256, 8, K::Translation, true, false, true), 15u);
    EXPECT_EQ(gpe_capacity(256, 1, K::Defocus8, false, false, true), 1u);
    EXPECT_EQ(gpe_capacity(256, 1, K::Defocus8, true, false, true), 0u);
    EXPECT_EQ(gpe_capacity(64, 1, K::Translation, true, false, true), 1u);
    //   motion+defocus, 8 lines, c = 1: 5: 6 + 3080 + 768 = 3854; 6: 6 + 3696 + 768 = 4470 > 4096 -> 5
    //   64 samples, 1 line, vertex motion: c = 0: 6 + 446 (one function, no index bits) = 452 -> 1;
    //     c = 1: 6 + 446 + 64 = 516 > 512 -> 0
    //   64 samples, 2 lines, motion+defocus c = 1: 1: 6 + 616 + 64 = 686; 2: 6 + 1232 + 128 > 1024 -> 1
    //   256 samples, 4 lines, defocus6 c = 1: 5: 6 + 1135 + 768 = 1909; 6: 6 + 1362 + 768 > 2048 -> 5
    EXPECT_EQ(gpe_capacity(256, 8, K::MotionDefocus, true, false, true), 5u);
    EXPECT_EQ(gpe_capacity(64, 1, K::VertexMotion, false, false, true), 1u);
    EXPECT_EQ(gpe_capacity(64, 1, K::VertexMotion, true, false, true), 0u);
    EXPECT_EQ(gpe_capacity(64, 2, K::MotionDefocus, true, false, true), 1u);
    EXPECT_EQ(gpe_capacity(256, 4, K::Defocus6, true, false, true), 5u);
    // Line counts: Paper III's 1, 2, 3, 4, 8, always fewer than RAW.
    EXPECT_TRUE(gpe_valid_lines(8, 16));
    EXPECT_FALSE(gpe_valid_lines(5, 16));
    EXPECT_FALSE(gpe_valid_lines(4, 4));
    EXPECT_TRUE(gpe_valid_lines(3, 4));
    GpeCodec g;
    EXPECT_STREQ(g.mode_name(2), "gpe2");
    EXPECT_TRUE(g.needs_functions());
}

TEST(FunctionCodecs, MakeCodecRegistersPlaneAndGpe) {
    CodecOptions o;
    o.name = "plane";
    o.pe_max_planes = 2;
    auto pe = make_codec(o);
    ASSERT_TRUE(pe);
    EXPECT_STREQ(pe->name(), "plane");
    EXPECT_TRUE(pe->needs_functions());
    auto gpe = make_codec("gpe");
    ASSERT_TRUE(gpe);
    EXPECT_STREQ(gpe->name(), "gpe");
    // pe_max_planes = 2 at 8x8x1: three planes fail even though two lines hold 5.
    Rig r({8, 8, 1, 1}, DepthFormat::Unorm24, 2);
    std::vector<StoredFunction> fns;
    for (int j = 0; j < 3; ++j) fns.push_back(static_plane(0.0f, 0.0f, 0.1f * (j + 1), 8.0f, 8.0f));
    std::vector<uint8_t> idx(r.ctx.n);
    for (uint32_t i = 0; i < r.ctx.n; ++i) idx[i] = uint8_t(i % 3);
    RoundTripStats st;
    round_trip(*pe, r, hand_tile(r, fns, idx), st, 0);
}

// --- Fuzzing the decoders -------------------------------------------------------

namespace {
void fuzz_decoder(TileCodec& codec, bool gpe) {
    std::mt19937_64 rng(gpe ? 77 : 78);
    std::vector<Rig*> rigs;
    for (const Shape& sh : kShapes) rigs.push_back(new Rig(sh, kFormats[rigs.size() % 4], 11));
    // Valid encodings to mutate.
    std::vector<std::vector<uint8_t>> seeds;
    std::vector<std::pair<int, uint32_t>> seed_info;  // rig, lines
    for (size_t ri = 0; ri < rigs.size(); ++ri) {
        Rig& r = *rigs[ri];
        std::mt19937 trng(uint32_t(ri + 3));
        for (int it = 0; it < 20; ++it) {
            BruteTile bt = brute_force(r, random_scene(trng, r, 1 + it % 4, !gpe));
            TileSamples in;
            in.words = bt.words.data();
            in.fns = &bt.fns;
            std::vector<uint8_t> buf(r.ctx.raw_lines() * kLineBytes);
            CompressResult cr = codec.compress(r.ctx, in, buf.data());
            if (!cr.ok) continue;
            buf.resize(cr.lines * kLineBytes);
            seeds.push_back(buf);
            seed_info.push_back({int(ri), cr.lines});
        }
    }
    ASSERT_GT(seeds.size(), 20u);
    int accepted = 0, accepted_mutated = 0;
    std::vector<uint32_t> words(kMaxCodecTileSamples);
    TileFunctions fns;
    for (int it = 0; it < 200000; ++it) {
        std::vector<uint8_t> buf;
        uint32_t lines;
        uint8_t mode;
        Rig* r;
        const bool mutate = it % 2 == 0;
        if (mutate) {
            size_t s = rng() % seeds.size();
            r = rigs[seed_info[s].first];
            buf = seeds[s];
            lines = seed_info[s].second;
            for (int f = 0, nf = 1 + int(rng() % 4); f < nf; ++f) buf[rng() % buf.size()] ^= uint8_t(1u << (rng() % 8));
            mode = uint8_t(lines);
            if (rng() % 16 == 0) mode = uint8_t(rng() % 17);
            if (rng() % 16 == 0) lines = uint32_t(rng() % 17);
            buf.resize(lines * kLineBytes);  // a shorter buffer: the decoder must not read past it
        } else {
            r = rigs[rng() % rigs.size()];
            lines = uint32_t(rng() % 17);
            mode = rng() % 4 ? uint8_t(lines) : uint8_t(rng() % 17);
            buf.resize(lines * kLineBytes);
            for (auto& b : buf) b = uint8_t(rng());
            if (gpe && !buf.empty()) buf[0] = uint8_t((buf[0] & 0xe0) | (rng() % 4));  // few functions: some decode
        }
        // Exact-size heap buffer so ASan catches any read past in[lines * 64).
        std::unique_ptr<uint8_t[]> exact(new uint8_t[buf.size() + (buf.empty() ? 1 : 0)]);
        if (!buf.empty()) std::memcpy(exact.get(), buf.data(), buf.size());
        TileSamples out;
        out.words = words.data();
        out.fns = &fns;
        if (!codec.decompress(r->ctx, exact.get(), lines, mode, out)) continue;
        ++accepted;
        accepted_mutated += mutate;
        ASSERT_EQ(mode, lines);
        ASSERT_LT(lines, r->ctx.raw_lines());
        for (uint32_t i = 0; i < r->ctx.n; ++i) {
            if (fns.index[i] == kClearIndex) {
                ASSERT_EQ(words[i], r->ctx.clear_word);
            } else {
                ASSERT_LT(fns.index[i], fns.fns.size());
                ASSERT_EQ(words[i], fns.fns[fns.index[i]].word_at(r->sites[i], r->ctx));
            }
        }
    }
    std::printf("[fuzz] %s: %d of 200000 inputs decoded (%d mutated encodings)\n", codec.name(), accepted,
                accepted_mutated);
    EXPECT_GT(accepted_mutated, 1000);
    for (Rig* r : rigs) delete r;
}
}  // namespace

TEST(PlaneCodec, FuzzDecoderNeverCrashesAndDecodesConsistently) {
    PlaneCodec pe(4);
    fuzz_decoder(pe, false);
}

TEST(GpeCodec, FuzzDecoderNeverCrashesAndDecodesConsistently) {
    GpeCodec gpe;
    fuzz_decoder(gpe, true);
}

// --- The documented bit layouts, read back field by field ------------------------

namespace {
// LSB-first reader over the compressed bytes, as docs/CODECS_FUNCTION.md draws them.
struct DocBits {
    const std::vector<uint8_t>& b;
    size_t pos = 0;
    uint32_t get(int w) {
        uint32_t v = 0;
        for (int j = 0; j < w; ++j, ++pos) v |= uint32_t((b[pos / 8] >> (pos % 8)) & 1u) << j;
        return v;
    }
};
void set_bits(std::vector<uint8_t>& b, size_t pos, int w, uint32_t v) {
    for (int j = 0; j < w; ++j, ++pos) {
        if ((v >> j) & 1u) b[pos / 8] |= uint8_t(1u << (pos % 8));
        else b[pos / 8] &= uint8_t(~(1u << (pos % 8)));
    }
}
uint32_t fbits(float f) {
    uint32_t u;
    std::memcpy(&u, &f, 4);
    return u;
}
}  // namespace

TEST(GpeCodec, LayoutIsTheDocumentedOneAndMalformedFieldsAreRejected) {
    Rig r({16, 16, 1, 4}, DepthFormat::Float32, 9);
    StoredFunction p = static_plane(1e-3f, -2e-3f, 0.4f, 20.5f, 17.00390625f);  // yr * 256 = 4353
    StoredFunction t;
    t.kind = t.fn.kind = DepthFunctionKind::Translation;
    const float k[5] = {1e-3f, 2e-3f, -0.9f, -2.0f, 0.125f};
    std::memcpy(t.fn.k, k, sizeof k);
    t.fn.at.x = 16.0f;
    t.fn.at.y = 24.0f;
    std::vector<uint8_t> idx(r.ctx.n);
    for (uint32_t i = 0; i < r.ctx.n; ++i) idx[i] = i % 3 == 2 ? kClearIndex : uint8_t(i % 3);
    BruteTile bt = hand_tile(r, {p, t}, idx);
    GpeCodec gpe;
    TileSamples in;
    in.words = bt.words.data();
    in.fns = &bt.fns;
    std::vector<uint8_t> buf(r.ctx.raw_lines() * kLineBytes);
    CompressResult cr = gpe.compress(r.ctx, in, buf.data());
    // 6 + 145 + (4 + 22 + 160) + 256 * 2 = 849 bits: 2 lines.
    ASSERT_TRUE(cr.ok);
    ASSERT_EQ(cr.lines, 2u);
    buf.resize(cr.lines * kLineBytes);
    DocBits d{buf};
    EXPECT_EQ(d.get(5), 2u);  // F
    EXPECT_EQ(d.get(1), 1u);  // c
    EXPECT_EQ(d.get(3), 0u);  // kind: static plane
    EXPECT_EQ(d.get(32), fbits(p.plane.A));
    EXPECT_EQ(d.get(32), fbits(p.plane.B));
    EXPECT_EQ(d.get(32), fbits(p.plane.C));
    EXPECT_EQ(d.get(23), 20u * 256 + 128);
    EXPECT_EQ(d.get(23), 4353u);
    const size_t kind1 = d.pos;
    EXPECT_EQ(d.get(3), 1u);   // translation
    EXPECT_EQ(d.get(1), 1u);   // origin flag
    EXPECT_EQ(d.get(11), 2u);  // 16 / 8
    EXPECT_EQ(d.get(11), 3u);  // 24 / 8
    for (float c : k) EXPECT_EQ(d.get(32), fbits(c));
    const size_t index0 = d.pos;
    EXPECT_EQ(index0, 6u + 145 + 186);
    for (uint32_t i = 0; i < r.ctx.n; ++i) ASSERT_EQ(d.get(2), i % 3 == 2 ? 3u : i % 3) << i;
    for (size_t pos = d.pos; pos < buf.size() * 8; ++pos) ASSERT_EQ((buf[pos / 8] >> (pos % 8)) & 1, 0) << pos;

    std::vector<uint32_t> words(r.ctx.n);
    TileFunctions fns;
    TileSamples out;
    out.words = words.data();
    out.fns = &fns;
    ASSERT_TRUE(gpe.decompress(r.ctx, buf.data(), 2, 2, out));
    ASSERT_EQ(words, bt.words);
    // Wrong mode or line count. (The same fields zero-padded to 3 lines would be a
    // well-formed, if not minimal, gpe3 tile: modes are self-describing.)
    for (auto ml : {std::make_pair(0, 2), std::make_pair(2, 3), std::make_pair(5, 5),
                    std::make_pair(16, 16), std::make_pair(1, 2)}) {
        std::vector<uint8_t> big(16 * kLineBytes);
        std::memcpy(big.data(), buf.data(), buf.size());
        EXPECT_FALSE(gpe.decompress(r.ctx, big.data(), uint32_t(ml.second), uint8_t(ml.first), out))
            << ml.first << " " << ml.second;
    }
    // A kind of 6 or 7.
    for (uint32_t bad : {6u, 7u}) {
        std::vector<uint8_t> b = buf;
        set_bits(b, kind1, 3, bad);
        EXPECT_FALSE(gpe.decompress(r.ctx, b.data(), 2, 2, out));
    }
    // Index codes: with F = 2, c = 1 (ib = 2) code 3 is "cleared" and code 2 names no function.
    {
        std::vector<uint8_t> c3 = buf;
        set_bits(c3, index0 + 2 * 7, 2, 3);  // sample 7 (a translation sample) -> cleared: valid
        EXPECT_TRUE(gpe.decompress(r.ctx, c3.data(), 2, 2, out));
        EXPECT_EQ(fns.index[7], kClearIndex);
        EXPECT_EQ(words[7], r.ctx.clear_word);
        set_bits(c3, index0 + 2 * 7, 2, 2);
        EXPECT_FALSE(gpe.decompress(r.ctx, c3.data(), 2, 2, out));
    }
    // F = 0 with c = 0: nothing to decode to.
    {
        std::vector<uint8_t> b(kLineBytes, 0);
        EXPECT_FALSE(gpe.decompress(r.ctx, b.data(), 1, 1, out));
        set_bits(b, 5, 1, 1);  // F = 0, c = 1: an all-cleared tile
        EXPECT_TRUE(gpe.decompress(r.ctx, b.data(), 1, 1, out));
        EXPECT_EQ(words, std::vector<uint32_t>(r.ctx.n, r.ctx.clear_word));
    }
    // Descriptors need the frame globals.
    TileContext no_globals = r.ctx;
    no_globals.globals = nullptr;
    EXPECT_FALSE(gpe.decompress(no_globals, buf.data(), 2, 2, out));
}

TEST(PlaneCodec, LayoutIsTheDocumentedOneAndMalformedFieldsAreRejected) {
    Rig r({8, 8, 1, 1}, DepthFormat::Unorm24, 10);
    std::vector<StoredFunction> fns = {static_plane(1e-3f, 0.0f, 0.3f, 8.0f, 9.5f),
                                       static_plane(-1e-3f, 1e-3f, 0.6f, 12.25f, 3.0f)};
    std::vector<uint8_t> idx(r.ctx.n);
    for (uint32_t i = 0; i < r.ctx.n; ++i) idx[i] = i < 5 ? kClearIndex : uint8_t(i % 2);
    BruteTile bt = hand_tile(r, fns, idx);
    PlaneCodec pe(4);
    TileSamples in;
    in.words = bt.words.data();
    in.fns = &bt.fns;
    std::vector<uint8_t> buf(r.ctx.raw_lines() * kLineBytes);
    CompressResult cr = pe.compress(r.ctx, in, buf.data());
    ASSERT_TRUE(cr.ok);
    ASSERT_EQ(cr.lines, 1u);  // pe1x2: 2 * 142 + 64 * 2 = 412 bits
    buf.resize(kLineBytes);
    DocBits d{buf};
    for (const StoredFunction& f : fns) {
        EXPECT_EQ(d.get(32), fbits(f.plane.A));
        EXPECT_EQ(d.get(32), fbits(f.plane.B));
        EXPECT_EQ(d.get(32), fbits(f.plane.C));
        EXPECT_EQ(d.get(23), uint32_t(f.plane.xr * 256));
        EXPECT_EQ(d.get(23), uint32_t(f.plane.yr * 256));
    }
    const size_t index0 = d.pos;
    EXPECT_EQ(index0, 284u);
    for (uint32_t i = 0; i < r.ctx.n; ++i) ASSERT_EQ(d.get(2), i < 5 ? 3u : i % 2) << i;
    std::vector<uint32_t> words(r.ctx.n);
    TileFunctions out_fns;
    TileSamples out;
    out.words = words.data();
    out.fns = &out_fns;
    ASSERT_TRUE(pe.decompress(r.ctx, buf.data(), 1, 1, out));
    ASSERT_EQ(words, bt.words);
    std::vector<uint8_t> b = buf;
    set_bits(b, index0 + 2 * 9, 2, 2);  // code 2: no slot in a 2-plane mode
    EXPECT_FALSE(pe.decompress(r.ctx, b.data(), 1, 1, out));
    EXPECT_FALSE(pe.decompress(r.ctx, buf.data(), 2, 1, out));
    EXPECT_FALSE(pe.decompress(r.ctx, buf.data(), 0, 0, out));
    std::vector<uint8_t> big(4 * kLineBytes);
    EXPECT_FALSE(pe.decompress(r.ctx, big.data(), 4, 4, out));  // 4 lines is RAW for 8x8x1
}

// --- Incremental use, as the depth unit keeps a tile -------------------------------
//
// Triangle by triangle: decode the tile (words + functions), append the new
// triangle's function, depth-test against the decoded words, point the index
// of passing samples at it, compress again. After every triangle the decoded
// tile must equal a from-scratch brute-force render of all triangles so far,
// and the function list must hold only functions some sample still uses
// (Paper III: a function is dropped once all its samples are overwritten).
TEST(FunctionCodecs, IncrementalUpdatesMatchBruteForceAfterEveryTriangle) {
    for (int use_gpe = 0; use_gpe < 2; ++use_gpe)
        for (const Shape& sh : {Shape{8, 8, 1, 1}, Shape{16, 16, 1, 4}, Shape{8, 8, 4, 16}}) {
            Rig r(sh, DepthFormat::Unorm24, 21);
            PlaneCodec pe(4);
            GpeCodec gpe;
            TileCodec& codec = use_gpe ? static_cast<TileCodec&>(gpe) : pe;
            std::mt19937 rng(uint32_t(sh.tile_w * 10 + use_gpe));
            const uint32_t n = r.ctx.n;
            std::vector<uint32_t> words(n, r.ctx.clear_word);
            TileFunctions tf;
            std::memset(tf.index, kClearIndex, sizeof tf.index);
            std::vector<uint8_t> buf(r.ctx.raw_lines() * kLineBytes);
            std::vector<ClipTriangle> tris;
            int compressed = 0, drops = 0;
            for (int k = 0; k < 24; ++k) {
                ClipTriangle tri = random_triangle(rng, r, use_gpe ? Motion(rng() % 5) : Motion::Static);
                tris.push_back(tri);
                TriangleSetup s;
                TileCoverage cov;
                if (setup_triangle(tri, r.geo, r.fmt, s, &r.g) != SetupResult::Ok ||
                    !rasterize_tile(s, r.pat, r.geo, r.fmt, r.tx, r.ty, cov, r.group))
                    continue;
                StoredFunction f;
                if (s.stochastic) {
                    f.kind = s.fn.kind;
                    f.fn = s.fn;
                } else {
                    f.plane = s.plane;
                }
                const size_t before = tf.fns.size();
                tf.fns.push_back(f);  // one more than the format may hold
                for (uint32_t i = 0; i < n; ++i) {
                    if (!cov.mask.test(int(i))) continue;
                    const int pix = int(i) / r.geo.n(), slot = int(i) % r.geo.n();
                    const int px = r.tx * r.geo.tile_w + pix % r.geo.tile_w, py = r.ty * r.geo.tile_h + pix / r.geo.tile_w;
                    const uint32_t w = triangle_sample_word(s, r.pat, r.fmt, px, py, r.geo.member(r.group, slot));
                    if (depth_key(r.fmt, w) < depth_key(r.fmt, words[i])) {
                        words[i] = w;
                        tf.index[i] = uint8_t(before);
                    }
                }
                TileSamples in;
                in.words = words.data();
                in.fns = &tf;
                CompressResult cr = codec.compress(r.ctx, in, buf.data());
                if (tf.fns.size() < before + 1) ++drops;
                if (cr.ok) {
                    ++compressed;
                    TileSamples out;
                    out.words = words.data();
                    out.fns = &tf;
                    ASSERT_TRUE(codec.decompress(r.ctx, buf.data(), cr.lines, cr.mode, out));
                }
                BruteTile ref = brute_force(r, tris);
                ASSERT_EQ(words, ref.words) << "after triangle " << k;
                std::vector<bool> used(tf.fns.size());
                for (uint32_t i = 0; i < n; ++i)
                    if (tf.index[i] != kClearIndex) used[tf.index[i]] = true;
                for (size_t j = 0; j < used.size(); ++j) ASSERT_TRUE(used[j]) << "function " << j << " kept unused";
            }
            EXPECT_GT(compressed, 0);
            EXPECT_GT(drops, 0);  // some function was deleted along the way
        }
}
