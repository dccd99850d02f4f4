#include "tlm/trace.h"

#include <algorithm>
#include <cstdio>

#include <nlohmann/json.hpp>

namespace stochz {

TraceRecorder* TraceRecorder::active_ = nullptr;

int TraceRecorder::track(const std::string& name) {
    for (size_t i = 0; i < tracks_.size(); ++i)
        if (tracks_[i] == name) return int(i);
    tracks_.push_back(name);
    lanes_.emplace_back();
    return int(tracks_.size() - 1);
}

void TraceRecorder::complete(int track, const char* name, const sc_core::sc_time& start, const sc_core::sc_time& end,
                             uint64_t arg) {
    if (events_.size() >= max_events_) { ++dropped_; return; }
    double s = start.to_seconds() * 1e6, e = end.to_seconds() * 1e6;
    if (e < s) e = s;
    // First lane of this block free at the event's start; a new lane if none (at most 32).
    auto& lanes = lanes_[size_t(track)];
    Lane* lane = nullptr;
    for (auto& l : lanes)
        if (l.last_end <= s) { lane = &l; break; }
    if (!lane) {
        if (lanes.size() < 32) {
            int tid = int(tid_names_.size());
            tid_names_.push_back(lanes.empty() ? tracks_[size_t(track)]
                                               : tracks_[size_t(track)] + " #" + std::to_string(lanes.size() + 1));
            lanes.push_back({tid, 0.0});
            lane = &lanes.back();
        } else {
            lane = &lanes.front();
        }
    }
    lane->last_end = std::max(lane->last_end, e);
    events_.push_back({lane->tid, name, s, e - s, arg});
}

std::string TraceRecorder::json() const {
    // Written by hand: millions of events would make a DOM slow and large.
    std::string out = "{\"displayTimeUnit\":\"ns\",\"otherData\":{\"timebase\":\"simulated\",\"events\":" +
                      std::to_string(events_.size()) + ",\"dropped\":" + std::to_string(dropped_) +
                      ",\"max_events\":" + std::to_string(max_events_) + "},\"traceEvents\":[";
    char buf[256];
    bool first = true;
    for (size_t i = 0; i < tid_names_.size(); ++i) {
        out += first ? "" : ",";
        first = false;
        out += "{\"ph\":\"M\",\"name\":\"thread_name\",\"pid\":1,\"tid\":" + std::to_string(i) +
               ",\"args\":{\"name\":" + nlohmann::json(tid_names_[i]).dump() + "}}";
    }
    for (const Event& e : events_) {
        if (e.arg == UINT64_MAX)
            std::snprintf(buf, sizeof buf, ",{\"ph\":\"X\",\"pid\":1,\"tid\":%d,\"name\":\"%s\",\"ts\":%.6f,\"dur\":%.6f}",
                          e.tid, e.name, e.ts_us, e.dur_us);
        else
            std::snprintf(buf, sizeof buf,
                          ",{\"ph\":\"X\",\"pid\":1,\"tid\":%d,\"name\":\"%s\",\"ts\":%.6f,\"dur\":%.6f,\"args\":{\"id\":%llu}}",
                          e.tid, e.name, e.ts_us, e.dur_us, (unsigned long long)e.arg);
        if (first && buf[0] == ',') out += buf + 1, first = false;
        else out += buf;
    }
    out += "]}\n";
    return out;
}

}  // namespace stochz
