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
#include <vector>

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
        if (head_ < busy_.size() && s >= last_end_) {
            if (s == last_end_) busy_.back().end = s + L;
            else busy_.push_back({s, s + L});
            last_end_ = s + L;
            busy_total_ += L;
            ++bookings_;
            if ((bookings_ & 255) == 0) prune(horizon);
            return arrival;
        }
        prune(horizon);
        // First interval that ends after start.
        size_t it = upper_bound(start);
        if (it != head_ && busy_[it - 1].end > start) start = busy_[it - 1].end;
        while (it < busy_.size() && busy_[it].start < start + L) {
            start = std::max(start, busy_[it].end);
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
    // Disjoint busy intervals sorted by start, touching ones merged, in a flat
    // vector: [head_, size) are live, the ones before head_ forgotten (pruned
    // from the front, compacted now and then). A tree would cost a node
    // allocation a booking on the bus's and every port's hot path.
    struct Interval { uint64_t start, end; };
    size_t upper_bound(uint64_t v) const {  // first live interval starting after v
        return size_t(std::upper_bound(busy_.begin() + long(head_), busy_.end(), v,
                                       [](uint64_t x, const Interval& i) { return x < i.start; }) - busy_.begin());
    }
    void insert(uint64_t s, uint64_t e) {
        busy_total_ += e - s;
        last_end_ = std::max(last_end_, e);
        // The new interval fits a free gap: only its two neighbours can touch it.
        const size_t i = size_t(std::lower_bound(busy_.begin() + long(head_), busy_.end(), s,
                                                 [](const Interval& iv, uint64_t x) { return iv.start < x; }) - busy_.begin());
        const bool prev = i > head_ && busy_[i - 1].end == s;
        const bool next = i < busy_.size() && busy_[i].start == e;
        if (prev && next) {
            busy_[i - 1].end = busy_[i].end;
            busy_.erase(busy_.begin() + long(i));
        } else if (prev) {
            busy_[i - 1].end = e;
        } else if (next) {
            busy_[i].start = s;
        } else {
            busy_.insert(busy_.begin() + long(i), Interval{s, e});
        }
    }
    void prune(const sc_time& horizon) {
        const uint64_t h = horizon.value();
        while (head_ < busy_.size() && busy_[head_].end < h) ++head_;
        if (head_ >= 64 && head_ * 2 >= busy_.size()) {
            busy_.erase(busy_.begin(), busy_.begin() + long(head_));
            head_ = 0;
        }
    }
    std::vector<Interval> busy_;  // kernel time units
    size_t head_ = 0;
    uint64_t last_end_ = 0;       // end of the last interval (when any is live)
    uint64_t bookings_ = 0, waited_ = 0, busy_total_ = 0;
};

// Cycles at a clock in MHz as sc_time (rounded to the kernel's resolution as
// sc_time(double, SC_NS) rounds; computed directly: this is on every tile's path).
inline sc_time cycles(double n, double clock_mhz) {
    static const double units_per_ns = 1e-9 / sc_core::sc_get_time_resolution().to_seconds();
    return sc_time::from_value(uint64_t(n * 1000.0 / clock_mhz * units_per_ns + 0.5));
}

}  // namespace stochz
