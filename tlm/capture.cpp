#include "tlm/capture.h"

#include <chrono>
#include <filesystem>
#include <unistd.h>

#include "rtl_models/errors.h"
#include "rtl_models/hash.h"
#include "tlm/cache_block.h"
#include "tlm/memory.h"
#include "tlm/port_extensions.h"

namespace stochz {

using namespace sc_core;
using capfmt::Bytes;
using capfmt::Op;

namespace cap {

const char* kind_name(LinkKind k) {
    switch (k) {
        case LinkKind::Triangle: return "triangle";
        case LinkKind::Tile: return "tile";
        case LinkKind::Feedback: return "feedback";
        case LinkKind::Line: return "line";
        case LinkKind::Control: return "control";
        case LinkKind::Codec: return "codec";
    }
    return "?";
}

LineReq line_req_of(const tlm::tlm_generic_payload& gp) {
    LineReq r;
    r.command = uint64_t(gp.get_command());
    r.address = gp.get_address();
    r.length = gp.get_data_length();
    r.streaming_width = gp.get_streaming_width();
    r.byte_enables = gp.get_byte_enable_ptr() != nullptr;
    if (gp.is_write()) r.data.assign(gp.get_data_ptr(), gp.get_data_ptr() + gp.get_data_length());
    return r;
}

LineResp line_resp_of(const tlm::tlm_generic_payload& gp, bool debug, unsigned returned) {
    LineResp r;
    r.status = int64_t(gp.get_response_status());
    r.returned = returned;
    if (gp.is_read()) r.data.assign(gp.get_data_ptr(), gp.get_data_ptr() + gp.get_data_length());
    return r;
}

Bytes encode_context(const Context& c) {
    Bytes b;
    capfmt::Enc e{b};
    const DepthGlobals& g = c.globals;
    e.f32(g.a); e.f32(g.b); e.f32(g.c0); e.f32(g.c1); e.f32(g.lens_x); e.f32(g.lens_y);
    e.f64(g.near_w);
    e.u(uint64_t(g.origin));  // 0 screen, 1 grid8, 2 local
    e.u(c.shaders.size());
    for (const ShaderState& s : c.shaders) {
        e.u(s.depth_output);
        e.f64(s.depth_offset);
        e.f64(s.depth_jitter);
        e.u(s.side_effects);
        e.f64(s.discard_rate);
        e.u(s.alpha != nullptr);
        if (s.alpha) {
            e.u(uint64_t(s.alpha->width));
            e.u(uint64_t(s.alpha->height));
            e.blob(s.alpha->alpha.data(), s.alpha->alpha.size());
            e.str(s.alpha->source);
        }
        e.s(s.alpha_step);
        e.u(s.alpha_offset_set);
        e.s(s.alpha_offset_x);
        e.s(s.alpha_offset_y);
        e.u(s.shading_cycles);
    }
    e.u(c.memory.size());
    for (const auto& r : c.memory) {
        e.u(r.address);
        e.blob(r.bytes.data(), r.bytes.size());
    }
    return b;
}

Context decode_context(const Bytes& b) {
    Context c;
    capfmt::Dec d{b.data(), b.data() + b.size()};
    DepthGlobals& g = c.globals;
    g.a = d.f32(); g.b = d.f32(); g.c0 = d.f32(); g.c1 = d.f32(); g.lens_x = d.f32(); g.lens_y = d.f32();
    g.near_w = d.f64();
    const uint64_t origin = d.u();
    if (origin > uint64_t(DescriptorOrigin::Local)) throw capfmt::DecodeError("descriptor origin out of range");
    g.origin = DescriptorOrigin(origin);
    const uint64_t n = d.u();
    if (n > (1u << 24)) throw capfmt::DecodeError("shader state count out of range");
    for (uint64_t i = 0; i < n; ++i) {
        ShaderState s;
        s.depth_output = d.u() != 0;
        s.depth_offset = d.f64();
        s.depth_jitter = d.f64();
        s.side_effects = d.u() != 0;
        s.discard_rate = d.f64();
        if (d.u()) {
            auto m = std::make_shared<AlphaMask>();
            m->width = int(d.u());
            m->height = int(d.u());
            Bytes a = d.blob();
            m->alpha.assign(a.begin(), a.end());
            m->source = d.str();
            if (m->width <= 0 || m->height <= 0 || m->alpha.size() != size_t(m->width) * size_t(m->height))
                throw capfmt::DecodeError("alpha mask size does not match its bytes");
            s.alpha = m;
        }
        s.alpha_step = d.s();
        s.alpha_offset_set = d.u() != 0;
        s.alpha_offset_x = d.s();
        s.alpha_offset_y = d.s();
        s.shading_cycles = uint32_t(d.u());
        c.shaders.push_back(std::move(s));
    }
    const uint64_t m = d.u();
    if (m > 64) throw capfmt::DecodeError("memory range count out of range");
    for (uint64_t i = 0; i < m; ++i) {
        Context::Range r;
        r.address = d.u();
        r.bytes = d.blob();
        c.memory.push_back(std::move(r));
    }
    if (!d.done()) throw capfmt::DecodeError("bytes left over at the end of the context");
    return c;
}

LinkKind kind_of_link(const std::string& name) {
    if (name == "frontend-rasterizer") return LinkKind::Triangle;
    if (name == "rasterizer-hiz" || name == "hiz-fragment_shader" || name == "fragment_shader-depth_unit")
        return LinkKind::Tile;
    if (name == "depth_unit-hiz") return LinkKind::Feedback;
    if (name.rfind("top-", 0) == 0 || name == "depth_cache-depth_unit") return LinkKind::Control;
    if (name == "depth_unit-codec") return LinkKind::Codec;
    return LinkKind::Line;
}

}  // namespace cap

void check_capture_supported(const Config& cfg) {
    const std::string f = "--capture";
    if (cfg.at())
        throw input_error(f, "timing.mode", "capture of timing.mode=at is not implemented (use lt or functional)");
    const std::string& a = cfg.hiz.algorithm;
    if (a == "oracle" || a == "tzslice" || a == "packed_zmask")
        throw input_error(f, "hiz.algorithm", "capture of hiz.algorithm=" + a +
                                                  " is not implemented (it reads the depth buffer or the HiZ cache outside any link)");
    if (cfg.codec.compressing() && cfg.codec.placement == "hybrid")
        throw input_error(f, "codec.placement", "capture of codec.placement=hybrid is not implemented (its eviction hook is no link)");
    if (cfg.timing.debug_stall != "none") throw input_error(f, "timing.debug_stall", "capture of a stall test is not implemented");
}

// ---- Capture -------------------------------------------------------------------------

Capture::Capture(const std::string& dir, const std::vector<std::string>& links, const Config& cfg,
                 const nlohmann::json& resolved, const Scene& scene, const TileGeometry& geo,
                 const DepthGlobals& globals)
    : dir_(dir), spt_(uint32_t(geo.samples_per_tile())) {
    check_capture_supported(cfg);
    for (const auto& l : links) {
        if (l == "all") all_ = true;
        else asked_.insert(l);
    }
    // The method-call links that exist in this configuration (the socket
    // links register as the top binds them).
    for (const char* c : {"top-depth_cache", "top-hiz_cache", "top-tile_table_cache", "top-bus"})
        if (wants(c)) link(c);
    const bool feedback = cfg.hiz.algorithm == "feedback" || cfg.hiz.algorithm == "instant_feedback";
    if (feedback && cfg.hiz.feedback_trigger == "eviction" && wants("depth_cache-depth_unit")) link("depth_cache-depth_unit");
    ctx_.globals = globals;
    ctx_.shaders = scene.shader_states();
    Fnv1a64 h;
    const std::string rc = resolved.dump();
    h.update(rc.data(), rc.size());
    const auto now = std::chrono::system_clock::now().time_since_epoch().count();
    const long pid = long(::getpid());
    h.update(&now, sizeof now);
    h.update(&pid, sizeof pid);
    base_header_ = {{"format", "stochz capture"},
                    {"version", capfmt::kVersion},
                    {"stochz_version", STOCHZ_VERSION},
                    {"run_id", h.hex()},
                    {"time_resolution_ps", sc_get_time_resolution().to_seconds() * 1e12},
                    {"samples_per_tile", spt_},
                    {"scene", {{"name", scene.name},
                               {"source", scene.source == "<embedded>" ? scene.source
                                                                        : std::filesystem::absolute(scene.source).string()},
                               {"width", scene.width},
                               {"height", scene.height},
                               {"triangles", scene.triangle_count()}}},
                    {"config", resolved}};
}

Capture::~Capture() = default;

bool Capture::wants(const std::string& l) {
    seen_.push_back(l);
    return all_ || asked_.count(l);
}

Capture::Link* Capture::link(const std::string& name) {
    auto& p = links_[name];
    if (!p) {
        p = std::make_unique<Link>();
        p->name = name;
        const size_t d = name.find('-');
        p->initiator = name.substr(0, d);
        p->target = name.substr(d + 1);
        p->kind = cap::kind_of_link(name);
        p->seq = &seq_;
        p->spt = spt_;
    }
    return p.get();
}

void Capture::Link::setup_of(const TileTxn& t) {
    if (t.triangle_id == last_triangle && t.setup == last_setup && !last_setup_bytes.empty()) return;
    last_triangle = t.triangle_id;
    last_setup = t.setup;
    Bytes b = cap::encode([&](auto& v) { capfmt::fields(v, const_cast<TriangleSetup&>(*t.setup)); });
    if (b == last_setup_bytes) return;
    last_setup_bytes = b;
    capfmt::Record r;
    r.op = Op::Setup;
    r.req = std::move(b);
    writer->write(r);
}

Capture::LineTap::LineTap(sc_module_name n, Link* l) : sc_module(n), in("in"), out("out"), link(l) {
    in.register_b_transport(this, &LineTap::b_transport);
    in.register_transport_dbg(this, &LineTap::transport_dbg);
}

void Capture::LineTap::b_transport(tlm::tlm_generic_payload& gp, sc_time& d) {
    cap::LineReq q = cap::line_req_of(gp);
    link->begin(Op::Transport, d, cap::encode([&](auto& v) { cap::req_fields(v, q); }));
    out->b_transport(gp, d);
    cap::LineResp r = cap::line_resp_of(gp, false, 0);
    link->end(d, cap::encode([&](auto& v) { cap::resp_fields(v, r, q, false); }));
}

unsigned int Capture::LineTap::transport_dbg(tlm::tlm_generic_payload& gp) {
    // The pipeline's fast clear before the frame and read-back after it are
    // no traffic of the frame (the clear's result is the start() image).
    if (gp.get_extension<OutOfFrame>()) return out->transport_dbg(gp);
    cap::LineReq q = cap::line_req_of(gp);
    link->begin(Op::Debug, SC_ZERO_TIME, cap::encode([&](auto& v) { cap::req_fields(v, q); }));
    const unsigned n = out->transport_dbg(gp);
    cap::LineResp r = cap::line_resp_of(gp, true, n);
    link->end(SC_ZERO_TIME, cap::encode([&](auto& v) { cap::resp_fields(v, r, q, true); }));
    return n;
}

namespace {

Bytes call_req(Op op, cap::CallArgs& a, uint32_t n) {
    return cap::encode([&](auto& v) { cap::req_fields(v, a, op, n); });
}
Bytes call_resp(Op op, cap::CallResult& r, const cap::CallArgs& a, uint32_t n) {
    return cap::encode([&](auto& v) { cap::resp_fields(v, r, op, a, n); });
}

}  // namespace

sc_time Capture::flush(const std::string& name, CacheBlock& cache, const sc_time& at) {
    auto it = links_.find(name);
    if (it == links_.end()) return cache.flush(at);
    Link* l = it->second.get();
    cap::CallArgs a;
    a.at = cap::tv(at);
    l->begin(Op::Flush, SC_ZERO_TIME, call_req(Op::Flush, a, spt_));
    const sc_time end = cache.flush(at);
    cap::CallResult r;
    r.time = cap::tv(end);
    l->end(SC_ZERO_TIME, call_resp(Op::Flush, r, a, spt_));
    return end;
}

sc_time Capture::finish(const std::function<sc_time()>& bus_finish) {
    auto it = links_.find("top-bus");
    if (it == links_.end()) return bus_finish();
    Link* l = it->second.get();
    cap::CallArgs a;
    l->begin(Op::Finish, SC_ZERO_TIME, call_req(Op::Finish, a, spt_));
    const sc_time end = bus_finish();
    cap::CallResult r;
    r.time = cap::tv(end);
    l->end(SC_ZERO_TIME, call_resp(Op::Finish, r, a, spt_));
    return end;
}

void Capture::write_timing(uint64_t addr, const sc_time& at, const std::function<void()>& call) {
    auto it = links_.find("bus-memory");
    if (it == links_.end()) return call();
    cap::CallArgs a;
    a.address = addr;
    a.at = cap::tv(at);
    it->second->begin(Op::WriteTiming, SC_ZERO_TIME, call_req(Op::WriteTiming, a, spt_));
    call();
    it->second->end(SC_ZERO_TIME, {});
}

void Capture::evict(uint64_t addr, uint32_t bytes, const sc_time& at, const std::function<void()>& call) {
    auto it = links_.find("depth_cache-depth_unit");
    if (it == links_.end()) return call();
    Link* l = it->second.get();
    cap::CallArgs a;
    a.address = addr;
    a.line_bytes = bytes;
    a.at = cap::tv(at);
    l->begin(Op::Evict, SC_ZERO_TIME, call_req(Op::Evict, a, spt_));
    call();
    l->end(SC_ZERO_TIME, {});
}

void Capture::observe_drops(CacheBlock& depth_cache) {
    if (!wants("codec-depth_cache")) return;
    Link* l = link("codec-depth_cache");
    const uint32_t n = spt_;
    depth_cache.set_drop_observer([l, n](uint64_t addr) {
        cap::CallArgs a;
        a.address = addr;
        l->begin(Op::Drop, SC_ZERO_TIME, call_req(Op::Drop, a, n));
        l->end(SC_ZERO_TIME, {});
    });
}

// The depth unit's codec port, recorded.
struct Capture::CodecTap : CodecPort {
    CodecPort* real;
    Link* link;
    uint32_t n;
    bool fns;
    cap::CallArgs args;
    cap::CallResult res;
    CodecTap(CodecPort* r, Link* l, uint32_t spt) : real(r), link(l), n(spt), fns(r->needs_functions()) {}
    bool needs_functions() const override { return real->needs_functions(); }
    sc_time load(uint32_t tile, const TileHeader& h, Tile& t, const sc_time& at) override {
        args = {};
        args.tile = tile;
        args.header = h;
        args.at = cap::tv(at);
        args.has_fns = t.fns != nullptr;
        link->begin(Op::Load, SC_ZERO_TIME, call_req(Op::Load, args, n));
        const sc_time ready = real->load(tile, h, t, at);
        res = {};
        res.time = cap::tv(ready);
        res.words.assign(t.words, t.words + n);
        if (t.fns) { res.fns.fns = t.fns->fns; std::memcpy(res.fns.index, t.fns->index, n); }
        res.refs_valid = t.refs_valid;
        res.ref_lo = t.ref_lo;
        res.ref_hi = t.ref_hi;
        link->end(SC_ZERO_TIME, call_resp(Op::Load, res, args, n));
        return ready;
    }
    sc_time store(uint32_t tile, const TileHeader& old, Tile& t, const RefHint* hint, const sc_time& at,
                  TileHeader& now) override {
        args = {};
        args.tile = tile;
        args.header = old;
        args.at = cap::tv(at);
        args.words.assign(t.words, t.words + n);
        args.has_fns = t.fns != nullptr;
        if (t.fns) { args.fns.fns = t.fns->fns; std::memcpy(args.fns.index, t.fns->index, n); }
        args.has_hint = hint != nullptr;
        if (hint) args.hint = *hint;
        link->begin(Op::Store, SC_ZERO_TIME, call_req(Op::Store, args, n));
        const sc_time done = real->store(tile, old, t, hint, at, now);
        res = {};
        res.time = cap::tv(done);
        res.now = now;
        res.words.assign(t.words, t.words + n);
        if (t.fns) { res.fns.fns = t.fns->fns; std::memcpy(res.fns.index, t.fns->index, n); }
        link->end(SC_ZERO_TIME, call_resp(Op::Store, res, args, n));
        return done;
    }
    void begin_tile(uint32_t tile) override {
        args = {};
        args.tile = tile;
        link->begin(Op::BeginTile, SC_ZERO_TIME, call_req(Op::BeginTile, args, n));
        real->begin_tile(tile);
        link->end(SC_ZERO_TIME, {});
    }
    void end_tile() override {
        args = {};
        link->begin(Op::EndTile, SC_ZERO_TIME, {});
        real->end_tile();
        link->end(SC_ZERO_TIME, {});
    }
    void merge_function(uint32_t tile, const StoredFunction* f, const uint8_t* written) override {
        args = {};
        args.tile = tile;
        args.has_function = f != nullptr;
        if (f) args.function = *f;
        args.written.assign(written, written + n);
        link->begin(Op::MergeFunction, SC_ZERO_TIME, call_req(Op::MergeFunction, args, n));
        real->merge_function(tile, f, written);
        link->end(SC_ZERO_TIME, {});
    }
};

CodecPort* Capture::codec_port(CodecPort* real) {
    if (!wants("depth_unit-codec")) return real;
    codec_tap_ = std::make_unique<CodecTap>(real, link("depth_unit-codec"), spt_);
    return codec_tap_.get();
}

void Capture::start(const uint8_t* memory, const MemoryMap& map) {
    std::set<std::string> seen(seen_.begin(), seen_.end());
    for (const auto& a : asked_)
        if (!seen.count(a)) {
            std::string have;
            for (const auto& s : seen) have += (have.empty() ? "" : ", ") + s;
            throw input_error("--capture", a, "no such link in this configuration (links: " + have + ", or all)");
        }
    std::filesystem::create_directories(dir_);
    for (auto& [name, l] : links_) {
        nlohmann::json h = base_header_;
        h["link"] = name;
        h["initiator"] = l->initiator;
        h["target"] = l->target;
        h["payload"] = cap::kind_name(l->kind);
        cap::Context c = ctx_;
        if (l->target == "memory") {
            // The fast clear wrote the coarse buffer and the tile table before
            // the frame: the memory's state at its start.
            cap::Context::Range r;
            r.address = map.hiz_base;
            r.bytes.assign(memory + map.hiz_base, memory + map.end);
            c.memory.push_back(std::move(r));
        }
        l->writer = std::make_unique<capfmt::Writer>(dir_ + "/" + name + capfmt::kExtension, h, cap::encode_context(c));
    }
    started_ = true;
}

void Capture::close() {
    for (auto& [name, l] : links_) {
        if (!l->open.empty()) throw std::logic_error("capture: a call on " + name + " never returned");
        l->writer->close();
    }
}

uint64_t Capture::records() const {
    uint64_t n = 0;
    for (auto& [name, l] : links_) n += l->writer ? l->writer->records() : 0;
    return n;
}

uint64_t Capture::bytes() const {
    uint64_t n = 0;
    for (auto& [name, l] : links_) n += l->writer ? l->writer->bytes() : 0;
    return n;
}

std::vector<std::string> Capture::recorded_links() const {
    std::vector<std::string> v;
    for (auto& [name, l] : links_) v.push_back(name);
    return v;
}

}  // namespace stochz
