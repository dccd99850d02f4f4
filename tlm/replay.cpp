#include "tlm/replay.h"

#include <algorithm>
#include <cinttypes>
#include <filesystem>
#include <fstream>
#include <iostream>

#include <tlm_utils/simple_initiator_socket.h>
#include <tlm_utils/simple_target_socket.h>

#include "rtl_models/errors.h"
#include "rtl_models/scene.h"
#include "tlm/cache_block.h"
#include "tlm/capture.h"
#include "tlm/capture_links.h"
#include "tlm/codec_unit.h"
#include "tlm/config.h"
#include "tlm/depth_unit.h"
#include "tlm/fragment_shader.h"
#include "tlm/frontend.h"
#include "tlm/hiz_unit.h"
#include "tlm/hiz_zmask_rtl.h"
#include "tlm/memory.h"
#include "tlm/rasterizer.h"
#include "tlm/system.h"

namespace stochz {

using namespace sc_core;
using capfmt::Bytes;
using capfmt::Fields;
using capfmt::FieldKind;
using capfmt::Op;
using capfmt::Record;

std::string Divergence::text() const {
    if (!found) return "every transaction matched";
    char t[64];
    std::snprintf(t, sizeof t, "%.3f ns", double(time) / 1000.0);
    return std::string("first divergence at ") + t + " on link " + link + ", transaction #" + std::to_string(index) +
           " (" + op + ", " + where + "), field " + field + ": expected " + expected + ", actual " + actual;
}

nlohmann::json ReplayResult::json() const {
    nlohmann::json j = {{"block", block},
                        {"match", !first.found},
                        {"driven", driven},
                        {"compared", compared},
                        {"transactions_per_link", per_link}};
    if (first.found)
        j["first_divergence"] = {{"time_ns", double(first.time) / 1000.0}, {"link", first.link},
                                 {"transaction", first.index}, {"op", first.op},
                                 {"where", first.where}, {"field", first.field},
                                 {"expected", first.expected}, {"actual", first.actual}};
    return j;
}

const std::vector<std::string>& replayable_blocks() {
    static const std::vector<std::string> b = {"frontend",  "rasterizer",  "hiz",        "fragment_shader",
                                               "depth_unit", "codec",      "depth_cache", "hiz_cache",
                                               "tile_table_cache", "bus", "memory"};
    return b;
}

namespace {

bool evict_feedback(const Config& c) {
    return (c.hiz.algorithm == "feedback" || c.hiz.algorithm == "instant_feedback") && c.hiz.feedback_trigger == "eviction";
}
bool pre_cache(const Config& c) { return c.codec.compressing() && (c.codec.placement == "pre" || c.codec.placement == "hybrid"); }
bool post_functions(const Config& c) {
    if (!c.codec.compressing() || c.codec.placement != "post") return false;
    auto k = make_codec(c.codec.options());
    return k && k->needs_functions();
}

}  // namespace

BlockLinks block_links(const Config& c, const std::string& b) {
    BlockLinks l;
    const bool pre = pre_cache(c), fns = post_functions(c), comp = c.codec.compressing(), ev = evict_feedback(c);
    if (b == "frontend") l.outbound = {"frontend-rasterizer"};
    else if (b == "rasterizer") { l.inbound = {"frontend-rasterizer"}; l.outbound = {"rasterizer-hiz"}; }
    else if (b == "hiz") { l.inbound = {"rasterizer-hiz", "depth_unit-hiz"}; l.outbound = {"hiz-fragment_shader", "hiz-hiz_cache"}; }
    else if (b == "fragment_shader") { l.inbound = {"hiz-fragment_shader"}; l.outbound = {"fragment_shader-depth_unit"}; }
    else if (b == "depth_unit") {
        l.inbound = {"fragment_shader-depth_unit"};
        if (ev) l.inbound.push_back("depth_cache-depth_unit");
        l.outbound = {"depth_unit-hiz", "depth_unit-depth_cache", "depth_unit-tile_table_cache"};
        if (pre || fns) l.outbound.push_back("depth_unit-codec");
    } else if (b == "codec") {
        if (pre) { l.inbound = {"depth_unit-codec"}; l.outbound = {"codec-depth_cache"}; }
        else {
            l.inbound = {"depth_cache-codec"};
            if (fns) l.inbound.push_back("depth_unit-codec");
            l.outbound = {"codec-bus"};
        }
        if (comp) l.outbound.push_back("codec-tile_table_cache");
    } else if (b == "depth_cache") {
        l.inbound = {"depth_unit-depth_cache"};
        if (pre) l.inbound.push_back("codec-depth_cache");
        l.inbound.push_back("top-depth_cache");
        l.outbound = {pre ? "depth_cache-bus" : "depth_cache-codec"};
        if (ev) l.outbound.push_back("depth_cache-depth_unit");
    } else if (b == "hiz_cache") { l.inbound = {"hiz-hiz_cache", "top-hiz_cache"}; l.outbound = {"hiz_cache-bus"}; }
    else if (b == "tile_table_cache") {
        l.inbound = {"depth_unit-tile_table_cache"};
        if (comp) l.inbound.push_back("codec-tile_table_cache");
        l.inbound.push_back("top-tile_table_cache");
        l.outbound = {"tile_table_cache-bus"};
    } else if (b == "bus") {
        l.inbound = {pre ? "depth_cache-bus" : "codec-bus", "hiz_cache-bus", "tile_table_cache-bus", "top-bus"};
        l.outbound = {"bus-memory"};
    } else if (b == "memory") l.inbound = {"bus-memory"};
    else {
        std::string all;
        for (const auto& n : replayable_blocks()) all += (all.empty() ? "" : ", ") + n;
        throw input_error("--block", b, "no such block (blocks: " + all + ")");
    }
    return l;
}

namespace {

// ---- the engine: cursors over the recorded links, comparisons, the first divergence ----

struct LinkData {
    std::string name;
    cap::LinkKind kind;
    capfmt::LinkFile file;
    bool inbound = false;
    size_t cursor = 0;    // outbound: the next record the block must send
    uint64_t done = 0;
};

// Lists the fields of an encoding (expected and actual are listed alike).
using Lister = std::function<Fields(const Bytes&)>;

class Engine {
public:
    ReplayOptions opt;
    ReplayTamper tamper;
    ReplayResult result;
    bool stopped = false;
    uint32_t spt = 0;

