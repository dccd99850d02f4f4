// DRAM timing model core: channels, bank groups, banks, open/closed-page row
// buffers, the JEDEC-style timing set (tRCD, CL, tRP, tRAS, tWR, tWTR, tRTP,
// tCWL, tRRD, tFAW, tCCD, tRFC/tREFI) and an order-independent reservation of
// every shared resource. Untimed core: times are plain integer picoseconds.
// See docs/DRAM.md for the model, the address mapping and the preset sources.
#pragma once
#include <cstdint>
#include <map>
#include <set>
#include <string>
#include <vector>

namespace stochz {

// One speed grade / device organisation. Every duration is in picoseconds.
// Presets: see docs/DRAM.md for each figure and its source.
struct DramTiming {
    std::string name;
    int64_t tCK = 0;             // command clock period
    uint32_t beats_per_tck = 2;  // data beats per tCK: 2 (DDR4, LPDDR4, HBM2), 8 (GDDR6 WCK)
    uint32_t bus_bits = 64;      // data width of one channel
    uint32_t BL = 8;             // burst length in beats
    uint32_t banks = 16;         // banks per channel (all bank groups together)
    uint32_t bank_groups = 4;    // 1 = no bank groups (_S and _L figures then coincide)
    uint32_t row_bytes = 8192;   // page (row buffer) size of one channel

    int64_t tCL = 0;     // read command to first data beat (CAS latency)
    int64_t tCWL = 0;    // write command to first data beat
    int64_t tRCD = 0;    // ACT to column command
    int64_t tRP = 0;     // PRE to ACT (same bank)
    int64_t tRAS = 0;    // ACT to PRE (same bank)
    int64_t tWR = 0;     // end of write data to PRE (same bank)
    int64_t tRTP = 0;    // read command to PRE (same bank)
    int64_t tWTR_S = 0;  // end of write data to read command, other bank group
    int64_t tWTR_L = 0;  // ... same bank group
    int64_t tRRD_S = 0;  // ACT to ACT, other bank group
    int64_t tRRD_L = 0;  // ACT to ACT, same bank group
    int64_t tFAW = 0;    // at most four ACTs in any tFAW window (per channel)
    int64_t tCCD_S = 0;  // column to column, other bank group
    int64_t tCCD_L = 0;  // column to column, same bank group
    int64_t tRTW = 0;    // read data end to write data start (bus turnaround gap)
    int64_t tRFC = 0;    // all-bank refresh duration
    int64_t tREFI = 0;   // refresh interval; 0 disables refresh

    int64_t burst_ps() const { return int64_t(BL) * tCK / beats_per_tck; }
    uint32_t burst_bytes() const { return bus_bits * BL / 8; }
    // Bursts one request of `bytes` needs (at least one) and its data-bus time.
    uint32_t bursts_for(uint32_t bytes) const {
        uint32_t n = (bytes + burst_bytes() - 1) / burst_bytes();
        return n ? n : 1;
    }
    int64_t data_ps(uint32_t bytes) const { return int64_t(bursts_for(bytes)) * burst_ps(); }
    // Peak bandwidth of one channel in bytes per second.
    double peak_bytes_per_s() const { return double(bus_bits) / 8.0 * beats_per_tck * 1e12 / double(tCK); }
    // Unloaded read latency, command at arrival to last data beat.
    int64_t hit_ps(uint32_t bytes = 64) const { return tCL + data_ps(bytes); }
    int64_t closed_ps(uint32_t bytes = 64) const { return tRCD + hit_ps(bytes); }
    int64_t conflict_ps(uint32_t bytes = 64) const { return tRP + closed_ps(bytes); }

    // Named presets (docs/DRAM.md cites every figure).
    static DramTiming DDR4_2400();      // DDR4-2400R 16-16-16, x8 devices, 64-bit channel
    static DramTiming LPDDR4_3200();    // LPDDR4-3200, x16 channel
    static DramTiming GDDR6_16G();      // GDDR6 16 Gb/s/pin, x16 channel (typical values)
    static DramTiming HBM2();           // HBM2 2 Gb/s/pin pseudo-channel, issue-6 figures 19/31/45 ns
    static DramTiming HBM2_14_14_14();  // HBM2 2 Gb/s/pin with the 14-14-14 ns set of public simulators
};

enum class DramPagePolicy { Open, Closed };
enum class DramRowResult { Hit, Closed, Conflict };

struct DramConfig {
    DramTiming timing = DramTiming::DDR4_2400();
    uint32_t channels = 1;
    uint32_t request_bytes = 64;
    // Address fields above the request offset, most significant first, ':'
    // separated: each of row, bank, column, channel exactly once. The most
    // significant field takes all remaining address bits; the others are
    // mixed-radix digits (bit fields when their sizes are powers of two).
    std::string mapping = "row:bank:column:channel";
    bool xor_bank = false;  // bank ^= row (mod banks): permutation-based bank interleaving
    DramPagePolicy policy = DramPagePolicy::Open;
    bool stagger_refresh = true;  // channel c refreshes c*tREFI/channels later than channel 0
    // Reservations that ended more than this long before the latest arrival
    // seen are forgotten; an arrival older than that horizon is served as if
    // it arrived at the horizon (counted in DramStats::clamped_arrivals).
    uint64_t history_ps = 100'000'000;  // 100 us

