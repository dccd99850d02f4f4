// Shared pieces of the block testbenches (driver -> module under test ->
// checker). Each TEST builds one bench module on the heap, calls sc_start()
// once and checks what the sinks and models recorded.
//   MemPort      generic-payload initiator with blocking helpers at absolute times
//   TileSink     records every TileTxn (deep copies of setup and coverage)
//   TriangleSink records every TriangleTxn
//   FeedbackSink terminates a FeedbackTxn link
//   Runner       the driver thread: runs a function once in an SC_THREAD
// The sinks' accept time is a hook, so a test can model a slow consumer
// (back-pressure) or one that accepts immediately (the default).
#pragma once
#include <cstdint>
#include <cstring>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <systemc>
#include <tlm>
#include <tlm_utils/simple_initiator_socket.h>

#include "tlm/payloads.h"
#include "tlm/pipe_socket.h"
#include "tlm/timing.h"

namespace stochz {
namespace tb {

using sc_core::sc_time;
using sc_core::SC_NS;
using sc_core::SC_ZERO_TIME;

inline sc_time ns(double v) { return sc_time(v, SC_NS); }

// Accept hooks: index of the item at the sink, its arrival -> accept time.
using AcceptFn = std::function<sc_time(size_t, const sc_time&)>;

// A consumer that takes at most one item every `interval`.
inline AcceptFn min_interval(sc_time interval) {
    auto last = std::make_shared<sc_time>(SC_ZERO_TIME);
    auto have = std::make_shared<bool>(false);
    return [=](size_t, const sc_time& arrival) {
        sc_time t = arrival;
        if (*have && *last + interval > t) t = *last + interval;
        *last = t;
        *have = true;
        return t;
    };
}

// Runs `body` once in an SC_THREAD; `finished` tells the checker it got to the end.
class Runner : public sc_core::sc_module {
public:
    std::function<void()> body;
    bool finished = false;
    SC_HAS_PROCESS(Runner);
    Runner(sc_core::sc_module_name n, std::function<void()> b) : sc_module(n), body(std::move(b)) {
        SC_THREAD(run);
    }

private:
    void run() {
        body();
        finished = true;
    }
};

struct Access {
    tlm::tlm_response_status status = tlm::TLM_INCOMPLETE_RESPONSE;
    sc_time done;  // absolute: now + the returned delay
};

class MemPort : public sc_core::sc_module {
public:
    tlm_utils::simple_initiator_socket<MemPort> socket;
    explicit MemPort(sc_core::sc_module_name n) : sc_module(n), socket("socket") {}

    // Blocking transport of `len` bytes issued at absolute time `at` (>= now).
    Access access(tlm::tlm_command cmd, uint64_t addr, void* data, uint32_t len, const sc_time& at,
                  uint8_t* byte_enable = nullptr, uint32_t be_len = 0) {
        tlm::tlm_generic_payload gp;
        gp.set_command(cmd);
        gp.set_address(addr);
        gp.set_data_ptr(static_cast<uint8_t*>(data));
        gp.set_data_length(len);
        gp.set_streaming_width(len);
        gp.set_byte_enable_ptr(byte_enable);
        gp.set_byte_enable_length(be_len);
        gp.set_dmi_allowed(false);
        gp.set_response_status(tlm::TLM_INCOMPLETE_RESPONSE);
        const sc_time now = sc_core::sc_time_stamp();
        if (at < now) SC_REPORT_FATAL(name(), "access issued in the past");
        sc_time d = at - now;
        socket->b_transport(gp, d);
        return {gp.get_response_status(), now + d};
    }
    Access read(uint64_t addr, void* data, uint32_t len, const sc_time& at) {
        return access(tlm::TLM_READ_COMMAND, addr, data, len, at);
    }
    Access write(uint64_t addr, const void* data, uint32_t len, const sc_time& at) {
        return access(tlm::TLM_WRITE_COMMAND, addr, const_cast<void*>(data), len, at);
    }
    unsigned debug_read(uint64_t addr, void* data, uint32_t len) {
        tlm::tlm_generic_payload gp;
        gp.set_command(tlm::TLM_READ_COMMAND);
        gp.set_address(addr);
        gp.set_data_ptr(static_cast<uint8_t*>(data));
        gp.set_data_length(len);
        gp.set_streaming_width(len);
        return socket->transport_dbg(gp);
    }
};

struct TileRecord {
    TileTxn txn;  // setup/cov pointers cleared; use the copies below
    TriangleSetup setup;
    TileCoverage cov;
    sc_time arrival, accepted;
};

class TileSink : public sc_core::sc_module {
public:
    PipeTargetSocket<TileTxn> in;
    std::vector<TileRecord> got;
    AcceptFn accept_at;  // empty: accept on arrival

    explicit TileSink(sc_core::sc_module_name n) : sc_module(n), in("in") {
        in.on_receive([this](TileTxn& t, sc_time& d) {
            const sc_time now = sc_core::sc_time_stamp();
            TileRecord r;
            r.txn = t;
            r.txn.setup = nullptr;
            r.txn.cov = nullptr;
            if (t.setup) r.setup = *t.setup;
            if (t.cov) r.cov = *t.cov;
            r.arrival = now + d;
            r.accepted = accept_at ? accept_at(got.size(), r.arrival) : r.arrival;
            if (r.accepted < r.arrival) SC_REPORT_FATAL(name(), "accept hook went back in time");
            d = r.accepted - now;
            got.push_back(r);
        });
    }
};

struct TriangleRecord {
    TriangleTxn txn;
    sc_time arrival, accepted;
};

class TriangleSink : public sc_core::sc_module {
public:
    PipeTargetSocket<TriangleTxn> in;
    std::vector<TriangleRecord> got;
    AcceptFn accept_at;

    explicit TriangleSink(sc_core::sc_module_name n) : sc_module(n), in("in") {
        in.on_receive([this](TriangleTxn& t, sc_time& d) {
            const sc_time now = sc_core::sc_time_stamp();
            TriangleRecord r;
            r.txn = t;
            r.arrival = now + d;
            r.accepted = accept_at ? accept_at(got.size(), r.arrival) : r.arrival;
            if (r.accepted < r.arrival) SC_REPORT_FATAL(name(), "accept hook went back in time");
            d = r.accepted - now;
            got.push_back(r);
        });
    }
};

class FeedbackSink : public sc_core::sc_module {
public:
    PipeTargetSocket<FeedbackTxn> in;
    std::vector<FeedbackTxn> got;
    explicit FeedbackSink(sc_core::sc_module_name n) : sc_module(n), in("in") {
        in.on_receive([this](FeedbackTxn& f, sc_time&) { got.push_back(f); });
    }
};

// Clip-space triangle from NDC vertices (w = 1) with a render state.
inline ClipTriangle ndc_triangle(glm::vec3 a, glm::vec3 b, glm::vec3 c, const RenderState& st,
                                 uint32_t draw = 0) {
    ClipTriangle t;
    const glm::vec3 v[3] = {a, b, c};
    for (int i = 0; i < 3; ++i) t.open[i] = t.close[i] = glm::vec4(v[i], 1.0f);
    t.flags = st.flags();
    t.draw = draw;
    return t;
}

inline std::string str(const sc_time& t) { return t.to_string(); }

}  // namespace tb
}  // namespace stochz
