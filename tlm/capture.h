// Transaction capture (`stochz run --capture LINK[,LINK...]|all`,
// docs/CAPTURE.md). The system top binds every link through bind_pipe /
// bind_line: without a capture they bind directly (nothing in between, no
// cost); with one, a tap module sits on each captured link, records the
// request as the initiator made it, forwards it, and records what came
// back, with the kernel time and the annotated delays, into
// OUT/capture/<link>.stzcap. The links that are method calls rather than
// sockets (cache flush, the codec's drops, the depth cache's evictions, the
// pre-cache codec's load/store, the DRAM write timing) are recorded by the
// wrappers below, which the top puts around those calls.
//
// Link names are "<initiator>-<target>" with the instance names of the top
// (CONTRACT.md); "top" is the system top (flush at the frame's end).
#pragma once
#include <functional>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <systemc>
#include <tlm>
#include <tlm_utils/simple_initiator_socket.h>
#include <tlm_utils/simple_target_socket.h>

#include "rtl_models/scene.h"
#include "tlm/capture_links.h"
#include "tlm/codec_port.h"
#include "tlm/config.h"
#include "tlm/memory_map.h"
#include "tlm/pipe_socket.h"

namespace stochz {

class CacheBlock;
class MemoryBus;

// Throws an InputError (exit 2) for a configuration the capture cannot
// record completely (timing.mode=at, ORACLE / TZSLICE / PACKED ZMASK HiZ,
// the hybrid codec): their blocks talk through channels that are no link.
void check_capture_supported(const Config& cfg);

class Capture {
public:
    // links: names, or {"all"}; dir: where the files go (a staging folder the
    // CLI moves to OUT/capture/ once the run succeeded).
    Capture(const std::string& dir, const std::vector<std::string>& links, const Config& cfg,
            const nlohmann::json& resolved, const Scene& scene, const TileGeometry& geo, const DepthGlobals& globals);
    ~Capture();

    // Registers the link (so `all` and unknown names can be checked) and says
    // whether it is recorded.
    bool wants(const std::string& link);

    template <class T>
    void bind_pipe(const std::string& link, PipeInitiatorSocket<T>& from, PipeTargetSocket<T>& to);
    template <class From, class To>
    void bind_line(const std::string& link, From& from, To& to);

    // Method-call links, recorded around the call (the top calls these).
    sc_core::sc_time flush(const std::string& link, CacheBlock& cache, const sc_core::sc_time& at);
    sc_core::sc_time finish(MemoryBus& bus);
    void write_timing(uint64_t addr, const sc_core::sc_time& at, const std::function<void()>& call);
    void evict(uint64_t addr, uint32_t bytes, const sc_core::sc_time& at, const std::function<void()>& call);
    void observe_drops(CacheBlock& depth_cache);  // codec-depth_cache drops
    // The depth unit's codec port: a recording stand-in in front of `real`, or `real`.
    CodecPort* codec_port(CodecPort* real);

    // After the top is built and the memory fast-cleared: checks the names
    // asked for and opens the files (the memory's initial image goes into
    // the context of the links into `memory`).
    void start(const uint8_t* memory, const MemoryMap& map);
    // After the frame: trailers written, files complete.
    void close();
    uint64_t records() const;
    uint64_t bytes() const;
    std::vector<std::string> recorded_links() const;