    static DramConfig from(const DramTiming& t, uint32_t channels = 1) {
        DramConfig c;
        c.timing = t;
        c.channels = channels;
        return c;
    }
};

struct DramAddress {
    uint32_t channel = 0, bank = 0, bank_group = 0, column = 0;
    uint64_t row = 0;
};

struct DramAccessInfo {
    DramAddress addr;
    DramRowResult result = DramRowResult::Hit;
    bool write = false;
    bool closed_by_refresh = false;  // the open row was closed by a refresh first
    static constexpr uint64_t kNone = ~uint64_t(0);
    uint64_t arrival_ps = 0;
    uint64_t pre_ps = kNone;  // PRE command (conflicts only)
    uint64_t act_ps = kNone;  // ACT command (closed rows and conflicts)
    uint64_t col_ps = 0;      // RD/WR command
    uint64_t data_start_ps = 0, done_ps = 0;  // first data beat, end of the last
};

struct DramStats {
    uint64_t reads = 0, writes = 0, bytes = 0;
    uint64_t row_hits = 0, row_misses = 0, row_conflicts = 0;
    uint64_t refresh_closures = 0;  // row misses caused by a refresh closing the row
    uint64_t refreshes = 0;         // refresh windows begun before last_done_ps, all channels
    uint64_t clamped_arrivals = 0;
    uint64_t total_latency_ps = 0, last_done_ps = 0;
    std::vector<uint64_t> bank_busy_ps;  // [channel * banks + bank]: first command to data end
};

class DramModel {
public:
    explicit DramModel(const DramConfig& cfg);  // throws InputError on a bad config

    // Books a request arriving at arrival_ps and returns the time its last
    // data beat ends. Arrivals may come in any time order; see docs/DRAM.md.
    uint64_t access(uint64_t addr, bool write, uint64_t arrival_ps, DramAccessInfo* info = nullptr);

    DramAddress decode(uint64_t addr) const;
    DramStats stats() const;
    const DramConfig& config() const { return cfg_; }
    double peak_bytes_per_s() const { return cfg_.timing.peak_bytes_per_s() * cfg_.channels; }
    // Refresh window k >= 1 of a channel blocks commands in [start, end):
    // start = offset + k*tREFI - tRP (the precharge-all), end = offset + k*tREFI + tRFC.
    uint64_t refresh_offset_ps(uint32_t channel) const;

private:
    // Disjoint, non-touching half-open intervals [lo, hi).
    class IntervalSet {
    public:
        void add(int64_t lo, int64_t hi);
        int64_t first_free(int64_t t) const;  // least t' >= t inside no interval
        // End of an interval overlapping [lo, hi), or lo if none does.
        int64_t overlap_end(int64_t lo, int64_t hi) const;
        void prune(int64_t before);  // drops intervals ending at or before `before`
        size_t size() const { return m_.size(); }
    private:
        std::map<int64_t, int64_t> m_;
    };
    struct Bank {
        bool open = false;
        uint64_t row = 0;
        int64_t act = 0, col_ready = 0;
        int64_t last_rd = INT64_MIN / 4, last_wr_end = INT64_MIN / 4;
        int64_t act_ok = 0;  // earliest next ACT (after a precharge or a refresh)
        IntervalSet busy;    // closed-page: [ACT, precharge done) of every access
        uint64_t busy_ps = 0;
    };
    struct Channel {
        std::vector<Bank> banks;
        std::vector<IntervalSet> col_forbid;  // [dir * G + group]: forbidden column times
        std::vector<IntervalSet> act_forbid;  // [group]: forbidden ACT times (tRRD)
        std::multiset<int64_t> acts;          // ACT times (tFAW)
        int64_t refresh_off = 0;
    };
    enum Field { kRow, kBank, kColumn, kChannel };

    int64_t refresh_push(const Channel& ch, int64_t t) const;  // out of a refresh window
    int64_t next_refresh_start(const Channel& ch, int64_t t) const;  // first window start > t
    int64_t refresh_end_of(const Channel& ch, int64_t start) const;
    int64_t solve_col(const Channel& ch, bool write, uint32_t g, int64_t t) const;
    int64_t solve_act(const Channel& ch, uint32_t g, int64_t t) const;
    void book_col(Channel& ch, bool write, uint32_t g, int64_t tc);
    void book_act(Channel& ch, uint32_t g, int64_t ta);
    void prune();

    DramConfig cfg_;
    std::vector<Field> order_;  // least significant first
    std::vector<uint64_t> radix_;
    int64_t data_ps_ = 0;
    uint64_t columns_ = 0;
    std::vector<Channel> ch_;
    DramStats st_;
    int64_t floor_ = 0, max_arrival_ = 0;
    uint64_t since_prune_ = 0;
};

}  // namespace stochz
