#include "tlm/watchdog.h"

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <sstream>

namespace stochz {

using namespace sc_core;

Watchdog::Watchdog(sc_module_name name, sc_time stall, sc_time sim_bound, std::function<uint64_t()> progress,
                   std::function<sc_time()> committed, std::function<std::string()> status)
    : sc_module(name), stall_(stall), bound_(sim_bound), progress_(std::move(progress)),
      committed_(std::move(committed)), status_(std::move(status)) {
    SC_HAS_PROCESS(Watchdog);
    SC_THREAD(run);
}

void Watchdog::frame_done() {
    done_ = true;
    done_ev_.notify(SC_ZERO_TIME);
}

void Watchdog::run() {
    const sc_time period = stall_ / 4.0;
    uint64_t last = progress_();
    sc_time last_change = sc_time_stamp();
    while (!done_) {
        sc_time step = period;
        if (bound_ > SC_ZERO_TIME && bound_ - sc_time_stamp() < step) step = bound_ - sc_time_stamp();
        wait(step, done_ev_);
        if (done_) return;
        const sc_time now = sc_time_stamp();
        StallNote::sim_ps().store(uint64_t(now.to_seconds() * 1e12));
        const uint64_t p = progress_();
        if (p != last || committed_() >= now) {  // progress, or work already scheduled up to now or later
            last = p;
            last_change = now;
        }
        std::ostringstream m;
        if (bound_ > SC_ZERO_TIME && now >= bound_) {
            m << "stall: frame not finished within timing.watchdog_sim_ns=" << bound_.to_seconds() * 1e9
              << " ns of simulated time";
        } else if (now - last_change >= stall_) {
            m << "stall: no progress for " << (now - last_change).to_seconds() * 1e9 << " ns of simulated time (at "
              << now.to_seconds() * 1e9 << " ns) with work outstanding";
        } else {
            continue;
        }
        const char* note = StallNote::get();
        m << "; " << status_() << "; blocked: " << (note ? note : "unknown (no block reported a wait)");
        message_ = m.str();
        sc_report_handler::set_actions("/OSCI/SystemC", SC_INFO, SC_DO_NOTHING);  // no "stopped by user" banner
        sc_stop();
        return;
    }
}

WallWatchdog::WallWatchdog(double limit_ms, std::function<std::string()> status) {
    if (limit_ms <= 0) return;
    th_ = std::thread([this, limit_ms, status = std::move(status)] {
        std::unique_lock<std::mutex> lk(m_);
        if (cv_.wait_for(lk, std::chrono::duration<double, std::milli>(limit_ms), [this] { return stop_; })) return;
        const char* note = StallNote::get();
        std::fprintf(stderr,
                     "stochz: stall: frame not finished within timing.watchdog_ms=%g ms of wall time (simulated "
                     "time %.0f ns, progress count %llu); %s; blocked: %s\n",
                     limit_ms, double(StallNote::sim_ps().load()) / 1e3,
                     (unsigned long long)StallNote::progress().load(), status().c_str(),
                     note ? note : "unknown (no block reported a wait)");
        std::fflush(stderr);
        std::_Exit(1);
    });
}

WallWatchdog::~WallWatchdog() {
    if (!th_.joinable()) return;
    {
        std::lock_guard<std::mutex> lk(m_);
        stop_ = true;
    }
    cv_.notify_all();
    th_.join();
}

}  // namespace stochz