    struct Inbound {
        LinkData* link;
        const Record* rec;
        std::function<void(const Record&)> deliver;
    };
    std::vector<Inbound> in;
    size_t next_in = 0;

    void diverge(const LinkData& l, const Record* r, uint64_t index, const std::string& where, const std::string& field,
                 const std::string& exp, const std::string& act) {
        if (stopped) return;
        stopped = true;
        Divergence& d = result.first;
        d.found = true;
        d.link = l.name;
        d.index = index;
        d.op = r ? capfmt::op_name(r->op) : "none";
        d.time = r ? r->now + r->delay_in : sc_time_stamp().value();
        d.where = where;
        d.field = field;
        d.expected = exp;
        d.actual = act;
        sc_stop();
    }

    static std::string ns(uint64_t v) {
        char b[48];
        std::snprintf(b, sizeof b, "%.3f ns", double(v) / 1000.0);
        return b;
    }

    // Equal bytes match; otherwise the first field (by position) that
    // differs, skipping times when asked, is the divergence.
    bool same(const LinkData& l, const Record& r, const std::string& where, const Bytes& exp, const Bytes& act,
              const Lister& lister) {
        if (exp == act) return true;
        Fields e, a;
        try {
            e = lister(exp);
            a = lister(act);
        } catch (const capfmt::DecodeError& x) {
            diverge(l, &r, r.index, where, "(encoding)", "a valid record", x.what());
            return false;
        }
        const size_t n = std::max(e.size(), a.size());
        for (size_t i = 0; i < n; ++i) {
            if (i >= e.size()) { diverge(l, &r, r.index, where, a[i].name, "(no such field)", a[i].text()); return false; }
            if (i >= a.size()) { diverge(l, &r, r.index, where, e[i].name, e[i].text(), "(no such field)"); return false; }
            if (e[i].name != a[i].name) { diverge(l, &r, r.index, where, e[i].name, e[i].text(), "field " + a[i].name); return false; }
            if (e[i].bits == a[i].bits) continue;
            if (opt.ignore_times && e[i].kind == FieldKind::Time) continue;
            diverge(l, &r, r.index, where, e[i].name, e[i].text(), a[i].text());
            return false;
        }
        if (e.size() == a.size() && !opt.ignore_times) {  // encodings differ but no field does: a format bug
            diverge(l, &r, r.index, where, "(encoding)", std::to_string(exp.size()) + " bytes", std::to_string(act.size()) + " bytes");
            return false;
        }
        return true;
    }

    bool same_time(const LinkData& l, const Record& r, const std::string& where, const char* field, uint64_t exp, uint64_t act) {
        if (exp == act || opt.ignore_times) return true;
        diverge(l, &r, r.index, where, field, ns(exp), ns(act));
        return false;
    }

    // Delivers the inbound records that begin before `limit` (those inside
    // the current outbound call, or the next top-level one).
    void deliver_until(uint64_t limit) {
        while (!stopped && next_in < in.size() && in[next_in].rec->seq_begin < limit) {
            Inbound& x = in[next_in++];
            ++result.driven;
            ++x.link->done;
            x.deliver(*x.rec);
        }
    }

    // The block made a request on outbound link `l`: the recorded one it must
    // equal, or null (already diverged, or it sent one too many).
    const Record* outbound(LinkData& l, Op op, const sc_time& delay_in, Bytes act, const Lister& lister,
                           const Bytes* act_side = nullptr, const Lister* side_lister = nullptr) {
        if (stopped) return l.cursor < l.file.records.size() ? &l.file.records[l.cursor++] : nullptr;
        if (l.cursor >= l.file.records.size()) {
            Record none;
            none.index = l.cursor;
            none.op = op;
            none.now = sc_time_stamp().value();
            none.delay_in = delay_in.value();
            diverge(l, &none, l.cursor, "request", "transaction", "none (the capture has " + std::to_string(l.cursor) + ")",
                    std::string(capfmt::op_name(op)) + " at " + ns(none.now + none.delay_in));
            return nullptr;
        }
        const Record& r = l.file.records[l.cursor++];
        ++l.done;
        ++result.compared;
        if (tamper) tamper(l.name, r.index, act);
        if (r.op != op) { diverge(l, &r, r.index, "request", "operation", capfmt::op_name(r.op), capfmt::op_name(op)); return &r; }
        if (!same_time(l, r, "request", "time", r.now, sc_time_stamp().value())) return &r;
        if (!same_time(l, r, "request", "arrival", r.now + r.delay_in, sc_time_stamp().value() + delay_in.value())) return &r;
        if (!same(l, r, "request", r.req, act, lister)) return &r;
        if (act_side) {
            static const Bytes none;
            if (!same(l, r, "request", r.setup ? *r.setup : none, *act_side, *side_lister)) return &r;
        }
        deliver_until(r.seq_end);  // what happened inside this call
        return &r;
    }

