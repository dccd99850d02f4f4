// Timing primitives shared by the modules. Times are absolute sc_time
// (sc_time_stamp() + the annotated delay of loosely-timed transport).
//
// InOrderPipe: an in-order block with an input FIFO of `fifo_depth`, one
//   issue every `interval`, and at most `in_flight` items between issue and
//   retire. accept() is when the FIFO takes an item (back-pressure to the
//   sender); issue() when the block starts it; retire() when it is done.
// SlotCalendar: a shared resource (bus, port) booked by time slot. Requests
//   need not arrive in time order (temporal decoupling makes them arrive out
//   of order): each books the first free gap at or after its arrival, so one
//   initiator's future never blocks another's past.
#pragma once
#include <algorithm>
#include <deque>
#include <map>

#include <systemc>

namespace stochz {

using sc_core::sc_time;
using sc_core::SC_ZERO_TIME;

inline sc_time max_t(const sc_time& a, const sc_time& b) { return a > b ? a : b; }

class InOrderPipe {
public:
    InOrderPipe(size_t fifo_depth, size_t in_flight, sc_time interval)
        : fifo_depth_(fifo_depth), in_flight_(in_flight), interval_(interval) {}

    sc_time accept(const sc_time& arrival) {
        sc_time t = arrival;
        if (issued_.size() >= fifo_depth_) t = max_t(t, issued_[issued_.size() - fifo_depth_]);
        return t;
    }
    // ready: anything else the item waits for (e.g. an interlock).
    sc_time issue(const sc_time& accepted, const sc_time& ready = SC_ZERO_TIME) {
        sc_time t = max_t(accepted, ready);
        if (have_last_) t = max_t(t, last_issue_ + interval_);
        if (retired_.size() >= in_flight_) t = max_t(t, retired_[retired_.size() - in_flight_]);
        last_issue_ = t;
        have_last_ = true;
        push(issued_, t, fifo_depth_);
        return t;
    }
    void retire(const sc_time& t) {
        push(retired_, t, in_flight_);
        last_retire_ = max_t(last_retire_, t);
    }
    sc_time last_retire() const { return last_retire_; }

private:
    static void push(std::deque<sc_time>& q, const sc_time& t, size_t keep) {
        q.push_back(t);
        if (q.size() > keep) q.pop_front();
    }
    size_t fifo_depth_, in_flight_;
    sc_time interval_;
    sc_time last_issue_, last_retire_;
    bool have_last_ = false;
    std::deque<sc_time> issued_, retired_;
};

class SlotCalendar {
public:
    // Books `length` at the first free gap starting at or after `arrival`;
    // returns the start. Intervals ending before `horizon` are forgotten
    // (no request can arrive before the global time).
    sc_time book(const sc_time& arrival, const sc_time& length, const sc_time& horizon) {
        const uint64_t s = arrival.value();
        uint64_t start = s;
        const uint64_t L = length.value();
        if (L == 0) return arrival;
        // Fast path: at or after everything booked (the common case): extend
        // or append the last interval without a search.
        if (!busy_.empty() && s >= last_end_) {
            auto last = std::prev(busy_.end());
            if (s == last_end_) last->second = s + L;
            else busy_.emplace_hint(busy_.end(), s, s + L);
            last_end_ = s + L;
            busy_total_ += L;
            ++bookings_;
            if ((bookings_ & 255) == 0) prune(horizon);
            return arrival;
        }
        prune(horizon);
        // First interval that ends after start.
        auto it = busy_.upper_bound(start);
        if (it != busy_.begin()) {
            auto prev = std::prev(it);
            if (prev->second > start) start = prev->second;
        }
        while (it != busy_.end() && it->first < start + L) {
            start = std::max(start, it->second);
            ++it;
        }
        insert(start, start + L);
        ++bookings_;
        waited_ += start - s;
        return sc_time::from_value(start);
    }
    uint64_t bookings() const { return bookings_; }
    // Sum of waiting time, in kernel time units.
    uint64_t waited_value() const { return waited_; }
    uint64_t busy_value() const { return busy_total_; }

private:
    void insert(uint64_t s, uint64_t e) {
        busy_total_ += e - s;
        last_end_ = std::max(last_end_, e);
        auto it = busy_.lower_bound(s);
        // merge with neighbours that touch
        if (it != busy_.begin()) {
            auto prev = std::prev(it);
            if (prev->second == s) { s = prev->first; busy_.erase(prev); }
        }
        it = busy_.find(e);
        if (it != busy_.end()) { e = it->second; busy_.erase(it); }
        busy_[s] = e;
    }
    void prune(const sc_time& horizon) {
        uint64_t h = horizon.value();
        while (!busy_.empty() && busy_.begin()->second < h) busy_.erase(busy_.begin());
    }
    std::map<uint64_t, uint64_t> busy_;  // start -> end (kernel time units)
    uint64_t last_end_ = 0;              // end of the last interval (busy_ non-empty)
    uint64_t bookings_ = 0, waited_ = 0, busy_total_ = 0;
};

// Cycles at a clock in MHz as sc_time (rounded to the kernel's resolution as
// sc_time(double, SC_NS) rounds; computed directly: this is on every tile's path).
inline sc_time cycles(double n, double clock_mhz) {
    static const double units_per_ns = 1e-9 / sc_core::sc_get_time_resolution().to_seconds();
    return sc_time::from_value(uint64_t(n * 1000.0 / clock_mhz * units_per_ns + 0.5));
}

}  // namespace stochz
