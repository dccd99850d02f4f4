#include "rtl_models/dram_model.h"

#include <algorithm>
#include <iterator>

#include "rtl_models/errors.h"

namespace stochz {

namespace {

DramTiming base(const char* name, int64_t tck, uint32_t beats, uint32_t bus_bits, uint32_t bl,
                uint32_t banks, uint32_t groups, uint32_t row_bytes) {
    DramTiming t;
    t.name = name;
    t.tCK = tck;
    t.beats_per_tck = beats;
    t.bus_bits = bus_bits;
    t.BL = bl;
    t.banks = banks;
    t.bank_groups = groups;
    t.row_bytes = row_bytes;
    return t;
}

}  // namespace

// JESD79-4 DDR4-2400R (16-16-16); nCK figures rounded up from the ns minima
// the way JEDEC does. Cross-checked against Ramulator 2's DDR4_2400R preset.
DramTiming DramTiming::DDR4_2400() {
    DramTiming t = base("DDR4-2400R", 833, 2, 64, 8, 16, 4, 8192);
    auto c = [](int64_t n) { return n * 833; };
    t.tCL = c(16);
    t.tCWL = c(12);
    t.tRCD = c(16);
    t.tRP = c(16);
    t.tRAS = c(39);     // 32 ns
    t.tWR = c(18);      // 15 ns
    t.tRTP = c(9);      // max(4 nCK, 7.5 ns)
    t.tWTR_S = c(3);    // max(2 nCK, 2.5 ns)
    t.tWTR_L = c(9);    // max(4 nCK, 7.5 ns)
    t.tRRD_S = c(4);    // x8 (1 KB page): max(4 nCK, 3.3 ns)
    t.tRRD_L = c(6);    // x8: max(4 nCK, 4.9 ns)
    t.tFAW = c(26);     // x8: max(20 nCK, 21 ns)
    t.tCCD_S = c(4);
    t.tCCD_L = c(6);    // max(5 nCK, 5 ns)
    t.tRTW = c(2);      // bus turnaround (typical)
    t.tRFC = 350'000;   // 8 Gb, tRFC1
    t.tREFI = 7'800'000;
    return t;
}

// JESD209-4 LPDDR4-3200, one x16 channel, BL16; no bank groups.
DramTiming DramTiming::LPDDR4_3200() {
    DramTiming t = base("LPDDR4-3200", 625, 2, 16, 16, 8, 1, 2048);
    auto c = [](int64_t n) { return n * 625; };
    t.tCL = c(28);      // RL 28 (DBI off)
    t.tCWL = c(14);     // WL 14 (set A)
    t.tRCD = 18'000;
    t.tRP = 18'000;     // tRPpb
    t.tRAS = 42'000;
    t.tWR = 18'000;
    t.tRTP = 7'500;
    t.tWTR_S = t.tWTR_L = 10'000;
    t.tRRD_S = t.tRRD_L = 10'000;
    t.tFAW = 40'000;
    t.tCCD_S = t.tCCD_L = c(8);  // BL16 / 2
    t.tRTW = c(4);      // bus turnaround (typical)
    t.tRFC = 280'000;   // tRFCab, 8 Gb per channel
    t.tREFI = 3'904'000;
    return t;
}

// GDDR6 at 16 Gb/s/pin: CK 2 GHz, 8 data beats per CK, x16 channel, BL16.
// Typical values (see docs/DRAM.md): the core timings are device-specific.
DramTiming DramTiming::GDDR6_16G() {
    DramTiming t = base("GDDR6-16G", 500, 8, 16, 16, 16, 4, 2048);
    auto c = [](int64_t n) { return n * 500; };
    t.tCL = c(28);
    t.tCWL = c(7);
    t.tRCD = c(30);
    t.tRP = c(30);
    t.tRAS = c(61);
    t.tWR = c(30);
    t.tRTP = c(5);
    t.tWTR_S = c(11);
    t.tWTR_L = c(13);
    t.tRRD_S = c(8);
    t.tRRD_L = c(8);
    t.tFAW = c(32);
    t.tCCD_S = c(2);
    t.tCCD_L = c(3);
    t.tRTW = c(2);
    t.tRFC = 210'000;
    t.tREFI = 1'900'000;
    return t;
}

// HBM2 2 Gb/s/pin (1 GHz CK), one 64-bit pseudo-channel, BL4: a 64-byte
// request is two bursts, 4 ns. Core timings chosen to give issue 6's
// 19 / 31 / 45 ns (docs/DRAM.md explains the choice).
DramTiming DramTiming::HBM2() {
    DramTiming t = base("HBM2-2G", 1000, 2, 64, 4, 16, 4, 1024);
    t.tCL = 15'000;
    t.tCWL = 4'000;
    t.tRCD = 12'000;
    t.tRP = 14'000;
    t.tRAS = 33'000;
    t.tWR = 16'000;
    t.tRTP = 4'000;
    t.tWTR_S = 6'000;
    t.tWTR_L = 8'000;
    t.tRRD_S = 4'000;
    t.tRRD_L = 6'000;
    t.tFAW = 30'000;
    t.tCCD_S = 2'000;
    t.tCCD_L = 4'000;
    t.tRTW = 2'000;
    t.tRFC = 350'000;   // 8 Gb
    t.tREFI = 3'900'000;
    return t;
}

DramTiming DramTiming::HBM2_14_14_14() {
    DramTiming t = HBM2();
    t.name = "HBM2-2G-14-14-14";
    t.tCL = 14'000;
    t.tRCD = 14'000;
    t.tRP = 14'000;
    t.tRAS = 34'000;
    return t;
}

// ---------------------------------------------------------------- IntervalSet

void DramModel::IntervalSet::add(int64_t lo, int64_t hi) {
    if (lo >= hi) return;
    auto it = m_.upper_bound(lo);
    if (it != m_.begin()) {
        auto p = std::prev(it);
        if (p->second >= lo) {
            lo = p->first;
            hi = std::max(hi, p->second);
            it = m_.erase(p);
        }
    }
    while (it != m_.end() && it->first <= hi) {
        hi = std::max(hi, it->second);
        it = m_.erase(it);
    }
    m_.emplace(lo, hi);
}

int64_t DramModel::IntervalSet::first_free(int64_t t) const {
    auto it = m_.upper_bound(t);
    if (it == m_.begin()) return t;
    --it;
    return it->second > t ? it->second : t;  // touching intervals are merged
}

int64_t DramModel::IntervalSet::overlap_end(int64_t lo, int64_t hi) const {
    auto it = m_.upper_bound(lo);
    if (it != m_.begin()) {
        auto p = std::prev(it);
        if (p->second > lo) return p->second;
    }
    if (it != m_.end() && it->first < hi) return it->second;
    return lo;
}

void DramModel::IntervalSet::prune(int64_t before) {
    auto it = m_.begin();
    while (it != m_.end() && it->second <= before) it = m_.erase(it);
}

// ---------------------------------------------------------------- DramModel

DramModel::DramModel(const DramConfig& cfg) : cfg_(cfg) {
    const DramTiming& t = cfg_.timing;
    auto bad = [&](const std::string& field, const std::string& what) {
        return input_error("dram config", field, what);
    };
    if (cfg_.channels == 0) throw bad("channels", "must be at least 1");
    if (t.tCK <= 0 || t.beats_per_tck == 0 || t.BL == 0 || t.bus_bits == 0 || t.bus_bits % 8)
        throw bad(t.name, "tCK, beats_per_tck, BL and bus_bits must be positive (bus_bits whole bytes)");
    if (t.banks == 0 || t.bank_groups == 0 || t.banks % t.bank_groups)
        throw bad(t.name, "banks must be a positive multiple of bank_groups");
    if (cfg_.request_bytes == 0 || t.row_bytes < cfg_.request_bytes || t.row_bytes % cfg_.request_bytes)
        throw bad("request_bytes", "must divide the row size");
    if (t.tREFI < 0 || (t.tREFI > 0 && t.tREFI <= t.tRFC + t.tRP))
        throw bad(t.name, "tREFI must be 0 (no refresh) or exceed tRFC + tRP");
    if (cfg_.xor_bank && (t.banks & (t.banks - 1)))
        throw bad("xor_bank", "needs a power-of-two bank count");

    // Mapping: most significant first in the string; stored least significant first.
    std::vector<Field> msb_first;
    std::string m = cfg_.mapping;
    size_t pos = 0;
    while (pos <= m.size()) {
        size_t e = m.find(':', pos);
        if (e == std::string::npos) e = m.size();
        std::string f = m.substr(pos, e - pos);
        if (f == "row") msb_first.push_back(kRow);
        else if (f == "bank") msb_first.push_back(kBank);
        else if (f == "column" || f == "col") msb_first.push_back(kColumn);
        else if (f == "channel" || f == "ch") msb_first.push_back(kChannel);
        else throw bad("mapping", "unknown field '" + f + "' in '" + m + "'");
        pos = e + 1;
    }
    if (msb_first.size() != 4) throw bad("mapping", "needs row, bank, column and channel once each");
    for (Field f : {kRow, kBank, kColumn, kChannel})
        if (std::count(msb_first.begin(), msb_first.end(), f) != 1)
            throw bad("mapping", "needs row, bank, column and channel once each");
    order_.assign(msb_first.rbegin(), msb_first.rend());

    columns_ = t.row_bytes / cfg_.request_bytes;
    data_ps_ = t.data_ps(cfg_.request_bytes);
    const uint64_t rows_radix = 0;  // the most significant field is unbounded
    for (size_t i = 0; i < order_.size(); ++i) {
        uint64_t r = order_[i] == kBank ? t.banks : order_[i] == kColumn ? columns_
                   : order_[i] == kChannel ? cfg_.channels : rows_radix;
        if (i + 1 == order_.size()) r = 0;
        else if (r == 0) throw bad("mapping", "row must be the most significant field");
        radix_.push_back(r);
    }

    ch_.resize(cfg_.channels);
    for (uint32_t c = 0; c < cfg_.channels; ++c) {
        Channel& ch = ch_[c];
        ch.banks.resize(t.banks);
        ch.col_forbid.resize(2 * t.bank_groups);
        ch.act_forbid.resize(t.bank_groups);
        ch.refresh_off = int64_t(refresh_offset_ps(c));
    }
    st_.bank_busy_ps.assign(size_t(cfg_.channels) * t.banks, 0);
}

uint64_t DramModel::refresh_offset_ps(uint32_t channel) const {
    if (!cfg_.stagger_refresh || cfg_.timing.tREFI == 0) return 0;
    return uint64_t(cfg_.timing.tREFI) * channel / cfg_.channels;
}

DramAddress DramModel::decode(uint64_t addr) const {
    uint64_t v = addr / cfg_.request_bytes;
    DramAddress a;
    for (size_t i = 0; i < order_.size(); ++i) {
        uint64_t digit = v;
        if (radix_[i]) {
            digit = v % radix_[i];
            v /= radix_[i];
        }
        switch (order_[i]) {
        case kRow: a.row = digit; break;
        case kBank: a.bank = uint32_t(digit); break;
        case kColumn: a.column = uint32_t(digit); break;
        case kChannel: a.channel = uint32_t(digit); break;
        }
    }
    const uint32_t banks = cfg_.timing.banks;
    if (cfg_.xor_bank) a.bank = uint32_t((a.bank ^ a.row) & (banks - 1));
    a.bank_group = a.bank % cfg_.timing.bank_groups;
    return a;
}

// Window k >= 1 blocks [off + k*tREFI - tRP, off + k*tREFI + tRFC).
int64_t DramModel::refresh_push(const Channel& ch, int64_t t) const {
    const DramTiming& T = cfg_.timing;
    if (T.tREFI == 0) return t;
    int64_t x = t - ch.refresh_off + T.tRP;
    if (x < 0) return t;
    int64_t k = x / T.tREFI;
    if (k < 1) return t;
    int64_t end = ch.refresh_off + k * T.tREFI + T.tRFC;
    return t < end ? end : t;
}

int64_t DramModel::next_refresh_start(const Channel& ch, int64_t t) const {
    const DramTiming& T = cfg_.timing;
    if (T.tREFI == 0) return INT64_MAX;
    int64_t x = t - ch.refresh_off + T.tRP;
    int64_t k = x < 0 ? 1 : x / T.tREFI + 1;
    if (k < 1) k = 1;
    return ch.refresh_off + k * T.tREFI - T.tRP;
}

int64_t DramModel::refresh_end_of(const Channel& /*ch*/, int64_t start) const {
    return start + cfg_.timing.tRP + cfg_.timing.tRFC;
}

int64_t DramModel::solve_col(const Channel& ch, bool write, uint32_t g, int64_t t) const {
    const IntervalSet& s = ch.col_forbid[size_t(write) * cfg_.timing.bank_groups + g];
    for (;;) {
        int64_t t2 = s.first_free(refresh_push(ch, t));
        if (t2 == t) return t;
        t = t2;
    }
}

int64_t DramModel::solve_act(const Channel& ch, uint32_t g, int64_t t) const {
    const DramTiming& T = cfg_.timing;
    for (;;) {
        int64_t t2 = ch.act_forbid[g].first_free(refresh_push(ch, t));
        // tFAW: four consecutive ACTs a0..a3 spanning less than tFAW forbid
        // (a3 - tFAW, a0 + tFAW) to a fifth.
        if (T.tFAW > 0) {
            std::vector<int64_t> v(ch.acts.lower_bound(t2 - T.tFAW + 1),
                                   ch.acts.lower_bound(t2 + T.tFAW));
            for (size_t i = 0; i + 3 < v.size(); ++i)
                if (v[i + 3] - T.tFAW < t2 && t2 < v[i] + T.tFAW) {
                    t2 = v[i] + T.tFAW;
                    break;
                }
        }
        if (t2 == t) return t;
        t = t2;
    }
}

// Forbidden column times for a later request of every class (direction,
// bank group) around a column command booked at tc: open intervals, stored
// as [lo + 1, hi).
void DramModel::book_col(Channel& ch, bool write, uint32_t g, int64_t tc) {
    const DramTiming& T = cfg_.timing;
    const uint32_t G = T.bank_groups;
    const int64_t D = data_ps_;
    for (int nd = 0; nd < 2; ++nd)
        for (uint32_t ng = 0; ng < G; ++ng) {
            const bool same = ng == g;
            const int64_t ccd = same ? T.tCCD_L : T.tCCD_S;
            const int64_t wtr = same ? T.tWTR_L : T.tWTR_S;
            int64_t lo, hi;
            if (bool(nd) == write) {  // same direction: no data overlap
                lo = tc - D;
                hi = tc + D;
            } else if (write) {       // booked write, new read
                lo = tc + T.tCWL - T.tCL - D - T.tRTW;  // read data ends tRTW before write data
                hi = tc + T.tCWL + D + wtr;             // or read command tWTR after write data
            } else {                  // booked read, new write
                lo = tc - T.tCWL - D - wtr;             // write data ends tWTR before the read
                hi = tc + T.tCL + D + T.tRTW - T.tCWL;  // or write data tRTW after read data
            }
            lo = std::min(lo, tc - ccd);
            hi = std::max(hi, tc + ccd);
            ch.col_forbid[size_t(nd) * G + ng].add(lo + 1, hi);
        }
}

void DramModel::book_act(Channel& ch, uint32_t g, int64_t ta) {
    const DramTiming& T = cfg_.timing;
    for (uint32_t ng = 0; ng < T.bank_groups; ++ng) {
        int64_t rrd = ng == g ? T.tRRD_L : T.tRRD_S;
        ch.act_forbid[ng].add(ta - rrd + 1, ta + rrd);
    }
    ch.acts.insert(ta);
}

void DramModel::prune() {
    int64_t horizon = max_arrival_ - int64_t(cfg_.history_ps);
    if (horizon <= floor_) return;
    floor_ = horizon;
    for (Channel& ch : ch_) {
        for (IntervalSet& s : ch.col_forbid) s.prune(floor_);
        for (IntervalSet& s : ch.act_forbid) s.prune(floor_);
        ch.acts.erase(ch.acts.begin(), ch.acts.lower_bound(floor_ - cfg_.timing.tFAW));
        for (Bank& b : ch.banks) b.busy.prune(floor_);
    }
}

uint64_t DramModel::access(uint64_t addr, bool write, uint64_t arrival_ps, DramAccessInfo* info) {
    const DramTiming& T = cfg_.timing;
    const DramAddress a = decode(addr);
    Channel& ch = ch_[a.channel];
    Bank& b = ch.banks[a.bank];
    const uint32_t g = a.bank_group;
    const bool closed_page = cfg_.policy == DramPagePolicy::Closed;

    int64_t t0 = int64_t(arrival_ps);
    max_arrival_ = std::max(max_arrival_, t0);
    if (t0 < floor_) {
        t0 = floor_;
        ++st_.clamped_arrivals;
    }

    DramRowResult kind = !b.open ? DramRowResult::Closed
                       : b.row == a.row ? DramRowResult::Hit : DramRowResult::Conflict;
    bool by_refresh = false;
    int64_t tp = -1, ta = -1, tc = 0, act_floor = 0, pre_done = 0;
    // The open row is closed by the first refresh window after its ACT.
    auto refresh_closed = [&](int64_t at) {
        int64_t s = next_refresh_start(ch, b.act);
        if (at < s) return false;
        b.open = false;
        tp = -1;
        b.act_ok = std::max(b.act_ok, refresh_end_of(ch, s));
        kind = DramRowResult::Closed;
        by_refresh = true;
        return true;
    };
    for (;;) {
        if (kind == DramRowResult::Hit) {
            tc = solve_col(ch, write, g, std::max(t0, b.col_ready));
            if (refresh_closed(tc)) continue;
            break;
        }
        int64_t ta_min = std::max({t0, b.act_ok, act_floor});
        if (kind == DramRowResult::Conflict) {
            int64_t tp_min = std::max({t0, b.act + T.tRAS, b.last_rd + T.tRTP, b.last_wr_end + T.tWR});
            if (refresh_closed(tp_min)) continue;
            ta_min = std::max(ta_min, tp_min + T.tRP);
        }
        ta = solve_act(ch, g, ta_min);
        if (kind == DramRowResult::Conflict) {
            tp = ta - T.tRP;
            if (refresh_closed(tp)) continue;
        }
        tc = solve_col(ch, write, g, ta + T.tRCD);
        int64_t nrs = next_refresh_start(ch, ta);
        if (tc >= nrs) {  // a refresh would close the row before the column command
            act_floor = refresh_end_of(ch, nrs);
            continue;
        }
        if (closed_page) {  // auto-precharge, then the bank is free tRP later
            int64_t pre = std::max(ta + T.tRAS, write ? tc + T.tCWL + data_ps_ + T.tWR : tc + T.tRTP);
            if (pre >= nrs) {
                act_floor = refresh_end_of(ch, nrs);
                continue;
            }
            pre_done = pre + T.tRP;
            int64_t e = b.busy.overlap_end(ta, pre_done);
            if (e != ta) {
                act_floor = e;
                continue;
            }
        }
        break;
    }

    // Book the resources and update the row state (in call order).
    if (ta >= 0) book_act(ch, g, ta);
    book_col(ch, write, g, tc);
    const int64_t lat = write ? T.tCWL : T.tCL;
    const int64_t d0 = tc + lat, done = d0 + data_ps_;
    if (closed_page) {
        b.busy.add(ta, pre_done);
    } else {
        if (kind != DramRowResult::Hit) {
            b.open = true;
            b.row = a.row;
            b.act = ta;
            b.col_ready = ta + T.tRCD;
            b.last_rd = b.last_wr_end = INT64_MIN / 4;
        }
        if (write) b.last_wr_end = std::max(b.last_wr_end, done);
        else b.last_rd = std::max(b.last_rd, tc);
    }

    const int64_t first = tp >= 0 ? tp : ta >= 0 ? ta : tc;
    const uint64_t busy = uint64_t((closed_page ? pre_done : done) - first);
    st_.bank_busy_ps[size_t(a.channel) * T.banks + a.bank] += busy;
    (write ? st_.writes : st_.reads)++;
    st_.bytes += cfg_.request_bytes;
    if (kind == DramRowResult::Hit) ++st_.row_hits;
    else if (kind == DramRowResult::Closed) ++st_.row_misses;
    else ++st_.row_conflicts;
    if (by_refresh) ++st_.refresh_closures;
    st_.total_latency_ps += uint64_t(done) - arrival_ps;
    st_.last_done_ps = std::max(st_.last_done_ps, uint64_t(done));

    if (info) {
        info->addr = a;
        info->result = kind;
        info->write = write;
        info->closed_by_refresh = by_refresh;
        info->arrival_ps = arrival_ps;
        info->pre_ps = tp >= 0 ? uint64_t(tp) : DramAccessInfo::kNone;
        info->act_ps = ta >= 0 ? uint64_t(ta) : DramAccessInfo::kNone;
        info->col_ps = uint64_t(tc);
        info->data_start_ps = uint64_t(d0);
        info->done_ps = uint64_t(done);
    }
    if (++since_prune_ >= 4096) {
        since_prune_ = 0;
        prune();
    }
    return uint64_t(done);
}

DramStats DramModel::stats() const {
    DramStats s = st_;
    const DramTiming& T = cfg_.timing;
    s.refreshes = 0;
    if (T.tREFI > 0)
        for (const Channel& ch : ch_) {
            int64_t x = int64_t(s.last_done_ps) - ch.refresh_off + T.tRP;
            if (x > T.tREFI) s.refreshes += uint64_t((x - 1) / T.tREFI);
        }
    return s;
}

}  // namespace stochz