    // After delivering inbound record r: the block's answer.
    void response(LinkData& l, const Record& r, const sc_time& delay_out, const Bytes& act, const Lister& lister) {
        if (stopped) return;
        ++result.compared;
        if (r.op == Op::Transport && !same_time(l, r, "response", "returned_time", r.now + r.delay_out, sc_time_stamp().value() + delay_out.value()))
            return;
        same(l, r, "response", r.resp, act, lister);
    }
};

// ---- stubs ---------------------------------------------------------------------------

template <class T>
struct PipeSource : sc_module {
    PipeInitiatorSocket<T> out;
    Engine& eng;
    LinkData& link;
    const DepthGlobals* globals;
    PipeSource(sc_module_name n, Engine& e, LinkData& l, const DepthGlobals* g)
        : sc_module(n), out("out"), eng(e), link(l), globals(g) {}
    void deliver(const Record& r) {
        T x{};
        cap::TileStore st;
        if constexpr (std::is_same_v<T, TileTxn>) {
            cap::decode(r.req, [&](auto& v) { cap::req_fields(v, x, &st, int(eng.spt)); });
            if (r.setup) cap::decode(*r.setup, [&](auto& v) { capfmt::fields(v, st.setup); });
            st.setup.globals = globals;
            x.setup = &st.setup;
        } else {
            cap::decode(r.req, [&](auto& v) { cap::req_fields(v, x); });
        }
        sc_time d = cap::ts(r.delay_in);
        out.send(x, d);
        if constexpr (std::is_same_v<T, TileTxn>) {
            Bytes act = cap::encode([&](auto& v) { cap::resp_fields(v, x); });
            eng.response(link, r, d, act, [](const Bytes& b) {
                TileTxn e{};
                cap::decode(b, [&](auto& v) { cap::resp_fields(v, e); });
                return cap::list([&](auto& v) { cap::resp_fields(v, e); });
            });
        } else {
            eng.response(link, r, d, {}, [](const Bytes&) { return Fields{}; });
        }
    }
};

template <class T>
struct PipeSink : sc_module {
    PipeTargetSocket<T> in;
    Engine& eng;
    LinkData& link;
    const DepthGlobals* globals;
    PipeSink(sc_module_name n, Engine& e, LinkData& l, const DepthGlobals* g) : sc_module(n), in("in"), eng(e), link(l), globals(g) {
        in.on_receive([this](T& x, sc_time& d) { receive(x, d); });
    }
    void receive(T& x, sc_time& d) {
        const Record* r;
        if constexpr (std::is_same_v<T, TileTxn>) {
            const int spt = int(eng.spt);
            Bytes act = cap::encode([&](auto& v) { cap::req_fields(v, x, nullptr, spt); });
            Bytes side = cap::encode([&](auto& v) { capfmt::fields(v, const_cast<TriangleSetup&>(*x.setup)); });
            Lister setup_lister = [](const Bytes& b) {
                TriangleSetup s{};
                cap::decode(b, [&](auto& v) { capfmt::fields(v, s); });
                return cap::list([&](auto& v) { capfmt::fields(v, s); });
            };
            r = eng.outbound(link, Op::Transport, d, act,
                             [spt](const Bytes& b) {
                                 TileTxn e{};
                                 cap::TileStore st;
                                 cap::decode(b, [&](auto& v) { cap::req_fields(v, e, &st, spt); });
                                 return cap::list([&](auto& v) { cap::req_fields(v, e, nullptr, spt); });
                             },
                             &side, &setup_lister);
            if (r) cap::decode(r->resp, [&](auto& v) { cap::resp_fields(v, x); });
        } else {
            Bytes act = cap::encode([&](auto& v) { cap::req_fields(v, x); });
            r = eng.outbound(link, Op::Transport, d, act, [](const Bytes& b) {
                T e{};
                cap::decode(b, [&](auto& v) { cap::req_fields(v, e); });
                return cap::list([&](auto& v) { cap::req_fields(v, e); });
            });
        }
        if (r) d = cap::ts(r->delay_out);
    }
};

Fields line_req_list(const Bytes& b) {
    cap::LineReq q;
    cap::decode(b, [&](auto& v) { cap::req_fields(v, q); });
    return cap::list([&](auto& v) { cap::req_fields(v, q); });
}

struct LineSource : sc_module {
    tlm_utils::simple_initiator_socket<LineSource> out;
    Engine& eng;
    LinkData& link;
    LineSource(sc_module_name n, Engine& e, LinkData& l) : sc_module(n), out("out"), eng(e), link(l) {}
    void deliver(const Record& r) {
        cap::LineReq q;
        cap::decode(r.req, [&](auto& v) { cap::req_fields(v, q); });
        Bytes buf(size_t(q.length) + 64, 0);
        if (q.command == tlm::TLM_WRITE_COMMAND) std::copy(q.data.begin(), q.data.end(), buf.begin());
        tlm::tlm_generic_payload gp;
        gp.set_command(tlm::tlm_command(q.command));
        gp.set_address(q.address);
        gp.set_data_ptr(buf.data());
        gp.set_data_length(unsigned(q.length));
        gp.set_streaming_width(unsigned(q.streaming_width));
        gp.set_byte_enable_ptr(nullptr);
        gp.set_dmi_allowed(false);
        gp.set_response_status(tlm::TLM_INCOMPLETE_RESPONSE);
        const bool debug = r.op == Op::Debug;
        sc_time d = cap::ts(r.delay_in);
        unsigned n = 0;
        if (debug) n = out->transport_dbg(gp);
        else out->b_transport(gp, d);
        cap::LineResp a = cap::line_resp_of(gp, debug, n);
        Bytes act = cap::encode([&](auto& v) { cap::resp_fields(v, a, q, debug); });
        eng.response(link, r, d, act, [&](const Bytes& b) {
            cap::LineResp e;
            cap::decode(b, [&](auto& v) { cap::resp_fields(v, e, q, debug); });
            return cap::list([&](auto& v) { cap::resp_fields(v, e, q, debug); });
        });
    }
};

struct LineSink : sc_module {
    tlm_utils::simple_target_socket<LineSink> in;
    Engine& eng;
    LinkData& link;
    LineSink(sc_module_name n, Engine& e, LinkData& l) : sc_module(n), in("in"), eng(e), link(l) {
        in.register_b_transport(this, &LineSink::b_transport);
        in.register_transport_dbg(this, &LineSink::transport_dbg);
    }
    const Record* expect(tlm::tlm_generic_payload& gp, Op op, const sc_time& d) {
        cap::LineReq q = cap::line_req_of(gp);
        Bytes act = cap::encode([&](auto& v) { cap::req_fields(v, q); });
        return eng.outbound(link, op, d, act, line_req_list);
    }
    // The recorded answer, into the block's payload.
    unsigned answer(tlm::tlm_generic_payload& gp, const Record* r, bool debug) {
        if (!r || r->op != (debug ? Op::Debug : Op::Transport)) {
            gp.set_response_status(tlm::TLM_OK_RESPONSE);  // diverged: a harmless answer
            return 0;
        }
        cap::LineReq q;
        cap::LineResp a;
        try {
            cap::decode(r->req, [&](auto& v) { cap::req_fields(v, q); });
            cap::decode(r->resp, [&](auto& v) { cap::resp_fields(v, a, q, debug); });
        } catch (const capfmt::DecodeError&) {
            gp.set_response_status(tlm::TLM_OK_RESPONSE);
            return 0;
        }
        if (gp.is_read() && q.command == tlm::TLM_READ_COMMAND)
            std::memcpy(gp.get_data_ptr(), a.data.data(), std::min<size_t>(a.data.size(), gp.get_data_length()));
        gp.set_response_status(debug ? tlm::TLM_OK_RESPONSE : tlm::tlm_response_status(a.status));
        return unsigned(a.returned);
    }
    void b_transport(tlm::tlm_generic_payload& gp, sc_time& d) {
        const Record* r = expect(gp, Op::Transport, d);
        answer(gp, r, false);
        if (r) d = cap::ts(r->delay_out);
    }
    unsigned int transport_dbg(tlm::tlm_generic_payload& gp) {
        const Record* r = expect(gp, Op::Debug, SC_ZERO_TIME);
        return answer(gp, r, true);
    }
};

// A method call the block makes (drop, evict, write timing, codec calls).
const Record* outbound_call(Engine& eng, LinkData& l, Op op, cap::CallArgs& a) {
    const uint32_t n = eng.spt;
    Bytes act = cap::encode([&](auto& v) { cap::req_fields(v, a, op, n); });
    return eng.outbound(l, op, SC_ZERO_TIME, act, [op, n](const Bytes& b) {
        cap::CallArgs e;
        cap::decode(b, [&](auto& v) { cap::req_fields(v, e, op, n); });
        return cap::list([&](auto& v) { cap::req_fields(v, e, op, n); });
    });
}

// After a delivered call: compare the block's result with the recorded one.
void call_response(Engine& eng, LinkData& l, const Record& r, const cap::CallArgs& a, cap::CallResult& res) {
    const uint32_t n = eng.spt;
    Bytes act = cap::encode([&](auto& v) { cap::resp_fields(v, res, r.op, a, n); });
    eng.response(l, r, SC_ZERO_TIME, act, [&](const Bytes& b) {
        cap::CallResult e;
        cap::decode(b, [&](auto& v) { cap::resp_fields(v, e, r.op, a, n); });
        return cap::list([&](auto& v) { cap::resp_fields(v, e, r.op, a, n); });
    });
}

// The codec as the depth unit sees it, answered from depth_unit-codec.
struct ReplayCodecPort : CodecPort {
    Engine& eng;
    LinkData& link;
    bool fns;
    ReplayCodecPort(Engine& e, LinkData& l, bool f) : eng(e), link(l), fns(f) {}
    bool needs_functions() const override { return fns; }
    template <class F> void result(const Record* r, const cap::CallArgs& a, F&& apply) {
        if (!r || r->resp.empty()) return;
        cap::CallResult res;
        try {
            cap::decode(r->resp, [&](auto& v) { cap::resp_fields(v, res, r->op, a, eng.spt); });
        } catch (const capfmt::DecodeError&) { return; }
        apply(res);
    }
    static void copy_fns(TileFunctions* to, const TileFunctions& from, uint32_t n) {
        if (!to) return;
        to->fns = from.fns;
        std::memcpy(to->index, from.index, n);
    }
    sc_time load(uint32_t tile, const TileHeader& h, Tile& t, const sc_time& at) override {
        cap::CallArgs a;
        a.tile = tile;
        a.header = h;
        a.at = cap::tv(at);
        a.has_fns = t.fns != nullptr;
        const Record* r = outbound_call(eng, link, Op::Load, a);
        sc_time ready = at;
        result(r, a, [&](cap::CallResult& res) {
            std::copy(res.words.begin(), res.words.end(), t.words);
            copy_fns(t.fns, res.fns, eng.spt);
            t.refs_valid = res.refs_valid;
            t.ref_lo = res.ref_lo;
            t.ref_hi = res.ref_hi;
            ready = cap::ts(res.time);
        });
        return ready;
    }
    sc_time store(uint32_t tile, const TileHeader& old, Tile& t, const RefHint* hint, const sc_time& at,
                  TileHeader& now) override {
        cap::CallArgs a;
        a.tile = tile;
        a.header = old;
        a.at = cap::tv(at);
        a.words.assign(t.words, t.words + eng.spt);
        a.has_fns = t.fns != nullptr;
        if (t.fns) { a.fns.fns = t.fns->fns; std::memcpy(a.fns.index, t.fns->index, eng.spt); }
        a.has_hint = hint != nullptr;
        if (hint) a.hint = *hint;
        const Record* r = outbound_call(eng, link, Op::Store, a);
        sc_time done = at;
        result(r, a, [&](cap::CallResult& res) {
            std::copy(res.words.begin(), res.words.end(), t.words);
            copy_fns(t.fns, res.fns, eng.spt);
            done = cap::ts(res.time);
            now = res.now;
        });
        return done;
    }
    void begin_tile(uint32_t tile) override {
        cap::CallArgs a;
        a.tile = tile;
        outbound_call(eng, link, Op::BeginTile, a);
    }
    void end_tile() override {
        cap::CallArgs a;
        outbound_call(eng, link, Op::EndTile, a);
    }
    void merge_function(uint32_t tile, const StoredFunction* f, const uint8_t* written) override {
        cap::CallArgs a;
        a.tile = tile;
        a.has_function = f != nullptr;
        if (f) a.function = *f;
        a.written.assign(written, written + eng.spt);
        outbound_call(eng, link, Op::MergeFunction, a);
    }
};

// A do-nothing initiator or target for sockets a probe block must have bound.
struct DummyTarget : sc_module {
    tlm_utils::simple_target_socket<DummyTarget> in;
    explicit DummyTarget(sc_module_name n) : sc_module(n), in("in") {
        in.register_b_transport(this, &DummyTarget::b_transport);
    }
    void b_transport(tlm::tlm_generic_payload& gp, sc_time&) { gp.set_response_status(tlm::TLM_OK_RESPONSE); }
};
struct DummyInitiator : sc_module {
    tlm_utils::simple_initiator_socket<DummyInitiator> out;
    explicit DummyInitiator(sc_module_name n) : sc_module(n), out("out") {}
};

// ---- the harness -----------------------------------------------------------------------

struct Harness : sc_module {
    Engine& eng;
    const Config& cfg;
    std::map<std::string, LinkData>& links;
    TileGeometry geo;
    MemoryMap map;
    SamplePattern pattern;
    DepthGlobals globals;
    std::vector<ShaderState> shaders;
    const Scene* scene;
    std::vector<std::unique_ptr<sc_module>> parts;
    std::unique_ptr<ReplayCodecPort> codec_port;
    std::unique_ptr<ZMaskCore> rtl;
    // The block under test (one of these).
    std::unique_ptr<GeometryFrontEnd> frontend;
    std::unique_ptr<Rasterizer> raster;
    std::unique_ptr<HizUnit> hiz;
    std::unique_ptr<FragmentShader> shader;
    std::unique_ptr<DepthUnit> depth_unit;
    std::unique_ptr<CodecUnit> codec;
    std::unique_ptr<CacheBlock> cache, probe_cache;
    std::unique_ptr<MemoryBus> bus;
    std::unique_ptr<Memory> memory;

