// The capture file format (docs/CAPTURE.md): one file per link, a JSON
// header, a binary context, then one record per transaction, closed by a
// record count and a CRC-32. This header holds the byte-level pieces (varint
// encoder and decoder, CRC, the file writer and reader) and the field lists
// of every payload, written once as visitor descriptions so that encoding,
// decoding and the field-by-field comparison of replay (tlm/replay.h) can
// never disagree on what a field is.
#pragma once
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <memory>
#include <string>
#include <type_traits>
#include <vector>

#include <nlohmann/json.hpp>

#include "rtl_models/codec.h"
#include "rtl_models/depth_function.h"
#include "rtl_models/raster_core.h"
#include "rtl_models/render_state.h"
#include "rtl_models/tile_table.h"

namespace stochz::capfmt {

constexpr char kMagic[8] = {'S', 'T', 'Z', 'C', 'A', 'P', '\r', '\n'};
constexpr uint32_t kVersion = 2;  // 2: depth functions carry their expansion point
constexpr const char* kExtension = ".stzcap";

using Bytes = std::vector<uint8_t>;

// Record operations (byte 0 of a record).
enum class Op : uint8_t {
    Transport = 0,      // b_transport
    Debug = 1,          // transport_dbg
    Setup = 2,          // a tile link's triangle setup for the records that follow (not a transaction)
    Flush = 3,          // top -> cache: flush(at)
    Finish = 4,         // top -> bus: finish()
    WriteTiming = 5,    // bus -> memory: a posted write's DRAM timing (addr, at)
    Drop = 6,           // codec -> depth cache: drop(addr)
    Evict = 7,          // depth cache -> depth unit: capacity eviction (addr, bytes, at)
    Load = 8,           // depth unit -> codec (pre-cache): load a compressed tile
    Store = 9,          // depth unit -> codec (pre-cache): compress and store a tile
    BeginTile = 10,     // depth unit -> codec: begin_tile(tile)
    EndTile = 11,       // depth unit -> codec: end_tile()
    MergeFunction = 12, // depth unit -> codec (post-cache function codec)
};
constexpr int kOps = 13;
const char* op_name(Op op);

// Unsigned LEB128 and zigzag varints, little-endian floats.
struct Enc {
    Bytes& b;
    void u(uint64_t v) {
        while (v >= 0x80) { b.push_back(uint8_t(v) | 0x80); v >>= 7; }
        b.push_back(uint8_t(v));
    }
    void s(int64_t v) { u((uint64_t(v) << 1) ^ uint64_t(v >> 63)); }
    void raw(const void* p, size_t n) { const uint8_t* q = static_cast<const uint8_t*>(p); b.insert(b.end(), q, q + n); }
    void f32(float v) { raw(&v, 4); }
    void f64(double v) { raw(&v, 8); }
    void blob(const void* p, size_t n) { u(n); raw(p, n); }
    void str(const std::string& s) { blob(s.data(), s.size()); }
};

// Thrown on bytes that do not decode (a corrupt record); the reader turns it
// into a one-line InputError naming the file, the record and the offset.
struct DecodeError : std::runtime_error {
    using std::runtime_error::runtime_error;
};

struct Dec {
    const uint8_t* p;
    const uint8_t* end;
    uint64_t u() {
        uint64_t v = 0;
        for (int sh = 0; sh < 64; sh += 7) {
            if (p >= end) throw DecodeError("varint runs past the end of its record");
            const uint8_t c = *p++;
            v |= uint64_t(c & 0x7f) << sh;
            if (!(c & 0x80)) return v;
        }
        throw DecodeError("varint longer than 10 bytes");
    }
    int64_t s() { const uint64_t z = u(); return int64_t(z >> 1) ^ -int64_t(z & 1); }
    void raw(void* q, size_t n) {
        if (size_t(end - p) < n) throw DecodeError("field runs past the end of its record");
        std::memcpy(q, p, n);
        p += n;
    }
    float f32() { float v; raw(&v, 4); return v; }
    double f64() { double v; raw(&v, 8); return v; }
    size_t len(size_t limit) {
        const uint64_t n = u();
        if (n > limit || n > uint64_t(end - p)) throw DecodeError("length " + std::to_string(n) + " out of range");
        return size_t(n);
    }
    Bytes blob(size_t limit = SIZE_MAX) { Bytes v(len(limit)); raw(v.data(), v.size()); return v; }
    std::string str(size_t limit = 1 << 20) { std::string v(len(limit), '\0'); raw(v.data(), v.size()); return v; }
    bool done() const { return p == end; }
};

uint32_t crc32_update(uint32_t crc, const void* data, size_t n);

// ---- field visitors ------------------------------------------------------------
// A payload description is `template <class V> void fields(V& v, P& x, ...)`
// calling v.u / v.s / v.f32 / v.f64 / v.time / v.flag / v.words / v.bytes
// with a field name. Put encodes, Get decodes, List names and prints (for the
// divergence report). Conditional fields read their condition first, so Get
// sees it already decoded.

enum class FieldKind : uint8_t { Unsigned, Signed, Float, Double, Time, Word, Byte };

struct Field {
    std::string name;
    FieldKind kind;
    uint64_t bits;  // the value's bits (a Time in kernel units; a double's or float's IEEE bits)
    std::string text() const;
};
using Fields = std::vector<Field>;

// Field names: a plain string, or pieces that only List puts together
// (encoding and decoding never build a name).
struct Idx { const char* n; int i; int j = -1; };                // n[i] or n[i][j]
struct Cat { const char* a; const char* b; };                     // a b
struct CatIdx { const char* a; const char* b; int i; };           // a b [i]
struct Member { const char* a; int i; const char* m; };           // a[i].m
inline std::string name_of(const char* n) { return n; }
inline std::string name_of(const Idx& x) {
    return std::string(x.n) + "[" + std::to_string(x.i) + "]" + (x.j >= 0 ? "[" + std::to_string(x.j) + "]" : "");
}
inline std::string name_of(const Cat& x) { return std::string(x.a) + x.b; }
inline std::string name_of(const CatIdx& x) { return std::string(x.a) + x.b + "[" + std::to_string(x.i) + "]"; }
inline std::string name_of(const Member& x) { return std::string(x.a) + "[" + std::to_string(x.i) + "]." + x.m; }

struct Put {
    Enc e;
    template <class N, class T> void u(const N&, const T& v) { e.u(uint64_t(v)); }
    template <class N, class T> void s(const N&, const T& v) { e.s(int64_t(v)); }
    template <class N> void f32(const N&, const float& v) { e.f32(v); }
    template <class N> void f64(const N&, const double& v) { e.f64(v); }
    template <class N> void time(const N&, const uint64_t& v) { e.u(v); }
    template <class N> void flag(const N&, const bool& v) { e.u(v ? 1 : 0); }
    template <class N> void words(const N&, const uint32_t* w, size_t n) { e.raw(w, n * 4); }
    template <class N> void bytes(const N&, const uint8_t* p, size_t n) { e.raw(p, n); }
    template <class N> void u64s(const N&, const uint64_t* w, size_t n) { e.raw(w, n * 8); }
    static constexpr bool reading = false;
};

struct Get {
    Dec d;
    template <class N, class T> void u(const N&, T& v) { v = T(d.u()); }
    template <class N, class T> void s(const N&, T& v) { v = T(d.s()); }
    template <class N> void f32(const N&, float& v) { v = d.f32(); }
    template <class N> void f64(const N&, double& v) { v = d.f64(); }
    template <class N> void time(const N&, uint64_t& v) { v = d.u(); }
    template <class N> void flag(const N&, bool& v) {
        const uint64_t x = d.u();
        if (x > 1) throw DecodeError("flag not 0 or 1");
        v = x != 0;
    }
    template <class N> void words(const N&, uint32_t* w, size_t n) { d.raw(w, n * 4); }
    template <class N> void bytes(const N&, uint8_t* p, size_t n) { d.raw(p, n); }
    template <class N> void u64s(const N&, uint64_t* w, size_t n) { d.raw(w, n * 8); }
    static constexpr bool reading = true;
};

struct List {
    Fields& out;
    std::string prefix;
    template <class N> void add(const N& n, FieldKind k, uint64_t bits, long idx = -1) {
        std::string name = prefix + name_of(n);
        if (idx >= 0) name += "[" + std::to_string(idx) + "]";
        out.push_back({name, k, bits});
    }
    template <class N, class T> void u(const N& n, const T& v) { add(n, FieldKind::Unsigned, uint64_t(v)); }
    template <class N, class T> void s(const N& n, const T& v) { add(n, FieldKind::Signed, uint64_t(int64_t(v))); }
    template <class N> void f32(const N& n, const float& v) { uint32_t b; std::memcpy(&b, &v, 4); add(n, FieldKind::Float, b); }
    template <class N> void f64(const N& n, const double& v) { uint64_t b; std::memcpy(&b, &v, 8); add(n, FieldKind::Double, b); }
    template <class N> void time(const N& n, const uint64_t& v) { add(n, FieldKind::Time, v); }
    template <class N> void flag(const N& n, const bool& v) { add(n, FieldKind::Unsigned, v ? 1 : 0); }
    template <class N> void words(const N& n, const uint32_t* w, size_t k) { for (size_t i = 0; i < k; ++i) add(n, FieldKind::Word, w[i], long(i)); }
    template <class N> void bytes(const N& n, const uint8_t* p, size_t k) {
        // Grouped by 32-bit word (a line's samples) when it divides.
        if (k % 4 == 0) {
            for (size_t i = 0; i < k / 4; ++i) { uint32_t w; std::memcpy(&w, p + 4 * i, 4); add(n, FieldKind::Word, w, long(i)); }
        } else {
            for (size_t i = 0; i < k; ++i) add(n, FieldKind::Byte, p[i], long(i));
        }
    }
    template <class N> void u64s(const N& n, const uint64_t* w, size_t k) { for (size_t i = 0; i < k; ++i) add(n, FieldKind::Unsigned, w[i], long(i)); }
    static constexpr bool reading = false;
};

// ---- payload descriptions --------------------------------------------------------

template <class V> void fields(V& v, ClipTriangle& t) {
    static const char* c4[4] = {"x", "y", "z", "w"};
    for (int i = 0; i < 3; ++i)
        for (int k = 0; k < 4; ++k) v.f32(Member{"tri.open", i, c4[k]}, t.open[i][k]);
    for (int i = 0; i < 3; ++i)
        for (int k = 0; k < 4; ++k) v.f32(Member{"tri.close", i, c4[k]}, t.close[i][k]);
    for (int i = 0; i < 3; ++i) v.f32(Idx{"tri.coc_open", i}, t.coc_open[i]);
    for (int i = 0; i < 3; ++i) v.f32(Idx{"tri.coc_close", i}, t.coc_close[i]);
    v.u("tri.draw", t.draw);
    v.u("tri.flags", t.flags);
}

template <class V> void fields(V& v, DepthFunction& f, const char* p) {
    v.u(Cat{p, ".kind"}, f.kind);
    for (int i = 0; i < 18; ++i) v.f32(CatIdx{p, ".k", i}, f.k[i]);
    for (int i = 0; i < 18; ++i) v.f64(CatIdx{p, ".kd", i}, f.kd[i]);
    v.f32(Cat{p, ".at.x"}, f.at.x);  // the expansion point (raster.descriptor_origin)
    v.f32(Cat{p, ".at.y"}, f.at.y);
    v.f32(Cat{p, ".at.t"}, f.at.t);
    v.f32(Cat{p, ".at.u"}, f.at.u);
    v.f32(Cat{p, ".at.v"}, f.at.v);
    v.flag(Cat{p, ".motion_vectors"}, f.motion_vectors);
}

template <class V> void fields(V& v, DepthPlane& p, const char* pre) {
    v.f32(Cat{pre, ".A"}, p.A);
    v.f32(Cat{pre, ".B"}, p.B);
    v.f32(Cat{pre, ".C"}, p.C);
    v.f32(Cat{pre, ".xr"}, p.xr);
    v.f32(Cat{pre, ".yr"}, p.yr);
}

// A triangle's setup as the rasterizer hands it on (TileTxn::setup): the
// members setup_triangle() defines for the triangle's path (the integer edge
// functions and plane of a static triangle; the 5D descriptor, homogeneous
// vertices and time-bucket bounds of a stochastic one; the other path's
// members are left over from earlier triangles and mean nothing). `globals`
// is the frame's (capture context); the block cache (block_fn) is not state.
template <class V> void fields(V& v, TriangleSetup& s) {
    v.s("setup.px0", s.px0);
    v.s("setup.py0", s.py0);
    v.s("setup.px1", s.px1);
    v.s("setup.py1", s.py1);
    v.u("setup.state.cull", s.state.cull);
    v.u("setup.state.compare", s.state.compare);
    v.flag("setup.state.depth_write", s.state.depth_write);
    v.flag("setup.front_facing", s.front_facing);
    v.u("setup.draw", s.draw);
    v.flag("setup.stochastic", s.stochastic);
    if (!s.stochastic) {
        for (int i = 0; i < 3; ++i) v.s(Idx{"setup.a", i}, s.a[i]);
        for (int i = 0; i < 3; ++i) v.s(Idx{"setup.b", i}, s.b[i]);
        for (int i = 0; i < 3; ++i) v.s(Idx{"setup.c", i}, s.c[i]);
        fields(v, s.plane, "setup.plane");
        return;
    }
    for (int k = 0; k < TriangleSetup::kTimeBuckets; ++k)
        for (int j = 0; j < 4; ++j) v.f32(Idx{"setup.bucket_box", k, j}, s.bucket_box[k][j]);
    fields(v, s.fn, "setup.fn");
    static const char* c3[3] = {"x", "y", "w"};
    for (int i = 0; i < 3; ++i)
        for (int k = 0; k < 3; ++k) v.f64(Member{"setup.hom.open", i, c3[k]}, s.hom.open[i][k]);
    for (int i = 0; i < 3; ++i)
        for (int k = 0; k < 3; ++k) v.f64(Member{"setup.hom.close", i, c3[k]}, s.hom.close[i][k]);
    for (int i = 0; i < 3; ++i) v.f64(Idx{"setup.hom.coc_open", i}, s.hom.coc_open[i]);
    for (int i = 0; i < 3; ++i) v.f64(Idx{"setup.hom.coc_close", i}, s.hom.coc_close[i]);
}

// Coverage of one tile: the mask only as far as the tile has samples.
template <class V> void fields(V& v, TileCoverage& c, int spt) {
    v.s("cov.tile_x", c.tile_x);
    v.s("cov.tile_y", c.tile_y);
    v.s("cov.group", c.group);
    v.s("cov.covered", c.covered);
    v.s("cov.tested", c.tested);
    v.flag("cov.full", c.full);
    v.u("cov.zmin_key", c.zmin_key);
    v.u("cov.zmax_key", c.zmax_key);
    v.u64s("cov.mask", c.mask.w, size_t(spt + 63) / 64);
}

template <class V> void fields(V& v, TileHeader& h, const char* pre) {
    v.flag(Cat{pre, ".clear"}, h.clear);
    v.u(Cat{pre, ".mode"}, h.mode);
    v.u(Cat{pre, ".lines"}, h.lines);
}

// Functions are few (codec calls only): their names may be built.
template <class V> void fields(V& v, StoredFunction& f, const std::string& pre) {
    v.u(Cat{pre.c_str(), ".kind"}, f.kind);
    fields(v, f.plane, (pre + ".plane").c_str());
    fields(v, f.fn, (pre + ".fn").c_str());
}

// A function codec's functions of one tile (n samples).
template <class V> void fields(V& v, TileFunctions& t, uint32_t n, const char* pre) {
    uint64_t count = t.fns.size();
    v.u(Cat{pre, ".count"}, count);
    if constexpr (V::reading) {
        if (count > 256) throw DecodeError("more than 256 functions in a tile");
        t.fns.resize(size_t(count));
    }
    for (size_t k = 0; k < t.fns.size(); ++k) fields(v, t.fns[k], std::string(pre) + ".fn[" + std::to_string(k) + "]");
    v.bytes(Cat{pre, ".index"}, t.index, n);
}

// ---- the file ----------------------------------------------------------------------

// A transaction as recorded. Times are kernel time units (header
// time_resolution_ps). `now` is the kernel time of the call, `delay_in` the
// annotated delay on the call, `delay_out` on the return (transport only).
// seq_begin / seq_end number the call and the return of every recorded
// transaction of the run in one sequence, so a record B lies inside A's call
// when A.seq_begin < B.seq_begin < A.seq_end (replay delivers it from there).
struct Record {
    Op op = Op::Transport;
    uint64_t seq_begin = 0, seq_end = 0;
    uint64_t now = 0, delay_in = 0, delay_out = 0;
    Bytes req, resp;
    std::shared_ptr<const Bytes> setup;  // tile links: the setup in force (Op::Setup records)
    uint64_t index = 0;                  // transaction number on its link (0-based; setups not counted)
    uint64_t file_offset = 0;
};

class Writer {
public:
    // Opens `path` and writes magic, version, header and context.
    Writer(const std::string& path, const nlohmann::json& header, const Bytes& context);
    ~Writer();
    void write(const Record& r);  // seq / now as absolute values; deltas are taken here
    void close();                 // end marker, count, CRC; then the file is complete
    uint64_t records() const { return count_; }
    uint64_t bytes() const { return bytes_; }

private:
    void put(const void* p, size_t n);
    std::FILE* f_ = nullptr;
    std::string path_;
    uint32_t crc_ = 0;
    uint64_t count_ = 0, bytes_ = 0, last_seq_ = 0, last_now_ = 0;
    Bytes buf_;
};

struct LinkFile {
    std::string path;
    nlohmann::json header;
    Bytes context;
    std::vector<Record> records;  // transactions only (setups folded into Record::setup)
};

// Reads and checks a whole file; a missing, truncated or corrupt file is an
// InputError of one line naming the file, the record and the byte offset.
LinkFile read_file(const std::string& path);

}  // namespace stochz::capfmt
