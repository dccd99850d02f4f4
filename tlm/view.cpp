#include "tlm/view.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <unordered_map>
#include <vector>

#include <nlohmann/json.hpp>
#include <stb_image_write.h>

#include "rtl_models/depth_format.h"
#include "rtl_models/errors.h"
#include "tlm/config.h"
#include "tlm/record.h"

namespace stochz {

// The viewer's page, script and style (viewer/), embedded at build time
// (viewer/embed.cmake -> viewer_assets.cpp).
struct ViewerAsset {
    const char* name;
    const unsigned char* data;
    size_t size;
};
extern const ViewerAsset kViewerAssets[];
extern const size_t kViewerAssetCount;

namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using rec::CacheKind;

constexpr int kChunkTiles = 8;  // history blocks of 8 x 8 screen tiles
constexpr double kNone = -1.0;   // "no time" in the viewer's f64 time columns

std::string asset(const std::string& name) {
    for (size_t i = 0; i < kViewerAssetCount; ++i)
        if (name == kViewerAssets[i].name)
            return std::string(reinterpret_cast<const char*>(kViewerAssets[i].data), kViewerAssets[i].size);
    throw std::logic_error("viewer asset " + name + " not embedded");
}

std::string base64(const std::string& in) {
    static const char* T = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    const size_t n = in.size();
    std::string out((n + 2) / 3 * 4, '=');
    const auto* p = reinterpret_cast<const uint8_t*>(in.data());
    char* o = out.data();
    size_t i = 0;
    for (; i + 2 < n; i += 3, o += 4) {
        const uint32_t v = uint32_t(p[i]) << 16 | uint32_t(p[i + 1]) << 8 | p[i + 2];
        o[0] = T[v >> 18];
        o[1] = T[(v >> 12) & 63];
        o[2] = T[(v >> 6) & 63];
        o[3] = T[v & 63];
    }
    if (i < n) {
        uint32_t v = uint32_t(p[i]) << 16;
        if (i + 1 < n) v |= uint32_t(p[i + 1]) << 8;
        o[0] = T[v >> 18];
        o[1] = T[(v >> 12) & 63];
        if (i + 1 < n) o[2] = T[(v >> 6) & 63];
    }
    return out;
}

template <class T> const char* type_name();
template <> const char* type_name<uint8_t>() { return "u8"; }
template <> const char* type_name<uint16_t>() { return "u16"; }
template <> const char* type_name<uint32_t>() { return "u32"; }
template <> const char* type_name<float>() { return "f32"; }
template <> const char* type_name<double>() { return "f64"; }

// Typed arrays of one data file: the page makes a typed-array view of each
// (offsets 8-byte aligned; little-endian, as the machines that run browsers).
struct Blob {
    json arrays = json::array();
    std::string bin;
    template <class T>
    void add(const std::string& name, const std::vector<T>& v) {
        while (bin.size() % 8) bin.push_back('\0');
        arrays.push_back({{"name", name}, {"type", type_name<T>()}, {"offset", bin.size()}, {"count", v.size()}});
        bin.append(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
    }
};

void write_text(const fs::path& p, const std::string& s) {
    std::ofstream f(p, std::ios::binary);
    f.write(s.data(), std::streamsize(s.size()));
    if (!f) throw std::runtime_error("cannot write " + p.string());
}

// A data file is a script that hands its arrays to the page (file:// pages may
// load scripts, not fetch files).
void write_data(const fs::path& dir, const std::string& run, const std::string& name, const json& meta, const Blob& b) {
    std::string s = "stochzData(" + json(run).dump() + "," + json(name).dump() + "," + meta.dump() + "," +
                    b.arrays.dump() + ",\"" + base64(b.bin) + "\");\n";
    write_text(dir / (name + ".js"), s);
}

double t64(uint64_t v) { return v == rec::kNone64 ? kNone : double(v); }

std::string read_file(const fs::path& p) {
    std::ifstream f(p, std::ios::binary);
    if (!f) throw input_error(p.string(), "", "cannot read (is this a stochz run --record output directory?)");
    return std::string((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
}

struct Run {
    std::string id, dir, label;
    RecordLog log;
    json stats;
    std::vector<uint32_t> depth;
    int W = 0, H = 0, spp = 0, tw = 0, th = 0, n = 0, groups = 0, tiles_x = 0, tiles_y = 0, screen = 0, tiles = 0;
    uint64_t tile_bytes = 0, depth_base = 0, hiz_base = 0, tt_base = 0, hiz_bpt = 8, frame_end = 0;
    uint32_t line_bytes[3] = {64, 64, 64};
    std::vector<int> members;
    DepthFormat fmt = DepthFormat::Unorm24;

    // Tile indices [first, last] whose bytes meet [addr, addr + bytes); false if none.
    bool tile_range(uint64_t addr, uint64_t bytes, uint32_t& first, uint32_t& last) const {
        uint64_t base, per;
        if (addr >= tt_base) base = tt_base, per = 4;
        else if (addr >= hiz_base) base = hiz_base, per = hiz_bpt;
        else base = depth_base, per = tile_bytes;
        const uint64_t a = (addr - base) / per, b = (addr + bytes - 1 - base) / per;
        if (a >= uint64_t(tiles)) return false;
        first = uint32_t(a);
        last = uint32_t(std::min<uint64_t>(b, uint64_t(tiles - 1)));
        return true;
    }
    int chunks_x() const { return (tiles_x + kChunkTiles - 1) / kChunkTiles; }
    int chunk_of(uint32_t tile) const {
        const int s = int(tile % uint32_t(screen));
        return (s / tiles_x / kChunkTiles) * chunks_x() + (s % tiles_x) / kChunkTiles;
    }
    int chunks() const { return chunks_x() * ((tiles_y + kChunkTiles - 1) / kChunkTiles); }
};

void load_run(Run& r) {
    const fs::path d(r.dir);
    if (!fs::is_directory(d)) throw input_error(r.dir, "", "not a directory (expected a stochz run --record output)");
    const fs::path rp = d / "record.bin";
    if (!fs::exists(rp)) throw input_error(rp.string(), "", "missing: run `stochz run --record --out " + r.dir + "` first");
    r.log = RecordLog::read(rp.string());
    try {
        const json& f = r.log.frame();
        r.W = f.at("width");
        r.H = f.at("height");
        r.spp = f.at("spp");
        const json& t = f.at("tile");
        r.tw = t.at("width");
        r.th = t.at("height");
        r.n = t.at("samples_per_pixel");
        r.groups = t.at("groups");
        r.tiles_x = t.at("tiles_x");
        r.tiles_y = t.at("tiles_y");
        r.tiles = t.at("tile_count");
        r.tile_bytes = t.at("bytes");
        r.members = t.at("members").get<std::vector<int>>();
        r.screen = r.tiles_x * r.tiles_y;
        const json& m = f.at("memory_map");
        r.depth_base = m.at("depth_base");
        r.hiz_base = m.at("hiz_base");
        r.tt_base = m.at("tile_table_base");
        r.hiz_bpt = m.at("hiz_bytes_per_tile");
        for (int i = 0; i < 3; ++i) r.line_bytes[i] = f.at("caches").at(i).at("line_bytes");
        r.frame_end = f.at("frame_end");
        if (!parse_format(f.at("depth_format").get<std::string>(), r.fmt)) throw input_error(rp.string(), "frame.depth_format", "unknown");
    } catch (const json::exception& e) {
        throw input_error(rp.string(), "frame", std::string("malformed: ") + e.what());
    }
    if (r.screen * r.groups != r.tiles || r.tile_bytes == 0 || r.hiz_bpt == 0 || int(r.members.size()) != r.spp)
        throw input_error(rp.string(), "frame.tile", "inconsistent tile geometry");
    const fs::path dp = d / "depth.bin";
    const std::string db = read_file(dp);
    if (db.size() != size_t(r.W) * r.H * r.spp * 4)
        throw input_error(dp.string(), "", "size does not match the record's frame (" + std::to_string(r.W) + "x" +
                                              std::to_string(r.H) + " x " + std::to_string(r.spp) + " words)");
    r.depth.resize(db.size() / 4);
    std::memcpy(r.depth.data(), db.data(), db.size());
    if (fs::exists(d / "stats.json")) r.stats = read_json_file((d / "stats.json").string());
    const json& c = r.log.frame().at("config");
    auto get = [&](const char* a, const char* b, const char* k) -> std::string {
        try { return c.at(a).at(b).at(k).dump(); } catch (...) { return "?"; }
    };
    std::string codec = "?";
    try { codec = c.at("codec").at("name").get<std::string>() + " " + c.at("codec").at("placement").get<std::string>(); } catch (...) {}
    std::string hiz = "?";
    try { hiz = c.at("hiz").at("algorithm").get<std::string>(); } catch (...) {}
    r.label = fs::path(r.dir).lexically_normal().filename().string() + ": " + r.log.frame().value("scene", std::string("?")) +
              ", codec " + codec + ", HiZ " + hiz + ", depth cache " + get("cache", "depth", "size_kb") + " kB";
}

// ---- the summary: overlays, depth image, bandwidth ---------------------------------

void png_sink(void* ctx, void* data, int size) { static_cast<std::string*>(ctx)->append(static_cast<const char*>(data), size_t(size)); }

std::string depth_png(const Run& r) {
    const uint32_t clearw = clear_word(r.fmt);
    std::vector<double> d(size_t(r.W) * r.H, -1.0);
    double lo = 1.0, hi = 0.0;
    for (size_t p = 0; p < d.size(); ++p) {
        double sum = 0;
        int k = 0;
        for (int i = 0; i < r.spp; ++i) {
            const uint32_t w = r.depth[p * size_t(r.spp) + size_t(i)];
            if (w == clearw) continue;
            sum += decode_depth(r.fmt, w);
            ++k;
        }
        if (k) {
            d[p] = sum / k;
            lo = std::min(lo, d[p]);
            hi = std::max(hi, d[p]);
        }
    }
    std::vector<uint8_t> g(d.size());
    for (size_t p = 0; p < d.size(); ++p)
        g[p] = d[p] < 0 ? 24 : uint8_t(255.0 * (1.0 - 0.85 * (hi > lo ? (d[p] - lo) / (hi - lo) : 0.0)));  // near is bright
    std::string png;
    stbi_write_png_to_func(png_sink, &png, r.W, r.H, 1, g.data(), r.W);
    return "data:image/png;base64," + base64(png);
}

double nice_bin(double frame_ps) {
    const double target = std::max(1000.0, frame_ps / 800.0);  // about 800 bins, at least 1 ns
    double p = std::pow(10.0, std::floor(std::log10(target)));
    for (double m : {1.0, 2.0, 5.0, 10.0})
        if (m * p >= target) return m * p;
    return 10 * p;
}

void write_summary(const Run& r, const fs::path& dir, const json& extra) {
    const RecordLog& L = r.log;
    const uint64_t nt = L.rows("tile");
    const uint32_t* tile = L.col<uint32_t>("tile", "tile");
    const uint8_t* dec = L.col<uint8_t>("tile", "decision");
    const uint16_t* tested = L.col<uint16_t>("tile", "tested");
    const uint16_t* written = L.col<uint16_t>("tile", "written");
    const uint64_t* zdone = L.col<uint64_t>("tile", "z_done");
    const size_t S = size_t(r.screen);
    const float nan = std::numeric_limits<float>::quiet_NaN();
    std::vector<float> culls(S, 0), test(S, 0), last(S, nan), acc(S, 0), bytes(S, 0), stored(S, nan), mode(S, nan),
        cerr(S, nan);
    for (uint64_t i = 0; i < nt; ++i) {
        const size_t s = tile[i] % S;
        acc[s] += 1;
        culls[s] += dec[i] == uint8_t(CoarseDecision::Cull);
        test[s] += tested[i];
        if (written[i] && zdone[i] != rec::kNone64) {
            const float us = float(double(zdone[i]) * 1e-6);
            last[s] = std::isnan(last[s]) ? us : std::max(last[s], us);
        }
    }
    // Bus bytes on each tile's depth lines, and the bandwidth curve per stream.
    const uint64_t nb = L.rows("bus");
    const uint8_t* stream = L.col<uint8_t>("bus", "stream");
    const uint16_t* bb = L.col<uint16_t>("bus", "bytes");
    const uint64_t* addr = L.col<uint64_t>("bus", "addr");
    const uint64_t* start = L.col<uint64_t>("bus", "start");
    const double bin = nice_bin(double(std::max<uint64_t>(r.frame_end, 1)));
    const size_t nbins = size_t(std::ceil(double(std::max<uint64_t>(r.frame_end, 1)) / bin)) + 1;
    std::vector<double> bw(3 * nbins, 0.0);
    for (uint64_t i = 0; i < nb; ++i) {
        bw[size_t(stream[i] % 3) * nbins + std::min(nbins - 1, size_t(double(start[i]) / bin))] += bb[i];
        uint32_t a, b;
        if (stream[i] == 0 && r.tile_range(addr[i], bb[i], a, b))
            for (uint32_t t = a; t <= b; ++t) bytes[t % S] += bb[i];
    }
    // End-of-frame state (the `final` table): stored bytes, mode, coarse-bound error.
    const uint8_t* fmode = L.col<uint8_t>("final", "mode");
    const uint32_t* fstored = L.col<uint32_t>("final", "stored_bytes");
    const uint32_t* fcmax = L.col<uint32_t>("final", "coarse_max");
    const uint64_t nf = std::min<uint64_t>(L.rows("final"), uint64_t(r.tiles));
    const uint32_t clear_key = depth_key(r.fmt, clear_word(r.fmt));
    for (uint64_t t = 0; t < nf; ++t) {
        const size_t s = t % S;
        const int g = int(t / S), tx = int(s % size_t(r.tiles_x)), ty = int(s / size_t(r.tiles_x));
        if (fmode[t] != rec::kModeClear) stored[s] = (std::isnan(stored[s]) ? 0.f : stored[s]) + float(fstored[t]) / float(r.tile_bytes * uint64_t(r.groups));
        if (g == 0) mode[s] = fmode[t] == rec::kModeClear ? nan : float(fmode[t]);
        uint32_t exact = 0;
        for (int y = ty * r.th; y < std::min(r.H, (ty + 1) * r.th); ++y)
            for (int x = tx * r.tw; x < std::min(r.W, (tx + 1) * r.tw); ++x)
                for (int j = 0; j < r.n; ++j)
                    exact = std::max(exact, depth_key(r.fmt, r.depth[(size_t(y) * r.W + x) * r.spp + size_t(r.members[size_t(g * r.n + j)])]));
        const uint32_t coarse = std::min(fcmax[t], clear_key);
        const double e = coarse > exact ? decode_depth(r.fmt, key_to_stored(r.fmt, coarse)) - decode_depth(r.fmt, key_to_stored(r.fmt, exact)) : 0.0;
        cerr[s] = std::isnan(cerr[s]) ? float(std::fabs(e)) : std::max(cerr[s], float(std::fabs(e)));
    }
    Blob b;
    b.add("stored", stored);
    b.add("mode", mode);
    b.add("culls", culls);
    b.add("coarse_error", cerr);
    b.add("tested", test);
    b.add("last_write", last);
    b.add("accesses", acc);
    b.add("bytes", bytes);
    b.add("bandwidth", bw);
    json meta = extra;
    meta["label"] = r.label;
    meta["frame"] = L.frame();
    meta["frame"].erase("config");
    meta["config"] = L.frame().at("config");
    meta["enums"] = L.footer.at("enums");
    meta["time_unit_ps"] = L.footer.at("time_unit_ps");
    meta["rows"] = json::object();
    for (const auto& [name, t] : L.tables) meta["rows"][name] = t.rows;
    meta["bandwidth"] = {{"bin_ps", bin}, {"bins", nbins}, {"streams", {"depth", "hiz", "tile_table"}}};
    meta["depth_png"] = depth_png(r);
    meta["chunk_tiles"] = kChunkTiles;
    meta["chunks_x"] = r.chunks_x();
    if (r.stats.is_object()) {
        json s;
        for (const char* k : {"frame", "hiz", "ztest", "cache", "codec"})
            if (r.stats.contains(k)) s[k] = r.stats[k];
        if (r.stats.contains("memory")) s["memory"] = {{"bytes", r.stats["memory"].value("bytes", json::object())},
                                                      {"transactions", r.stats["memory"].value("transactions", 0)}};
        meta["stats"] = s;
    }
    write_data(dir, r.id, "summary", meta, b);
}

// ---- cache residency by time segment -----------------------------------------------

// A line of one cache is resident over [enter, leave): from its fill's
// completion (an allocation without fetch: its time) to the eviction or drop
// that removed it (never: +inf). docs/VIEWER.md, "Resident lines".
json write_residency(const Run& r, const fs::path& dir) {
    const RecordLog& L = r.log;
    const uint64_t nc = L.rows("cache");
    const uint8_t* cc = L.col<uint8_t>("cache", "cache");
    const uint8_t* kind = L.col<uint8_t>("cache", "kind");
    const uint32_t* line = L.col<uint32_t>("cache", "addr64");
    const uint64_t* time = L.col<uint64_t>("cache", "time");
    const uint64_t* done = L.col<uint64_t>("cache", "done");
    struct Iv { uint32_t line; uint8_t cache; uint64_t enter, leave; };
    std::vector<Iv> iv;
    std::unordered_map<uint64_t, uint64_t> open[3];  // line -> enter
    auto close = [&](int c, uint32_t l, uint64_t at) {
        auto it = open[c].find(l);
        if (it == open[c].end()) return;
        if (at > it->second) iv.push_back({l, uint8_t(c), it->second, at});
        open[c].erase(it);
    };
    for (uint64_t i = 0; i < nc; ++i) {
        const int c = cc[i] % 3;
        const auto k = CacheKind(kind[i] & 0x3f);
        if (k == CacheKind::Fill || k == CacheKind::Alloc) {
            close(c, line[i], time[i]);
            open[c][line[i]] = done[i];
        } else if (k == CacheKind::Evict || k == CacheKind::Drop) {
            close(c, line[i], time[i]);
        }
    }
    const uint64_t kInf = std::numeric_limits<uint64_t>::max();
    for (int c = 0; c < 3; ++c)
        for (auto& [l, e] : open[c]) iv.push_back({uint32_t(l), uint8_t(c), e, kInf});
    const uint64_t span = std::max<uint64_t>(r.frame_end, 1) + 1;
    const uint64_t nseg = std::clamp<uint64_t>((2 * iv.size()) / 6000 + 1, 1, 2048);
    const uint64_t W = (span + nseg - 1) / nseg;
    struct Seg { std::vector<uint32_t> sl; std::vector<uint8_t> sc; std::vector<double> et; std::vector<uint32_t> el; std::vector<uint8_t> ec, es; };
    std::vector<Seg> seg(nseg);
    auto event = [&](uint64_t k, const Iv& v, uint64_t t, bool enter) {
        Seg& s = seg[k];
        s.et.push_back(double(t));
        s.el.push_back(v.line);
        s.ec.push_back(v.cache);
        s.es.push_back(enter ? 1 : 0);
    };
    for (const Iv& v : iv) {
        const uint64_t ks = std::min(nseg - 1, v.enter / W);
        const uint64_t kl = v.leave == kInf ? nseg : std::min(nseg, v.leave / W);
        if (v.enter % W == 0 && v.enter / W < nseg) { seg[ks].sl.push_back(v.line); seg[ks].sc.push_back(v.cache); }
        else event(ks, v, v.enter, true);
        for (uint64_t k = ks + 1; k < std::min(kl + 1, nseg); ++k) {
            if (k == kl && v.leave <= k * W) break;  // gone by the segment's start
            seg[k].sl.push_back(v.line);
            seg[k].sc.push_back(v.cache);
        }
        if (v.leave != kInf && kl < nseg && v.leave > kl * W) event(kl, v, v.leave, false);
    }
    for (uint64_t k = 0; k < nseg; ++k) {
        Seg& s = seg[k];
        std::vector<size_t> o(s.et.size());
        for (size_t i = 0; i < o.size(); ++i) o[i] = i;
        std::stable_sort(o.begin(), o.end(), [&](size_t a, size_t b) { return s.et[a] < s.et[b]; });
        Seg t;
        for (size_t i : o) { t.et.push_back(s.et[i]); t.el.push_back(s.el[i]); t.ec.push_back(s.ec[i]); t.es.push_back(s.es[i]); }
        Blob b;
        b.add("snap_line", s.sl);
        b.add("snap_cache", s.sc);
        b.add("time", t.et);
        b.add("line", t.el);
        b.add("cache", t.ec);
        b.add("enter", t.es);
        char name[32];
        std::snprintf(name, sizeof name, "res_%04u", unsigned(k));
        write_data(dir, r.id, name, {{"segment", k}, {"start_ps", double(k * W)}, {"end_ps", double((k + 1) * W)}}, b);
    }
    return {{"segments", nseg}, {"segment_ps", double(W)}, {"intervals", iv.size()}};
}

// ---- tile histories, by block of screen tiles -----------------------------------------

template <class T>
std::vector<T> gather(const T* col, const std::vector<uint32_t>& rows) {
    std::vector<T> v(rows.size());
    for (size_t i = 0; i < rows.size(); ++i) v[i] = col[rows[i]];
    return v;
}
std::vector<double> gather_t(const uint64_t* col, const std::vector<uint32_t>& rows) {
    std::vector<double> v(rows.size());
    for (size_t i = 0; i < rows.size(); ++i) v[i] = t64(col[rows[i]]);
    return v;
}

void write_histories(const Run& r, const fs::path& dir) {
    const RecordLog& L = r.log;
    const int nch = r.chunks();
    enum { T_TILE, T_CACHE, T_BUS, T_FB, T_CODEC, T_N };
    std::vector<std::vector<uint32_t>> rows[T_N];
    for (auto& v : rows) v.resize(size_t(nch));
    auto by_tile = [&](int t, const char* table, const char* col) {
        const uint32_t* tile = L.col<uint32_t>(table, col);
        for (uint64_t i = 0, n = L.rows(table); i < n; ++i) rows[t][size_t(r.chunk_of(tile[i]))].push_back(uint32_t(i));
    };
    by_tile(T_TILE, "tile", "tile");
    by_tile(T_FB, "feedback", "tile");
    by_tile(T_CODEC, "codec", "tile");
    // Cache lines and bus transactions belong to every tile whose bytes they hold.
    int seen[64];
    auto by_range = [&](int t, uint32_t row, uint64_t addr, uint64_t bytes) {
        uint32_t a, b;
        if (!r.tile_range(addr, bytes, a, b)) return;
        int ns = 0;
        for (uint32_t k = a; k <= b; ++k) {
            const int c = r.chunk_of(k);
            bool dup = false;
            for (int j = 0; j < ns; ++j) dup = dup || seen[j] == c;
            if (dup) continue;
            if (ns < 64) seen[ns++] = c;
            rows[t][size_t(c)].push_back(row);
        }
    };
    {
        const uint8_t* cc = L.col<uint8_t>("cache", "cache");
        const uint32_t* line = L.col<uint32_t>("cache", "addr64");
        for (uint64_t i = 0, n = L.rows("cache"); i < n; ++i) by_range(T_CACHE, uint32_t(i), uint64_t(line[i]) * 64, r.line_bytes[cc[i] % 3]);
        const uint64_t* addr = L.col<uint64_t>("bus", "addr");
        const uint16_t* bytes = L.col<uint16_t>("bus", "bytes");
        for (uint64_t i = 0, n = L.rows("bus"); i < n; ++i) by_range(T_BUS, uint32_t(i), addr[i], bytes[i]);
    }
    const uint64_t* sbegin = L.col<uint64_t>("tile", "samples_begin");
    const uint16_t* scount = L.col<uint16_t>("tile", "samples_count");
    const uint16_t* sindex = L.col<uint16_t>("samples", "index");
    const uint32_t* sword = L.col<uint32_t>("samples", "word");
    for (int c = 0; c < nch; ++c) {
        Blob b;
        const auto& tr = rows[T_TILE][size_t(c)];
        b.add("tile.row", tr);
        for (const char* k : {"tile", "triangle", "draw", "tri_zmin", "tri_zmax", "coarse_before_min", "coarse_before_max",
                              "coarse_after_min", "coarse_after_max", "stored_bytes"})
            b.add(std::string("tile.") + k, gather(L.col<uint32_t>("tile", k), tr));
        for (const char* k : {"covered", "tested", "passed", "written", "lines_before", "lines_after", "samples_count"})
            b.add(std::string("tile.") + k, gather(L.col<uint16_t>("tile", k), tr));
        for (const char* k : {"decision", "mode_before", "mode_after", "flags"}) b.add(std::string("tile.") + k, gather(L.col<uint8_t>("tile", k), tr));
        for (const char* k : {"hiz_start", "hiz_done", "z_issue", "z_done"}) b.add(std::string("tile.") + k, gather_t(L.col<uint64_t>("tile", k), tr));
        std::vector<uint32_t> soff(tr.size());
        std::vector<uint16_t> sidx;
        std::vector<uint32_t> sw;
        for (size_t i = 0; i < tr.size(); ++i) {
            soff[i] = uint32_t(sidx.size());
            for (uint64_t s = sbegin[tr[i]], e = s + scount[tr[i]]; s < e; ++s) {
                sidx.push_back(sindex[s]);
                sw.push_back(sword[s]);
            }
        }
        b.add("tile.samples_offset", soff);
        b.add("samples.index", sidx);
        b.add("samples.word", sw);
        const auto& cr = rows[T_CACHE][size_t(c)];
        b.add("cache.row", cr);
        b.add("cache.cache", gather(L.col<uint8_t>("cache", "cache"), cr));
        b.add("cache.kind", gather(L.col<uint8_t>("cache", "kind"), cr));
        b.add("cache.addr64", gather(L.col<uint32_t>("cache", "addr64"), cr));
        b.add("cache.access", gather(L.col<uint32_t>("cache", "access"), cr));
        b.add("cache.time", gather_t(L.col<uint64_t>("cache", "time"), cr));
        b.add("cache.done", gather_t(L.col<uint64_t>("cache", "done"), cr));
        const auto& br = rows[T_BUS][size_t(c)];
        b.add("bus.row", br);
        b.add("bus.stream", gather(L.col<uint8_t>("bus", "stream"), br));
        b.add("bus.write", gather(L.col<uint8_t>("bus", "write"), br));
        b.add("bus.bytes", gather(L.col<uint16_t>("bus", "bytes"), br));
        for (const char* k : {"addr", "arrival", "start", "done"}) b.add(std::string("bus.") + k, gather_t(L.col<uint64_t>("bus", k), br));
        const auto& fr = rows[T_FB][size_t(c)];
        b.add("feedback.row", fr);
        b.add("feedback.kind", gather(L.col<uint8_t>("feedback", "kind"), fr));
        for (const char* k : {"tile", "triangle", "zmin", "zmax", "coarse_before_min", "coarse_before_max", "coarse_after_min",
                              "coarse_after_max", "access"})
            b.add(std::string("feedback.") + k, gather(L.col<uint32_t>("feedback", k), fr));
        for (const char* k : {"time", "arrives"}) b.add(std::string("feedback.") + k, gather_t(L.col<uint64_t>("feedback", k), fr));
        const auto& kr = rows[T_CODEC][size_t(c)];
        b.add("codec.row", kr);
        for (const char* k : {"kind", "ok", "mode_before", "mode_after"}) b.add(std::string("codec.") + k, gather(L.col<uint8_t>("codec", k), kr));
        for (const char* k : {"lines_before", "lines_after"}) b.add(std::string("codec.") + k, gather(L.col<uint16_t>("codec", k), kr));
        for (const char* k : {"tile", "access"}) b.add(std::string("codec.") + k, gather(L.col<uint32_t>("codec", k), kr));
        for (const char* k : {"time", "done"}) b.add(std::string("codec.") + k, gather_t(L.col<uint64_t>("codec", k), kr));
        char name[32];
        std::snprintf(name, sizeof name, "hist_%04d", c);
        write_data(dir, r.id, name, {{"chunk", c}}, b);
    }
}

void write_run(Run& r, const fs::path& view) {
    const fs::path dir = view / "data" / r.id;
    fs::create_directories(dir);
    const json res = write_residency(r, dir);
    write_histories(r, dir);
    write_summary(r, dir, {{"residency", res}});
}

std::string page(const std::vector<Run>& runs) {
    std::string html = asset("index.html");
    json cfg = json::array();
    for (const Run& r : runs) cfg.push_back({{"id", r.id}, {"label", r.label}, {"dir", "data/" + r.id}});
    const std::string marker = "<!--STOCHZ_RUNS-->";
    const size_t at = html.find(marker);
    if (at == std::string::npos) throw std::logic_error("viewer/index.html lacks " + marker);
    std::string runs_js = cfg.dump();
    // Inside a <script>: no "</" may close it early.
    for (size_t p = 0; (p = runs_js.find("</", p)) != std::string::npos; p += 3) runs_js.replace(p, 2, "<\\/");
    html.replace(at, marker.size(), "<script>window.STOCHZ_RUNS = " + runs_js + ";</script>");
    return html;
}

}  // namespace

std::string write_view(const ViewArgs& a) {
    std::vector<Run> runs(a.compare.empty() ? 1 : 2);
    runs[0].id = "a";
    runs[0].dir = a.dir;
    if (runs.size() > 1) {
        runs[1].id = "b";
        runs[1].dir = a.compare;
    }
    for (Run& r : runs) load_run(r);
    if (runs.size() > 1) {
        const Run &x = runs[0], &y = runs[1];
        if (x.W != y.W || x.H != y.H || x.tw != y.tw || x.th != y.th || x.n != y.n || x.groups != y.groups)
            throw input_error(a.compare + "/record.bin", "frame.tile",
                              "a different frame or tile grid than " + a.dir + " (" + std::to_string(y.W) + "x" +
                                  std::to_string(y.H) + ", " + std::to_string(y.tw) + "x" + std::to_string(y.th) + "x" +
                                  std::to_string(y.n) + " tiles vs " + std::to_string(x.W) + "x" + std::to_string(x.H) +
                                  ", " + std::to_string(x.tw) + "x" + std::to_string(x.th) + "x" + std::to_string(x.n) +
                                  "): --compare needs the same grid");
    }
    const fs::path out = fs::path(a.dir) / "view";
    const fs::path staging = fs::path(a.dir) / ("view.partial-" + std::to_string(::getpid()));
    fs::remove_all(staging);
    try {
        fs::create_directories(staging);
        for (Run& r : runs) {
            write_run(r, staging);
            r.log = RecordLog{};  // free the columns before the next run's
        }
        write_text(staging / "index.html", page(runs));
        for (const char* f : {"viewer.js", "viewer.css"}) write_text(staging / f, asset(f));
        fs::remove_all(out);
        fs::rename(staging, out);
    } catch (...) {
        std::error_code ec;
        fs::remove_all(staging, ec);
        throw;
    }
    return (out / "index.html").string();
}

// ---- --serve ---------------------------------------------------------------------------

namespace {
const char* mime(const fs::path& p) {
    const std::string e = p.extension().string();
    if (e == ".html") return "text/html; charset=utf-8";
    if (e == ".js") return "text/javascript; charset=utf-8";
    if (e == ".css") return "text/css; charset=utf-8";
    if (e == ".png") return "image/png";
    return "application/octet-stream";
}
void send_all(int fd, const std::string& s) {
    size_t off = 0;
    while (off < s.size()) {
        const ssize_t k = ::send(fd, s.data() + off, s.size() - off, MSG_NOSIGNAL);
        if (k <= 0) return;
        off += size_t(k);
    }
}
}  // namespace

void serve_directory(const std::string& root_dir, int port) {
    const fs::path root = fs::canonical(root_dir);
    const int s = ::socket(AF_INET, SOCK_STREAM, 0);
    if (s < 0) throw std::runtime_error("--serve: cannot open a socket");
    int one = 1;
    ::setsockopt(s, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
    sockaddr_in sa{};
    sa.sin_family = AF_INET;
    sa.sin_addr.s_addr = htonl(INADDR_LOOPBACK);  // localhost only
    int p = port ? port : 8000;
    for (;; ++p) {
        sa.sin_port = htons(uint16_t(p));
        if (::bind(s, reinterpret_cast<sockaddr*>(&sa), sizeof sa) == 0) break;
        if (port || p >= 8100) {
            ::close(s);
            throw input_error("command line", "--port", "cannot listen on 127.0.0.1:" + std::to_string(p));
        }
    }
    if (::listen(s, 16) != 0) throw std::runtime_error("--serve: cannot listen");
    std::cout << "serving " << root.string() << " on http://127.0.0.1:" << p << "/ (Ctrl-C to stop)" << std::endl;
    for (;;) {
        const int c = ::accept(s, nullptr, nullptr);
        if (c < 0) continue;
        std::string req;
        char buf[4096];
        while (req.find("\r\n\r\n") == std::string::npos && req.size() < 65536) {
            const ssize_t k = ::recv(c, buf, sizeof buf, 0);
            if (k <= 0) break;
            req.append(buf, size_t(k));
        }
        std::string path;
        if (req.rfind("GET ", 0) == 0) path = req.substr(4, req.find(' ', 4) - 4);
        path = path.substr(0, path.find('?'));
        if (path.empty() || path.back() == '/') path += "index.html";
        const fs::path f = (root / fs::path(path).relative_path()).lexically_normal();
        const std::string fs_ = f.string(), rs = root.string() + "/";
        std::error_code ec;
        if (path.find("..") == std::string::npos && fs_.rfind(rs, 0) == 0 && fs::is_regular_file(f, ec)) {
            std::ifstream in(f, std::ios::binary);
            const std::string body((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
            send_all(c, "HTTP/1.0 200 OK\r\nContent-Type: " + std::string(mime(f)) + "\r\nContent-Length: " +
                            std::to_string(body.size()) + "\r\nCache-Control: no-store\r\nConnection: close\r\n\r\n" + body);
        } else {
            send_all(c, "HTTP/1.0 404 Not Found\r\nContent-Type: text/plain\r\nContent-Length: 10\r\nConnection: close\r\n\r\nnot found\n");
        }
        ::close(c);
    }
}

}  // namespace stochz