    SC_HAS_PROCESS(Harness);
    Harness(sc_module_name n, Engine& e, const Config& c, std::map<std::string, LinkData>& l, const TileGeometry& g,
            const cap::Context& ctx, const Scene* sc, const std::string& block)
        : sc_module(n), eng(e), cfg(c), links(l), geo(g), map(g, hiz_bytes_per_tile(c, g)),
          pattern(int(c.scene.spp), c.scene.seed), globals(ctx.globals), shaders(ctx.shaders), scene(sc) {
        build(block, ctx);
        SC_THREAD(drive);
    }

    LinkData& L(const std::string& name) { return links.at(name); }

    template <class S> S* add(S* s) {
        parts.emplace_back(s);
        return s;
    }
    static std::string mname(const std::string& pre, const std::string& link) {
        std::string m = pre + link;
        for (auto& ch : m) if (ch == '-') ch = '_';
        return m;
    }
    template <class T> void src(const std::string& link, PipeTargetSocket<T>& to) {
        auto* s = add(new PipeSource<T>(mname("from_", link).c_str(), eng, L(link), &globals));
        s->out.bind(to);
        inbound(link, [s](const Record& r) { s->deliver(r); });
    }
    template <class T> void sink(const std::string& link, PipeInitiatorSocket<T>& from) {
        auto* s = add(new PipeSink<T>(mname("to_", link).c_str(), eng, L(link), &globals));
        from.bind(s->in);
    }
    template <class To> LineSource* line_src(const std::string& link, To& to) {
        auto* s = add(new LineSource(mname("from_", link).c_str(), eng, L(link)));
        s->out.bind(to);
        return s;
    }
    template <class From> void line_sink(const std::string& link, From& from) {
        auto* s = add(new LineSink(mname("to_", link).c_str(), eng, L(link)));
        from.bind(s->in);
    }
    void inbound(const std::string& link, std::function<void(const Record&)> f) {
        LinkData& l = L(link);
        for (const Record& r : l.file.records) eng.in.push_back({&l, &r, f});
    }
    // Inbound line link, with the calls that ride on it (drops, write timing).
    template <class To> void line_in(const std::string& link, To& to, std::function<void(const Record&)> calls = nullptr) {
        LineSource* s = line_src(link, to);
        inbound(link, [s, calls](const Record& r) {
            if (r.op == Op::Transport || r.op == Op::Debug) s->deliver(r);
            else if (calls) calls(r);
        });
    }
    void flush_in(const std::string& link, CacheBlock& c) {
        LinkData& l = L(link);
        inbound(link, [this, &l, &c](const Record& r) {
            cap::CallArgs a;
            cap::decode(r.req, [&](auto& v) { cap::req_fields(v, a, r.op, eng.spt); });
            cap::CallResult res;
            res.time = cap::tv(c.flush(cap::ts(a.at)));
            call_response(eng, l, r, a, res);
        });
    }
    static cap::CallArgs args_of(const Record& r, uint32_t n) {
        cap::CallArgs a;
        cap::decode(r.req, [&](auto& v) { cap::req_fields(v, a, r.op, n); });
        return a;
    }