    // One recorded link (used by the taps).
    struct Link;

private:
    Link* link(const std::string& name);
    template <class T> struct PipeTap;
    struct LineTap;
    struct CodecTap;
    std::string dir_;
    std::set<std::string> asked_;
    bool all_ = false;
    std::vector<std::string> seen_;
    std::map<std::string, std::unique_ptr<Link>> links_;
    std::vector<std::unique_ptr<sc_core::sc_module>> taps_;
    std::unique_ptr<CodecTap> codec_tap_;
    nlohmann::json base_header_;
    cap::Context ctx_;
    uint32_t spt_;
    uint64_t seq_ = 0;
    bool started_ = false;
};

// The binding helpers of the system top: direct without a capture.
template <class T>
void bind_pipe(Capture* cap, const std::string& link, PipeInitiatorSocket<T>& from, PipeTargetSocket<T>& to) {
    if (cap && cap->wants(link)) cap->bind_pipe(link, from, to);
    else from.bind(to);
}
template <class From, class To>
void bind_line(Capture* cap, const std::string& link, From& from, To& to) {
    if (cap && cap->wants(link)) cap->bind_line(link, from, to);
    else from.bind(to);
}

// ---- implementation of the taps -----------------------------------------------------

struct Capture::Link {
    std::string name, initiator, target;
    cap::LinkKind kind;
    std::unique_ptr<capfmt::Writer> writer;
    uint64_t* seq;
    uint32_t spt;
    // Tile links: the setup last written (a new one when the triangle changes).
    uint32_t last_triangle = UINT32_MAX;
    const TriangleSetup* last_setup = nullptr;
    capfmt::Bytes last_setup_bytes;
    std::vector<capfmt::Record> open;  // calls in progress on this link (at most a few deep)

    capfmt::Record& begin(capfmt::Op op, const sc_core::sc_time& delay_in, capfmt::Bytes req) {
        open.emplace_back();
        capfmt::Record& r = open.back();
        r.op = op;
        r.seq_begin = (*seq)++;
        r.now = sc_core::sc_time_stamp().value();
        r.delay_in = delay_in.value();
        r.req = std::move(req);
        return r;
    }
    void end(const sc_core::sc_time& delay_out, capfmt::Bytes resp) {
        capfmt::Record& r = open.back();
        r.seq_end = (*seq)++;
        r.delay_out = delay_out.value();
        r.resp = std::move(resp);
        writer->write(r);
        open.pop_back();
    }
    void setup_of(const TileTxn& t);
};

template <class T>
struct Capture::PipeTap : sc_core::sc_module {
    PipeTargetSocket<T> in;
    PipeInitiatorSocket<T> out;
    Link* link;
    PipeTap(sc_core::sc_module_name n, Link* l) : sc_core::sc_module(n), in("in"), out("out"), link(l) {
        in.on_receive([this](T& x, sc_core::sc_time& d) { call(x, d); });
    }
    void call(T& x, sc_core::sc_time& d) {
        if constexpr (std::is_same_v<T, TileTxn>) {
            link->setup_of(x);
            link->begin(capfmt::Op::Transport, d, cap::encode([&](auto& v) { cap::req_fields(v, x, nullptr, int(link->spt)); }));
            out.send(x, d);
            link->end(d, cap::encode([&](auto& v) { cap::resp_fields(v, x); }));
        } else {
            link->begin(capfmt::Op::Transport, d, cap::encode([&](auto& v) { cap::req_fields(v, x); }));
            out.send(x, d);
            link->end(d, {});
        }
    }
};

struct Capture::LineTap : sc_core::sc_module {
    tlm_utils::simple_target_socket<LineTap> in;
    tlm_utils::simple_initiator_socket<LineTap> out;
    Link* link;
    LineTap(sc_core::sc_module_name n, Link* l);
    void b_transport(tlm::tlm_generic_payload& gp, sc_core::sc_time& d);
    unsigned int transport_dbg(tlm::tlm_generic_payload& gp);
};

template <class T>
void Capture::bind_pipe(const std::string& name, PipeInitiatorSocket<T>& from, PipeTargetSocket<T>& to) {
    Link* l = link(name);
    std::string mn = "capture_" + name;
    for (auto& c : mn) if (c == '-') c = '_';
    auto* tap = new PipeTap<T>(mn.c_str(), l);
    taps_.emplace_back(tap);
    from.bind(tap->in);
    tap->out.bind(to);
}

template <class From, class To>
void Capture::bind_line(const std::string& name, From& from, To& to) {
    Link* l = link(name);
    std::string mn = "capture_" + name;
    for (auto& c : mn) if (c == '-') c = '_';
    auto* tap = new LineTap(mn.c_str(), l);
    taps_.emplace_back(tap);
    from.bind(tap->in);
    tap->out.bind(to);
}

}  // namespace stochz
