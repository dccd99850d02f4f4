#include "codec_aham.h"

#include <algorithm>
#include <climits>
#include <cmath>

#include "codec_depth_offset.h"  // key_max, bit_length

namespace stochz {

// ---------------------------------------------------------------- header

uint64_t Aham11Header::pack(uint32_t ns) const {
    const uint32_t nb = n_bits(ns), zb = z_bits(ns);
    uint64_t w = 0;
    uint32_t pos = 0;
    auto put = [&](uint64_t v, uint32_t bits) {
        w |= (v & ((uint64_t(1) << bits) - 1)) << pos;
        pos += bits;
    };
    put(N, nb);
    put(mode_bits1, 2);
    put(mode_bits2, 2);
    put(zmin_q, zb);
    put(zmax_q, zb);
    return w;
}

Aham11Header Aham11Header::unpack(uint64_t w, uint32_t ns) {
    const uint32_t nb = n_bits(ns), zb = z_bits(ns);
    uint32_t pos = 0;
    auto get = [&](uint32_t bits) {
        const uint32_t v = uint32_t((w >> pos) & ((uint64_t(1) << bits) - 1));
        pos += bits;
        return v;
    };
    Aham11Header h;
    h.N = get(nb);
    h.mode_bits1 = get(2);
    h.mode_bits2 = get(2);
    h.zmin_q = get(zb);
    h.zmax_q = get(zb);
    return h;
}

void Aham11Header::set_bounds(uint32_t lo, uint32_t hi, uint32_t ns) {
    const uint32_t s = 32 - z_bits(ns);
    zmin_q = lo >> s;  // down
    zmax_q = hi >> s;  // up: decoded with the low s bits set
}

// ---------------------------------------------------------------- predictor

int64_t Aham11Codec::Predictor::base(int64_t X, int64_t Y, int64_t T) const {
    // Terms in units of 2^-24 key; one floor shift at the end of each patch.
    constexpr int64_t sxy = int64_t(1) << (kFracXY2 - kFracXY);
    constexpr int64_t st = int64_t(1) << (kFracXY2 - kFracT);
    switch (pred) {
        case PatchXY: return (q[0] * X * sxy + q[1] * Y * sxy + q[2] * X * Y) >> kFracXY2;
        case PlaneXYT: return (q[0] * X * sxy + q[1] * Y * sxy + q[2] * T * st) >> kFracXY2;
        default: {
            const int64_t p0 = (q[0] * X * sxy + q[1] * Y * sxy + q[2] * X * Y) >> kFracXY2;
            const int64_t p1 = q[3] + ((q[4] * X * sxy + q[5] * Y * sxy + q[6] * X * Y) >> kFracXY2);
            return p0 + (((p1 - p0) * T) >> kTBits);  // (1 - t) P0 + t P1, T = t 2^20
        }
    }
}

// ---------------------------------------------------------------- modes

uint8_t Aham11Codec::mode_of(int p0, int p1) {
    if (p0 < 0 || p0 > 2 || p1 < -1 || p1 > 2) return 0;
    return uint8_t((p0 + 1) | ((p1 + 1) << 2));
}

uint32_t Aham11Codec::lines_eq6(uint32_t ns, uint32_t k, int p0, int p1) {
    const uint64_t nl = p1 < 0 ? 1 : 2;
    const uint64_t P = predictor_bits(p0) + (p1 < 0 ? 0 : predictor_bits(p1));
    const uint64_t bits = uint64_t(ns) * k + uint64_t(ns) * (nl - 1) + P;
    return uint32_t((bits + 511) / 512);
}

int Aham11Codec::residual_bits(uint32_t ns, uint32_t lines, int p0, int p1) {
    const int64_t nl = p1 < 0 ? 1 : 2;
    const int64_t P = predictor_bits(p0) + (p1 < 0 ? 0 : predictor_bits(p1));
    const int64_t avail = int64_t(lines) * 512 - int64_t(ns) * (nl - 1) - P;
    if (ns == 0 || avail < int64_t(ns)) return -1;
    return int(std::min<int64_t>(avail / ns, 32));
}

const char* Aham11Codec::mode_name(uint8_t mode) const {
    static const char* names[16] = {"raw",     "aham0",  "aham1",  "aham2",  "invalid", "aham00", "aham10", "aham20",
                                    "invalid", "aham01", "aham11", "aham21", "invalid", "aham02", "aham12", "aham22"};
    return mode < 16 ? names[mode] : "invalid";
}

// ---------------------------------------------------------------- coordinates

bool Aham11Codec::coords(const TileContext& ctx) {
    if (!ctx.sites || ctx.n == 0 || ctx.n > kMaxCodecTileSamples) return false;
    c_.X.resize(ctx.n);
    c_.Y.resize(ctx.n);
    c_.T.resize(ctx.n);
    int64_t xo = INT64_MAX, yo = INT64_MAX;
    std::vector<int64_t>& xs = xs_;
    std::vector<int64_t>& ys = ys_;
    xs.resize(ctx.n);
    ys.resize(ctx.n);
    for (uint32_t i = 0; i < ctx.n; ++i) {
        const SampleSite& s = ctx.sites[i];
        if (!(std::fabs(s.x) < 1e7f) || !(std::fabs(s.y) < 1e7f)) return false;
        xs[i] = std::llround(double(s.x) * 256.0);  // exact: sites lie on the 1/256 grid
        ys[i] = std::llround(double(s.y) * 256.0);
        xo = std::min(xo, xs[i]);
        yo = std::min(yo, ys[i]);
        const float t = s.t >= 0.0f ? (s.t <= 1.0f ? s.t : 1.0f) : 0.0f;  // NaN -> 0
        c_.T[i] = int32_t(std::lround(double(t) * kTScale));
    }
    for (uint32_t i = 0; i < ctx.n; ++i) {
        const int64_t X = xs[i] - xo, Y = ys[i] - yo;
        if (X > 16383 || Y > 16383) return false;  // > 64 px tiles: products would leave int64 headroom
        c_.X[i] = int32_t(X);
        c_.Y[i] = int32_t(Y);
    }
    return true;
}

// ---------------------------------------------------------------- fitting (encoder only)

namespace {

struct RP {
    double x = 0, y = 0, t = 0, z = 0;
    bool ok = false;
};

// Cramer's rule; false if (nearly) singular.
bool solve3(const double A[3][3], const double b[3], double out[3]) {
    auto det3 = [](const double m[3][3]) {
        return m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
               m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
    };
    const double d = det3(A);
    double scale = 1;
    for (int r = 0; r < 3; ++r) scale *= std::fabs(A[r][0]) + std::fabs(A[r][1]) + std::fabs(A[r][2]);
    if (!(std::fabs(d) > 1e-9 * scale) || scale == 0) return false;
    for (int c = 0; c < 3; ++c) {
        double m[3][3];
        for (int r = 0; r < 3; ++r)
            for (int cc = 0; cc < 3; ++cc) m[r][cc] = cc == c ? b[r] : A[r][cc];
        out[c] = det3(m) / d;
    }
    return true;
}

// Missing data (§3.2): fill empty cells of one time half from the xy neighbours.
//   3 present: plane through them, evaluated at the empty cell's centre;
//   2 present: Eq. 5 (rotate their difference 90 degrees), then as for 3;
//   1 present: the layer's depth is constant here (only a is needed): copies.
void fill_missing(RP c[2][2], double x0, double x1, double y0, double y1) {
    auto cx = [&](int i) { return x0 + (i + 0.5) * (x1 - x0) * 0.5; };
    auto cy = [&](int j) { return y0 + (j + 0.5) * (y1 - y0) * 0.5; };
    RP* present[4];
    int np = 0;
    for (int i = 0; i < 2; ++i)
        for (int j = 0; j < 2; ++j)
            if (c[i][j].ok) present[np++] = &c[i][j];
    if (np == 0 || np == 4) return;
    if (np == 1) {
        const RP p = *present[0];
        for (int i = 0; i < 2; ++i)
            for (int j = 0; j < 2; ++j)
                if (!c[i][j].ok) c[i][j] = RP{cx(i), cy(j), p.t, p.z, true};
        return;
    }
    if (np == 2) {
        const RP p = *present[0], q = *present[1];
        const double ex = q.x - p.x, ey = q.y - p.y;
        for (int i = 0, done = 0; i < 2 && !done; ++i)
            for (int j = 0; j < 2 && !done; ++j)
                if (!c[i][j].ok) {
                    c[i][j] = RP{p.x - ey, p.y + ex, p.t, p.z, true};
                    done = 1;
                }
    }
    // Now three present: z = al + be x + ga y through them.
    const RP* t3[3];
    int n3 = 0;
    for (int i = 0; i < 2; ++i)
        for (int j = 0; j < 2; ++j)
            if (c[i][j].ok) t3[n3++] = &c[i][j];
    double A[3][3], b[3], s[3];
    for (int r = 0; r < 3; ++r) {
        A[r][0] = 1;
        A[r][1] = t3[r]->x;
        A[r][2] = t3[r]->y;
        b[r] = t3[r]->z;
    }
    const bool ok = solve3(A, b, s);
    const double tm = (t3[0]->t + t3[1]->t + t3[2]->t) / 3, zm = (t3[0]->z + t3[1]->z + t3[2]->z) / 3;
    for (int i = 0; i < 2; ++i)
        for (int j = 0; j < 2; ++j)
            if (!c[i][j].ok) {
                const double x = cx(i), y = cy(j);
                c[i][j] = RP{x, y, tm, ok ? s[0] + s[1] * x + s[2] * y : zm, true};
            }
}

struct Patch {
    double al = 0, be = 0, ga = 0, de = 0;  // z = al + be x + ga y + de x y (tile coordinates)
};

// Bilinear patch through four points (origin moved to c[0][0], §3.2 common step).
Patch patch_of(const RP c[2][2]) {
    const RP& o = c[0][0];
    const RP* p[3] = {&c[1][0], &c[0][1], &c[1][1]};
    double A[3][3], b[3], s[3] = {0, 0, 0};
    for (int r = 0; r < 3; ++r) {
        const double dx = p[r]->x - o.x, dy = p[r]->y - o.y;
        A[r][0] = dx;
        A[r][1] = dy;
        A[r][2] = dx * dy;
        b[r] = p[r]->z - o.z;
    }
    if (!solve3(A, b, s)) {
        // Degenerate points (e.g. all in one row): drop the xy term, fit a plane
        // to the first two, else a constant.
        double A2[3][3] = {{A[0][0], A[0][1], 0}, {A[1][0], A[1][1], 0}, {0, 0, 1}}, b2[3] = {b[0], b[1], 0};
        if (!solve3(A2, b2, s)) s[0] = s[1] = s[2] = 0;
    }
    // z = o.z + be'(x - ox) + ga'(y - oy) + de'(x - ox)(y - oy), expanded.
    Patch P;
    P.de = s[2];
    P.be = s[0] - s[2] * o.y;
    P.ga = s[1] - s[2] * o.x;
    P.al = o.z - s[0] * o.x - s[1] * o.y + s[2] * o.x * o.y;
    return P;
}

int32_t q32(double v) {
    if (!(v == v)) return 0;
    if (v >= 2147483647.0) return INT32_MAX;
    if (v <= -2147483648.0) return INT32_MIN;
    return int32_t(std::llround(v));
}

}  // namespace

Aham11Codec::Predictor Aham11Codec::fit(const TileContext&, const uint32_t* keys, const std::vector<uint32_t>& idx,
                                        int pred) const {
    Predictor P;
    P.pred = pred;
    if (idx.empty()) return P;
    const bool use_t = pred != PatchXY;
    // Data reduction: bounding box, 2x2(x2) cells, per cell the min- and
    // max-depth samples and their midpoint.
    int32_t x0 = INT32_MAX, x1 = INT32_MIN, y0 = INT32_MAX, y1 = INT32_MIN, t0 = INT32_MAX, t1 = INT32_MIN;
    for (uint32_t i : idx) {
        x0 = std::min(x0, c_.X[i]), x1 = std::max(x1, c_.X[i]);
        y0 = std::min(y0, c_.Y[i]), y1 = std::max(y1, c_.Y[i]);
        t0 = std::min(t0, c_.T[i]), t1 = std::max(t1, c_.T[i]);
    }
    int lo[2][2][2], hi[2][2][2];
    for (int a = 0; a < 8; ++a) (&lo[0][0][0])[a] = (&hi[0][0][0])[a] = -1;
    for (uint32_t i : idx) {
        const int ci = 2 * int64_t(c_.X[i] - x0) > int64_t(x1 - x0);
        const int cj = 2 * int64_t(c_.Y[i] - y0) > int64_t(y1 - y0);
        const int ck = use_t && 2 * int64_t(c_.T[i] - t0) > int64_t(t1 - t0);
        int& l = lo[ci][cj][ck];
        int& h = hi[ci][cj][ck];
        if (l < 0 || keys[i] < keys[l]) l = int(i);
        if (h < 0 || keys[i] > keys[h]) h = int(i);
    }
    RP c[2][2][2];  // [i][j][k]
    bool half[2] = {false, false};
    double tk_lo[2] = {1e30, 1e30}, tk_hi[2] = {-1e30, -1e30};
    for (int i = 0; i < 2; ++i)
        for (int j = 0; j < 2; ++j)
            for (int k = 0; k < 2; ++k) {
                const int l = lo[i][j][k], h = hi[i][j][k];
                if (l < 0) continue;
                RP& r = c[i][j][k];
                r.x = 0.5 * (double(c_.X[l]) + c_.X[h]);
                r.y = 0.5 * (double(c_.Y[l]) + c_.Y[h]);
                r.t = 0.5 * (double(c_.T[l]) + c_.T[h]);
                r.z = 0.5 * (double(keys[l]) + keys[h]);
                r.ok = true;
                half[k] = true;
                tk_lo[k] = std::min(tk_lo[k], r.t);
                tk_hi[k] = std::max(tk_hi[k], r.t);
            }
    // Fill each time half over its xy neighbours (not across t).
    RP h0[2][2], h1[2][2];
    for (int i = 0; i < 2; ++i)
        for (int j = 0; j < 2; ++j) h0[i][j] = c[i][j][0], h1[i][j] = c[i][j][1];
    fill_missing(h0, x0, x1, y0, y1);
    if (half[1]) fill_missing(h1, x0, x1, y0, y1);

    if (pred == PatchXY) {
        const Patch p = patch_of(h0);
        P.q[0] = q32(p.be * (1 << kFracXY));
        P.q[1] = q32(p.ga * (1 << kFracXY));
        P.q[2] = q32(p.de * double(1 << kFracXY2));
    } else if (pred == PlaneXYT) {
        // Four representative points, at least one from each time half.
        const RP& o = h0[0][0];
        const RP pt = half[1] ? h1[0][0] : RP{o.x, o.y, o.t + 1, o.z, true};  // no t extent: d(t) = 0
        const RP* p[3] = {&h0[1][0], &h0[0][1], &pt};
        double A[3][3], b[3], s[3] = {0, 0, 0};
        for (int r = 0; r < 3; ++r) {
            A[r][0] = p[r]->x - o.x;
            A[r][1] = p[r]->y - o.y;
            A[r][2] = p[r]->t - o.t;
            b[r] = p[r]->z - o.z;
        }
        if (!solve3(A, b, s)) s[0] = s[1] = s[2] = 0;
        P.q[0] = q32(s[0] * (1 << kFracXY));
        P.q[1] = q32(s[1] * (1 << kFracXY));
        P.q[2] = q32(s[2] * (1 << kFracT));
    } else {
        // Two patches at t_k = (max + min of the half's r_t) / 2, extrapolated to t = 0 and 1.
        Patch a = patch_of(h0), b = a;
        double ta = 0.5 * (tk_lo[0] + tk_hi[0]), tb = ta;
        if (half[1]) {
            b = patch_of(h1);
            tb = 0.5 * (tk_lo[1] + tk_hi[1]);
        }
        Patch p0 = a, p1 = a;
        if (half[1] && tb > ta) {
            auto at = [&](double T) {
                const double w = (T - ta) / (tb - ta);
                return Patch{a.al + w * (b.al - a.al), a.be + w * (b.be - a.be), a.ga + w * (b.ga - a.ga),
                             a.de + w * (b.de - a.de)};
            };
            p0 = at(0);
            p1 = at(kTScale);
        }
        P.q[0] = q32(p0.be * (1 << kFracXY));
        P.q[1] = q32(p0.ga * (1 << kFracXY));
        P.q[2] = q32(p0.de * double(1 << kFracXY2));
        P.q[3] = q32(p1.al - p0.al);
        P.q[4] = q32(p1.be * (1 << kFracXY));
        P.q[5] = q32(p1.ga * (1 << kFracXY));
        P.q[6] = q32(p1.de * double(1 << kFracXY2));
    }
    return P;
}

// ---------------------------------------------------------------- compress

namespace {

struct LayerFit {
    Aham11Codec::Predictor p;
    uint32_t k = 33;  // residual bits needed (with 2^k - 1 reserved); 33 = does not fit
};

}  // namespace

CompressResult Aham11Codec::compress(const TileContext& ctx, TileSamples& in, uint8_t* out) {
    CompressResult res;
    const uint32_t ns = ctx.n;
    if (!coords(ctx)) return res;
    const uint32_t kmax = key_max(ctx.format);
    keys_.resize(ns);
    // Scratch kept across calls (no allocation per tile once warm).
    std::vector<uint32_t>& all = all_;
    all.clear();
    uint32_t zmin = 0xffffffffu, zmax = 0;
    for (uint32_t i = 0; i < ns; ++i) {
        keys_[i] = depth_key(ctx.format, in.words[i]);
        if (in.words[i] == ctx.clear_word) continue;
        if (keys_[i] > kmax) return res;  // not a word of this format
        all.push_back(i);
        zmin = std::min(zmin, keys_[i]);
        zmax = std::max(zmax, keys_[i]);
    }
    // Clustering (§3.1): bins over [zmin, zmax], split at the longest run of empty bins.
    std::vector<uint32_t>* layer = layer_;
    layer[0].clear();
    layer[1].clear();
    std::vector<uint8_t>& in_layer1 = in_layer1_;
    in_layer1.assign(ns, 0);
    if (!all.empty() && zmax > zmin) {
        const uint64_t span = uint64_t(zmax) - zmin + 1;
        auto bin = [&](uint32_t k) { return uint32_t((uint64_t(k - zmin) * kBins) / span); };
        uint32_t occ = 0;
        for (uint32_t i : all) occ |= 1u << bin(keys_[i]);
        int best_start = -1, best_len = 0;
        for (int b = 0; b < int(kBins);) {
            if (occ >> b & 1u) {
                ++b;
                continue;
            }
            int e = b;
            while (e < int(kBins) && !(occ >> e & 1u)) ++e;
            if (e - b > best_len) best_len = e - b, best_start = b;
            b = e;
        }
        if (best_len > 0) {
            for (uint32_t i : all) {
                const bool up = int(bin(keys_[i])) >= best_start + best_len;
                layer[up].push_back(i);
                in_layer1[i] = up;
            }
        }
    }
    const bool two = !layer[0].empty() && !layer[1].empty();

    // Fit every mode for the whole tile and, if split, for each layer.
    auto evaluate = [&](const std::vector<uint32_t>& idx, int pred) {
        LayerFit f;
        f.p = fit(ctx, keys_.data(), idx, pred);
        int64_t amin = INT64_MAX, amax = INT64_MIN;
        for (uint32_t i : idx) {
            const int64_t off = int64_t(keys_[i]) - f.p.base(c_.X[i], c_.Y[i], c_.T[i]);
            amin = std::min(amin, off);
            amax = std::max(amax, off);
        }
        if (idx.empty()) amin = amax = 0;
        f.p.a = uint32_t(uint64_t(amin));  // mod 2^32; the decoder wraps the same way
        const uint64_t spread = uint64_t(amax - amin);
        f.k = spread >= (uint64_t(1) << 32) - 1 ? 33 : bit_length(spread + 1);  // spread <= 2^k - 2
        return f;
    };
    LayerFit whole[3], lay[2][3];
    for (int p = 0; p < 3; ++p) {
        whole[p] = evaluate(all, p);
        if (two)
            for (int l = 0; l < 2; ++l) lay[l][p] = evaluate(layer[l], p);
    }
    // Eq. 6 over every combination; first best wins (one layer before two, lower modes first).
    const uint32_t max_lines = std::min<uint32_t>(ctx.raw_lines() - 1, 31);
    uint32_t bestN = UINT32_MAX;
    int b0 = -1, b1 = -1;
    for (int p = 0; p < 3; ++p) {
        if (whole[p].k > 32) continue;
        const uint32_t N = lines_eq6(ns, whole[p].k, p, -1);
        if (N < bestN) bestN = N, b0 = p, b1 = -1;
    }
    if (two)
        for (int p = 0; p < 3; ++p)
            for (int q = 0; q < 3; ++q) {
                const uint32_t k = std::max(lay[0][p].k, lay[1][q].k);
                if (k > 32) continue;
                const uint32_t N = lines_eq6(ns, k, p, q);
                if (N < bestN) bestN = N, b0 = p, b1 = q;
            }
    header_ = Aham11Header{};
    header_.set_bounds(all.empty() ? 0 : zmin, all.empty() ? 0 : zmax, ns);
    if (b0 < 0 || bestN > max_lines || ctx.raw_lines() <= 1) return res;

    const uint32_t N = bestN;
    const int k = residual_bits(ns, N, b0, b1);
    const Predictor* pr[2] = {b1 < 0 ? &whole[b0].p : &lay[0][b0].p, b1 < 0 ? nullptr : &lay[1][b1].p};
    BitWriter bw(out, N * kLineBytes);
    for (int l = 0; l < (b1 < 0 ? 1 : 2); ++l) {
        bw.put(pr[l]->a, 32);
        const int nq = pr[l]->pred == PatchXYT ? 7 : 3;
        for (int j = 0; j < nq; ++j) bw.put(uint32_t(pr[l]->q[j]), 32);
    }
    if (b1 >= 0)
        for (uint32_t i = 0; i < ns; ++i) bw.put(in_layer1[i], 1);  // cleared samples: 0
    const uint64_t clear_code = (uint64_t(1) << k) - 1;
    for (uint32_t i = 0; i < ns; ++i) {
        uint64_t r = clear_code;
        if (in.words[i] != ctx.clear_word) {
            const Predictor& P = *pr[b1 < 0 ? 0 : in_layer1[i]];
            // (key - base - a) mod 2^32 is the layer offset minus its minimum: < 2^k - 1.
            r = (uint64_t(int64_t(keys_[i]) - P.base(c_.X[i], c_.Y[i], c_.T[i])) - P.a) & 0xffffffffull;
        }
        bw.put(uint32_t(r), uint32_t(k));
    }
    res.ok = true;
    res.mode = mode_of(b0, b1);
    res.lines = N;
    header_.N = N;
    header_.mode_bits1 = uint32_t(b0 + 1);
    header_.mode_bits2 = uint32_t(b1 + 1);
    return res;
}

// ---------------------------------------------------------------- decompress

bool Aham11Codec::decompress(const TileContext& ctx, const uint8_t* in, uint32_t lines, uint8_t mode,
                             TileSamples& out) {
    out.refs_valid = false;
    const uint32_t ns = ctx.n;
    if (!valid_mode(mode) || mode > 15) return false;
    if (lines == 0 || lines >= ctx.raw_lines() || lines > 31) return false;
    const int p0 = (mode & 3) - 1, p1 = int(mode >> 2) - 1;
    const int k = residual_bits(ns, lines, p0, p1);
    if (k < 1) return false;
    // Eq. 6 gives the fewest lines for k' <= k; a tile the encoder made at N
    // lines has no smaller N' with the same k' fitting, but we need not check
    // that: any N with k >= 1 decodes.
    if (!coords(ctx)) return false;
    const uint32_t kmax = key_max(ctx.format);
    BitReader br(in, lines * kLineBytes);
    Predictor pr[2];
    pr[0].pred = p0;
    pr[1].pred = p1 < 0 ? 0 : p1;
    for (int l = 0; l < (p1 < 0 ? 1 : 2); ++l) {
        pr[l].a = br.get(32);
        const int nq = pr[l].pred == PatchXYT ? 7 : 3;
        for (int j = 0; j < nq; ++j) pr[l].q[j] = int32_t(br.get(32));
    }
    // Layer index bits first, parked in the output words.
    for (uint32_t i = 0; i < ns; ++i) out.words[i] = p1 < 0 ? 0 : br.get(1);
    const uint64_t clear_code = (uint64_t(1) << k) - 1;
    for (uint32_t i = 0; i < ns; ++i) {
        const uint64_t r = br.get(uint32_t(k));
        const uint32_t l = out.words[i];
        if (r == clear_code) {
            if (l != 0) return false;  // the encoder gives cleared samples layer 0
            out.words[i] = ctx.clear_word;
            continue;
        }
        const Predictor& P = pr[l];
        const uint32_t key = uint32_t(uint64_t(P.a) + uint64_t(P.base(c_.X[i], c_.Y[i], c_.T[i])) + r);
        if (key > kmax) return false;
        out.words[i] = key_to_stored(ctx.format, key);
        if (out.words[i] == ctx.clear_word) return false;  // cleared samples use the clear code
    }
    if (br.overrun()) return false;
    if (!br.rest_is_zero()) return false;  // the encoder leaves the padding zero
    return true;
}

}  // namespace stochz