    void build(const std::string& b, const cap::Context& ctx) {
        const bool pre = pre_cache(cfg);
        if (b == "frontend") {
            frontend = std::make_unique<GeometryFrontEnd>("frontend", *scene, cfg);
            frontend->on_frame_end = [](const sc_time& at) { return at; };
            sink("frontend-rasterizer", frontend->triangles_out);
        } else if (b == "rasterizer") {
            raster = std::make_unique<Rasterizer>("rasterizer", cfg, pattern, geo, globals);
            src("frontend-rasterizer", raster->triangles_in);
            sink("rasterizer-hiz", raster->tiles_out);
        } else if (b == "hiz") {
            hiz = std::make_unique<HizUnit>("hiz", cfg, map);
            hiz->set_shader_states(&shaders);
            if (cfg.hiz.core == "rtl") rtl = attach_rtl_zmask_core(*hiz, cfg);
            src("rasterizer-hiz", hiz->tiles_in);
            src("depth_unit-hiz", hiz->feedback_in);
            sink("hiz-fragment_shader", hiz->tiles_out);
            line_sink("hiz-hiz_cache", hiz->to_cache);
        } else if (b == "fragment_shader") {
            shader = std::make_unique<FragmentShader>("fragment_shader", cfg, pattern, geo, &shaders);
            src("hiz-fragment_shader", shader->tiles_in);
            sink("fragment_shader-depth_unit", shader->tiles_out);
        } else if (b == "depth_unit") {
            depth_unit = std::make_unique<DepthUnit>("depth_unit", cfg, map, pattern, geo);
            src("fragment_shader-depth_unit", depth_unit->tiles_in);
            sink("depth_unit-hiz", depth_unit->feedback_out);
            line_sink("depth_unit-depth_cache", depth_unit->to_depth_cache);
            line_sink("depth_unit-tile_table_cache", depth_unit->to_tile_table);
            if (links.count("depth_unit-codec")) {
                codec_port = std::make_unique<ReplayCodecPort>(eng, L("depth_unit-codec"), make_codec(cfg.codec.options())->needs_functions());
                if (pre) depth_unit->attach_codec(codec_port.get());
                else depth_unit->attach_post_function_codec(codec_port.get());
            }
            if (links.count("depth_cache-depth_unit"))
                inbound("depth_cache-depth_unit", [this](const Record& r) {
                    cap::CallArgs a = args_of(r, eng.spt);
                    depth_unit->on_depth_evict(a.address, uint32_t(a.line_bytes), cap::ts(a.at));
                });
        } else if (b == "codec") {
            codec = std::make_unique<CodecUnit>("codec", cfg, map, pattern, geo, &globals);
            if (pre) {
                line_sink("codec-depth_cache", codec->to_memory);
                // The codec drops stale lines in the depth cache by a method
                // call: a probe cache stands in and reports every drop.
                probe_cache = std::make_unique<CacheBlock>("depth_cache_probe", depth_cache_config(cfg, geo), cfg.timing.clock_mhz,
                                                           cfg.lt(), cfg.memory.transaction_bytes);
                auto* dt = add(new DummyTarget("probe_memory"));
                auto* di = add(new DummyInitiator("probe_client"));
                probe_cache->to_memory.bind(dt->in);
                di->out.bind(probe_cache->target);
                LinkData* dl = &L("codec-depth_cache");
                probe_cache->set_drop_observer([this, dl](uint64_t addr) {
                    cap::CallArgs a;
                    a.address = addr;
                    outbound_call(eng, *dl, Op::Drop, a);
                });
                codec->attach_depth_cache(probe_cache.get());
            } else {
                line_in("depth_cache-codec", codec->from_cache);
                line_sink("codec-bus", codec->to_memory);
            }
            if (cfg.codec.compressing()) line_sink("codec-tile_table_cache", codec->to_tile_table);
            if (links.count("depth_unit-codec")) {
                LinkData* l = &L("depth_unit-codec");
                inbound("depth_unit-codec", [this, l](const Record& r) { codec_call(*l, r); });
            }
        } else if (b == "depth_cache" || b == "hiz_cache" || b == "tile_table_cache") {
            const CacheConfig cc = b == "depth_cache" ? depth_cache_config(cfg, geo)
                                   : b == "hiz_cache" ? HizUnit::cache_config(cfg) : cfg.cache.tile_table;
            cache = std::make_unique<CacheBlock>(b.c_str(), cc, cfg.timing.clock_mhz, cfg.lt(), cfg.memory.transaction_bytes);
            if (b == "depth_cache") {
                line_in("depth_unit-depth_cache", cache->target);
                if (pre) {
                    line_in("codec-depth_cache", cache->target, [this](const Record& r) {
                        if (r.op == Op::Drop) cache->drop(args_of(r, eng.spt).address);
                    });
                    line_sink("depth_cache-bus", cache->to_memory);
                } else {
                    line_sink("depth_cache-codec", cache->to_memory);
                    if (cfg.codec.compressing() && cfg.codec.placement == "post") cache->set_whole_line_memory(true);
                }
                if (links.count("depth_cache-depth_unit")) {
                    LinkData* l = &L("depth_cache-depth_unit");
                    cache->set_evict_listener([this, l](uint64_t addr, uint32_t bytes, const sc_time& at) {
                        cap::CallArgs a;
                        a.address = addr;
                        a.line_bytes = bytes;
                        a.at = cap::tv(at);
                        outbound_call(eng, *l, Op::Evict, a);
                    });
                }
            } else if (b == "hiz_cache") {
                line_in("hiz-hiz_cache", cache->target);
                line_sink("hiz_cache-bus", cache->to_memory);
            } else {
                line_in("depth_unit-tile_table_cache", cache->target);
                if (cfg.codec.compressing()) line_in("codec-tile_table_cache", cache->target);
                line_sink("tile_table_cache-bus", cache->to_memory);
            }
            flush_in("top-" + b, *cache);
        } else if (b == "bus") {
            bus = std::make_unique<MemoryBus>("bus", map, cfg.memory.transaction_bytes, cfg.memory.bytes_per_cycle,
                                              cfg.memory.clock_mhz, cfg.lt());
            bus->check_order(cfg.timing.bus_order_check);
            line_in(pre ? "depth_cache-bus" : "codec-bus", bus->clients);
            line_in("hiz_cache-bus", bus->clients);
            line_in("tile_table_cache-bus", bus->clients);
            line_sink("bus-memory", bus->to_memory);
            LinkData* bm = &L("bus-memory");
            if (cfg.lt() && cfg.memory.model != "fixed")
                bus->set_write_timing([this, bm](uint64_t addr, const sc_time& at) {
                    cap::CallArgs a;
                    a.address = addr;
                    a.at = cap::tv(at);
                    outbound_call(eng, *bm, Op::WriteTiming, a);
                });
            LinkData* tb = &L("top-bus");
            inbound("top-bus", [this, tb](const Record& r) {
                cap::CallArgs a;
                cap::CallResult res;
                res.time = cap::tv(bus->finish());
                call_response(eng, *tb, r, a, res);
            });
        } else if (b == "memory") {
            memory = make_memory(cfg, map);
            if (cfg.lt() && memory->dram()) memory->set_deferred_write_timing(true);
            for (const auto& r : ctx.memory) {
                if (r.address + r.bytes.size() > map.end) throw input_error("--capture", "memory", "initial image outside the memory map");
                std::memcpy(memory->data() + r.address, r.bytes.data(), r.bytes.size());
            }
            line_in("bus-memory", memory->target, [this](const Record& r) {
                if (r.op == Op::WriteTiming) {
                    cap::CallArgs a = args_of(r, eng.spt);
                    memory->write_timing(a.address, cap::ts(a.at));
                }
            });
        }
    }

