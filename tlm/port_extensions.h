// What a depth pipeline's memory port puts on the generic payloads it sends
// (docs/LIBRARY.md, "The memory port"). All are ignorable extensions: a
// target that does not know them sees plain base-protocol transactions.
//
//   StreamTag    which of the pipeline's streams a transaction belongs to
//                (depth tiles, HiZ coarse entries, tile-table headers); the
//                built-in MemorySystem counts bytes and latencies per stream by it
//   TimingOnly   timing.mode=at: the transaction carries timing only. The
//                pipeline is functional first (docs/TIMING.md): the data has
//                already moved in program order by debug transport
//                (transport_dbg) on the same socket, so a target must not
//                copy data for these payloads (a read may fill the buffer;
//                it is ignored)
//   OutOfFrame   on the debug transport of the fast clear before a frame and
//                of the read-back after it: not the frame's traffic (the
//                capture's taps pass it unrecorded, tlm/capture.h)
//   Fence        LT frame end: TLM_IGNORE_COMMAND, asks "when is everything
//                this initiator sent done?"; a target that understands it
//                sets `answered` and `done` (the built-in bus places its
//                posted writes and answers the end of this initiator's last
//                slot); a target that does not is ignored
#pragma once
#include <cstdint>

#include <systemc>
#include <tlm>

#include "tlm/memory_map.h"

namespace stochz {

struct StreamTag : tlm::tlm_extension<StreamTag> {
    Stream stream = Stream::Depth;
    tlm::tlm_extension_base* clone() const override { return new StreamTag(*this); }
    void copy_from(const tlm::tlm_extension_base& e) override { stream = static_cast<const StreamTag&>(e).stream; }
};

struct TimingOnly : tlm::tlm_extension<TimingOnly> {
    tlm::tlm_extension_base* clone() const override { return new TimingOnly(*this); }
    void copy_from(const tlm::tlm_extension_base&) override {}
};

struct OutOfFrame : tlm::tlm_extension<OutOfFrame> {
    tlm::tlm_extension_base* clone() const override { return new OutOfFrame(*this); }
    void copy_from(const tlm::tlm_extension_base&) override {}
};

struct Fence : tlm::tlm_extension<Fence> {
    bool answered = false;
    sc_core::sc_time done;  // when the last transaction of this initiator completes
    tlm::tlm_extension_base* clone() const override { return new Fence(*this); }
    void copy_from(const tlm::tlm_extension_base& e) override { *this = static_cast<const Fence&>(e); }
};

// The stream of a transaction: its StreamTag, else the address in `map`.
inline Stream stream_of(const tlm::tlm_generic_payload& gp, const MemoryMap& map) {
    if (const StreamTag* t = gp.get_extension<StreamTag>()) return t->stream;
    return map.stream_of(gp.get_address());
}

inline bool timing_only(const tlm::tlm_generic_payload& gp) { return gp.get_extension<TimingOnly>() != nullptr; }

}  // namespace stochz
