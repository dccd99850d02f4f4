// Queue occupancy and activity over simulated time, for stats.json
// ("series.queue.<signal>") and the VCD trace (--trace vcd).
//
// Under temporal decoupling a block knows an item's whole life at once
// (accepted at a, issued at b, done at c), and items of different blocks
// arrive out of time order. So activity is recorded as intervals and
// increments, never as "the value now":
//   interval(sig, a, b, w)  the signal is w higher over [a, b) (items in a FIFO,
//                           tiles in flight, requests waiting for the bus)
//   add(sig, t, v)          a counter steps up by v at t (bytes moved)
// stats: per bin of `bin` simulated time, the time-averaged level of each
// level signal (the mean occupancy over the bin, not a point sample).
// VCD: every change, sorted by time at the end (capped; the cap and what was
// dropped are written as a $comment).
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <systemc>

namespace stochz {

class Activity {
public:
    enum class Kind { Level, Busy, Counter };  // integer level; 1-bit level > 0; cumulative counter

    // vcd_max_events = 0: no VCD, only the binned series.
    Activity(sc_core::sc_time bin, size_t vcd_max_events);
    // The recorder of the current run (nullptr: none).
    static Activity* active() { return active_; }
    static void set_active(Activity* a) { active_ = a; }

    // `name` is "block.signal" (the VCD scope is the block). Level signals are
    // reported as series.queue.<series_key> when series_key is not empty.
    int signal(const std::string& name, Kind kind, const std::string& series_key = "");
    void interval(int sig, const sc_core::sc_time& a, const sc_core::sc_time& b, int32_t w = 1);
    void add(int sig, const sc_core::sc_time& t, int32_t v);

    void report(nlohmann::json& flat) const;  // series.queue.*
    // The VCD text ($date, $timescale, $scope, $var, $enddefinitions, #t changes).
    std::string vcd() const;
    size_t vcd_events() const { return events_.size(); }
    size_t vcd_dropped() const { return dropped_; }
    // Time-averaged level of `sig` per bin (for tests).
    std::vector<double> bins(int sig) const;

private:
    struct Sig { std::string name, series_key; Kind kind; std::vector<double> area; };  // area: level x ps per bin
    struct Event { uint64_t t; int32_t sig, delta; };
    static Activity* active_;
    void integrate(Sig& s, uint64_t a, uint64_t b, int32_t w);
    uint64_t bin_;  // kernel time units
    size_t max_events_, dropped_ = 0;
    std::vector<Sig> sigs_;
    std::vector<Event> events_;
};

}  // namespace stochz