    void codec_call(LinkData& l, const Record& r) {
        const uint32_t n = eng.spt;
        cap::CallArgs a = args_of(r, n);
        cap::CallResult res;
        std::vector<uint32_t> words(n);
        std::unique_ptr<TileFunctions> fns;
        if (a.has_fns) {
            fns = std::make_unique<TileFunctions>();
            std::memset(fns->index, 0, sizeof fns->index);
        }
        CodecPort::Tile t;
        t.words = words.data();
        t.fns = fns.get();
        switch (r.op) {
            case Op::Load: {
                res.time = cap::tv(codec->load(uint32_t(a.tile), a.header, t, cap::ts(a.at)));
                res.words = words;
                if (fns) { res.fns.fns = fns->fns; std::memcpy(res.fns.index, fns->index, n); }
                res.refs_valid = t.refs_valid;
                res.ref_lo = t.ref_lo;
                res.ref_hi = t.ref_hi;
                break;
            }
            case Op::Store: {
                std::copy(a.words.begin(), a.words.end(), words.begin());
                if (fns) { fns->fns = a.fns.fns; std::memcpy(fns->index, a.fns.index, n); }
                TileHeader now = a.header;
                res.time = cap::tv(codec->store(uint32_t(a.tile), a.header, t, a.has_hint ? &a.hint : nullptr, cap::ts(a.at), now));
                res.now = now;
                res.words = words;
                if (fns) { res.fns.fns = fns->fns; std::memcpy(res.fns.index, fns->index, n); }
                break;
            }
            case Op::BeginTile: codec->begin_tile(uint32_t(a.tile)); break;
            case Op::EndTile: codec->end_tile(); break;
            case Op::MergeFunction: codec->merge_function(uint32_t(a.tile), a.has_function ? &a.function : nullptr, a.written.data()); break;
            default: break;
        }
        call_response(eng, l, r, a, res);
    }

