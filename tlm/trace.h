// Transaction timeline for Perfetto / chrome://tracing (`--trace perfetto`):
// every block records what it did as a complete event (start, duration) on
// its own track, in simulated time. Off unless a run asks for it; capped so a
// huge frame cannot fill the disk (the cap and the count dropped are written
// into the trace's metadata).
#pragma once
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <systemc>

namespace stochz {

class TraceRecorder {
public:
    explicit TraceRecorder(size_t max_events) : max_events_(max_events) {}
    // The recorder of the current run, or nullptr when tracing is off.
    static TraceRecorder* active() { return active_; }
    static void set_active(TraceRecorder* r) { active_ = r; }

    // A block's track; overlapping events of one block (tiles in flight,
    // queued bus slots) are spread over lanes "name #2", "name #3", ...
    int track(const std::string& name);
    void complete(int track, const char* name, const sc_core::sc_time& start, const sc_core::sc_time& end,
                  uint64_t arg = UINT64_MAX);
    size_t events() const { return events_.size(); }
    size_t dropped() const { return dropped_; }
    // Chrome trace event format (JSON object with "traceEvents").
    std::string json() const;

private:
    struct Event { int tid; const char* name; double ts_us, dur_us; uint64_t arg; };
    struct Lane { int tid; double last_end; };
    static TraceRecorder* active_;
    size_t max_events_, dropped_ = 0;
    std::vector<std::string> tracks_;              // block tracks
    std::vector<std::vector<Lane>> lanes_;         // per block track
    std::vector<std::string> tid_names_;
    std::vector<Event> events_;
};

}  // namespace stochz
