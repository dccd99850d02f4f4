#include "tlm/activity.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>

namespace stochz {

Activity* Activity::active_ = nullptr;

Activity::Activity(sc_core::sc_time bin, size_t vcd_max_events)
    : bin_(std::max<uint64_t>(1, bin.value())), max_events_(vcd_max_events) {}

int Activity::signal(const std::string& name, Kind kind, const std::string& series_key) {
    for (size_t i = 0; i < sigs_.size(); ++i)
        if (sigs_[i].name == name) return int(i);
    sigs_.push_back({name, series_key, kind, {}});
    return int(sigs_.size() - 1);
}

void Activity::integrate(Sig& s, uint64_t a, uint64_t b, int32_t w) {
    if (s.series_key.empty()) return;
    size_t last = size_t((b - 1) / bin_);
    if (s.area.size() <= last) s.area.resize(last + 1, 0.0);
    for (size_t k = size_t(a / bin_); k <= last; ++k) {
        uint64_t lo = std::max<uint64_t>(a, uint64_t(k) * bin_), hi = std::min<uint64_t>(b, uint64_t(k + 1) * bin_);
        s.area[k] += double(w) * double(hi - lo);
    }
}

void Activity::interval(int sig, const sc_core::sc_time& a, const sc_core::sc_time& b, int32_t w) {
    uint64_t av = a.value(), bv = b.value();
    if (bv <= av || w == 0) return;
    Sig& s = sigs_[size_t(sig)];
    integrate(s, av, bv, w);
    if (!max_events_) return;
    if (events_.size() + 2 > max_events_) { ++dropped_; return; }  // both ends or neither: levels stay consistent
    events_.push_back({av, sig, w});
    events_.push_back({bv, sig, -w});
}

void Activity::add(int sig, const sc_core::sc_time& t, int32_t v) {
    if (!max_events_) return;
    if (events_.size() + 1 > max_events_) { ++dropped_; return; }
    events_.push_back({t.value(), sig, v});
}

std::vector<double> Activity::bins(int sig) const {
    const Sig& s = sigs_[size_t(sig)];
    std::vector<double> out(s.area.size());
    for (size_t k = 0; k < out.size(); ++k) out[k] = s.area[k] / double(bin_);
    return out;
}

void Activity::report(nlohmann::json& flat) const {
    flat["series.queue.bin_ns"] = double(bin_) * sc_core::sc_get_time_resolution().to_seconds() * 1e9;
    for (size_t i = 0; i < sigs_.size(); ++i) {
        if (sigs_[i].series_key.empty()) continue;
        std::vector<double> b = bins(int(i));
        for (double& v : b) v = std::round(v * 1000.0) / 1000.0;  // 3 decimals: stats.json stays readable
        flat["series.queue." + sigs_[i].series_key] = b;
    }
}

namespace {
// VCD identifier codes: printable ASCII 33..126, base 94.
std::string vcd_id(size_t i) {
    std::string s;
    do { s += char(33 + i % 94); i /= 94; } while (i);
    return s;
}
std::string binary(uint64_t v) {
    if (!v) return "0";
    std::string s;
    while (v) { s += char('0' + (v & 1)); v >>= 1; }
    std::reverse(s.begin(), s.end());
    return s;
}
}  // namespace

std::string Activity::vcd() const {
    std::ostringstream o;
    const double res_ps = sc_core::sc_get_time_resolution().to_seconds() * 1e12;
    o << "$date stochz simulated time $end\n$version stochz --trace vcd $end\n";
    if (dropped_) o << "$comment capped at " << max_events_ << " changes; " << dropped_ << " records dropped $end\n";
    o << "$timescale " << (res_ps >= 1.0 ? std::llround(res_ps) : 1) << (res_ps >= 1.0 ? "ps" : "fs") << " $end\n";
    // Scopes by block: "bus.queue" -> scope bus, var queue.
    std::map<std::string, std::vector<size_t>> scopes;
    for (size_t i = 0; i < sigs_.size(); ++i) {
        const std::string& n = sigs_[i].name;
        scopes[n.substr(0, n.find('.'))].push_back(i);
    }
    o << "$scope module stochz $end\n";
    for (auto& sc : scopes) {
        o << "$scope module " << sc.first << " $end\n";
        for (size_t i : sc.second) {
            const Sig& s = sigs_[i];
            const size_t dot = s.name.find('.');
            const std::string var = dot == std::string::npos ? s.name : s.name.substr(dot + 1);
            o << "$var " << (s.kind == Kind::Busy ? "wire 1 " : s.kind == Kind::Counter ? "integer 64 " : "integer 32 ")
              << vcd_id(i) << " " << var << " $end\n";
        }
        o << "$upscope $end\n";
    }
    o << "$upscope $end\n$enddefinitions $end\n";
    std::vector<Event> ev = events_;
    std::stable_sort(ev.begin(), ev.end(), [](const Event& a, const Event& b) { return a.t < b.t; });
    std::vector<int64_t> level(sigs_.size(), 0), shown(sigs_.size(), 0);
    auto value = [&](size_t i) -> std::string {
        if (sigs_[i].kind == Kind::Busy) return std::string(level[i] > 0 ? "1" : "0") + vcd_id(i);
        return "b" + binary(uint64_t(std::max<int64_t>(0, level[i]))) + " " + vcd_id(i);
    };
    o << "#0\n$dumpvars\n";
    for (size_t i = 0; i < sigs_.size(); ++i) o << value(i) << "\n";
    o << "$end\n";
    for (size_t k = 0; k < ev.size();) {
        const uint64_t t = ev[k].t;
        size_t e = k;
        for (; e < ev.size() && ev[e].t == t; ++e) level[size_t(ev[e].sig)] += ev[e].delta;
        bool stamped = false;
        for (size_t j = k; j < e; ++j) {
            size_t i = size_t(ev[j].sig);
            int64_t v = sigs_[i].kind == Kind::Busy ? (level[i] > 0) : level[i];
            if (v == shown[i]) continue;
            if (!stamped) { o << "#" << t << "\n"; stamped = true; }
            o << value(i) << "\n";
            shown[i] = v;
        }
        k = e;
    }
    return o.str();
}

}  // namespace stochz