    // The top-level inbound transactions, each at its kernel time.
    void drive() {
        std::stable_sort(eng.in.begin(), eng.in.end(),
                         [](const Engine::Inbound& x, const Engine::Inbound& y) { return x.rec->seq_begin < y.rec->seq_begin; });
        while (!eng.stopped && eng.next_in < eng.in.size()) {
            const Record& r = *eng.in[eng.next_in].rec;
            const sc_time t = cap::ts(r.now);
            if (t > sc_time_stamp()) wait(t - sc_time_stamp());
            eng.deliver_until(r.seq_begin + 1);
        }
    }
};

std::vector<std::string> capture_files(const std::string& path) {
    namespace fs = std::filesystem;
    std::vector<std::string> files;
    std::error_code ec;
    if (fs::is_directory(path, ec)) {
        for (const auto& e : fs::directory_iterator(path))
            if (e.path().extension() == capfmt::kExtension) files.push_back(e.path().string());
        std::sort(files.begin(), files.end());
        if (files.empty()) throw input_error(path, "", "no " + std::string(capfmt::kExtension) + " files in the capture folder");
    } else if (fs::exists(path, ec)) {
        files.push_back(path);
    } else {
        throw input_error(path, "", "no such capture file or folder");
    }
    return files;
}

}  // namespace

ReplayResult replay_block(const ReplayOptions& opt, const ReplayTamper& tamper) {
    std::map<std::string, LinkData> links;
    std::string run_id, first_file;
    nlohmann::json header;
    for (const auto& f : capture_files(opt.capture)) {
        capfmt::LinkFile lf = capfmt::read_file(f);
        const std::string name = lf.header["link"].get<std::string>();
        const std::string rid = lf.header.value("run_id", "");
        if (run_id.empty()) { run_id = rid; first_file = f; header = lf.header; }
        else if (rid != run_id)
            throw input_error(f, "run_id", "this file is from another run than " + first_file + " (" + rid + " vs " + run_id + ")");
        if (links.count(name)) throw input_error(f, "link", "link " + name + " appears in two files");
        LinkData& l = links[name];
        l.name = name;
        l.kind = cap::kind_of_link(name);
        l.file = std::move(lf);
    }
    const std::string hfile = first_file;
    if (!header.contains("config") || !header["config"].is_object()) throw input_error(hfile, "config", "the header has no configuration");
    nlohmann::json resolved = header["config"];
    for (const auto& s : opt.sets) apply_set(resolved, s);
    const Config cfg = parse_config(resolved, hfile + (opt.sets.empty() ? "" : " + --set"));
    check_capture_supported(cfg);
    const BlockLinks bl = block_links(cfg, opt.block);
    for (const auto* v : {&bl.inbound, &bl.outbound})
        for (const auto& n : *v)
            if (!links.count(n))
                throw input_error(opt.capture, n, "the capture has no file of link " + n + ", which block " + opt.block +
                                                      " needs (capture it with --capture all or --capture " + n + ")");
    for (const auto& n : bl.inbound) links[n].inbound = true;
    // Links of other blocks take no part.
    for (auto it = links.begin(); it != links.end();) {
        const bool mine = std::find(bl.inbound.begin(), bl.inbound.end(), it->first) != bl.inbound.end() ||
                          std::find(bl.outbound.begin(), bl.outbound.end(), it->first) != bl.outbound.end();
        it = mine ? std::next(it) : links.erase(it);
    }
    const auto& sc = header["scene"];
    const int width = sc.value("width", 0), height = sc.value("height", 0);
    if (width <= 0 || height <= 0) throw input_error(hfile, "scene.width", "missing or not positive");
    const TileGeometry geo = make_tile_geometry(cfg, width, height);
    if (uint32_t(geo.samples_per_tile()) != header.value("samples_per_tile", 0u))
        throw input_error(hfile, "samples_per_tile", "does not match the configuration's tiles");
    cap::Context ctx;
    try {
        ctx = cap::decode_context(links.begin()->second.file.context);
        if (links.count("bus-memory")) ctx.memory = cap::decode_context(links.at("bus-memory").file.context).memory;
    } catch (const capfmt::DecodeError& e) {
        throw input_error(hfile, "context", std::string("corrupt: ") + e.what());
    }
    Scene scene;
    if (opt.block == "frontend") {
        const std::string src = sc.value("source", "");
        scene = src == "<embedded>" ? default_scene() : load_scene_file(src);
        scene = resolve_scene_size(scene, cfg);
    }

    Engine eng;
    eng.opt = opt;
    eng.tamper = tamper;
    eng.spt = uint32_t(geo.samples_per_tile());
    eng.result.block = opt.block;
    // sc_stop() after a divergence is ours: no "simulation stopped" banner.
    sc_report_handler::set_actions("/OSCI/SystemC", SC_INFO, SC_DO_NOTHING);
    auto h = std::make_unique<Harness>("replay", eng, cfg, links, geo, ctx, &scene, opt.block);
    try {
        sc_start();
    } catch (const std::exception& e) {
        if (!eng.stopped) throw;  // after a divergence the block may trip over its own state
    }
    // Everything recorded must have happened.
    if (!eng.stopped) {
        for (auto& [name, l] : links) {
            if (l.inbound) continue;
            if (l.cursor < l.file.records.size()) {
                const Record& r = l.file.records[l.cursor];
                eng.diverge(l, &r, r.index, "request", "transaction",
                            std::string(capfmt::op_name(r.op)) + " at " + Engine::ns(r.now + r.delay_in), "none (the block sent " +
                                                                                                       std::to_string(l.cursor) + ")");
                break;
            }
        }
        if (eng.next_in < eng.in.size() && !eng.stopped) {
            const Engine::Inbound& x = eng.in[eng.next_in];
            eng.diverge(*x.link, x.rec, x.rec->index, "request", "transaction", "delivered", "not reached (the replay ended early)");
        }
    }
    for (auto& [name, l] : links) eng.result.per_link[name] = l.file.records.size();
    (void)h.release();  // SystemC objects stay alive until the process ends
    return eng.result;
}

int cmd_replay(const ReplayOptions& opt) {
    ReplayResult r = replay_block(opt);
    if (!opt.out.empty()) {
        std::filesystem::create_directories(opt.out);
        std::ofstream f(opt.out + "/replay.json");
        f << r.json().dump(2) << "\n";
        if (!f) throw std::runtime_error("cannot write " + opt.out + "/replay.json");
    }
    uint64_t n = 0;
    for (auto& [k, v] : r.per_link) n += v;
    if (r.first.found) {
        std::cerr << "stochz: replay " << opt.block << ": " << r.first.text() << "\n";
        return 1;
    }
    if (!opt.quiet)
        std::cout << "replay " << opt.block << ": " << n << " recorded transactions on " << r.per_link.size()
                  << " links, " << r.driven << " driven, " << r.compared << " compared: all match"
                  << (opt.ignore_times ? " (times ignored)" : "") << "\n";
    return 0;
}

}  // namespace stochz
