// Stall watchdog: a frame never hangs (docs/TIMING.md).
//
// Simulated time: an SC_THREAD wakes every stall_ns / 4 of simulated time and
//   checks a progress counter (triangles sent, bus transactions, memory
//   accesses). No progress for max(timing.stall_ns, 2 quanta) while the frame
//   is not finished, and no work scheduled beyond the present, is a stall; so is a frame still running at
//   timing.watchdog_sim_ns. It stops the kernel (sc_stop) with a message
//   naming the blocked module; run_frame throws it as a StallError (exit 1:
//   a model that stops making progress is a bug, not bad input).
// Wall clock: a helper thread; when a frame runs past timing.watchdog_ms of
//   wall time (e.g. a block spinning without returning to the kernel), it
//   prints the message and ends the process with exit 1 -- there is no safe
//   way back into a kernel that does not return.
// A block that knows it is waiting for something that will never come (the
// timing.debug_stall test hook) says so with StallNote::set.
#pragma once
#include <atomic>
#include <condition_variable>
#include <functional>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>

#include <systemc>

namespace stochz {

struct StallError : std::runtime_error {
    using std::runtime_error::runtime_error;
};

// Shared between the kernel thread and the wall-clock watchdog thread.
struct StallNote {
    static void set(const char* who_and_why) { note().store(who_and_why); }
    static const char* get() { return note().load(); }
    static std::atomic<uint64_t>& progress() { static std::atomic<uint64_t> p{0}; return p; }
    static std::atomic<uint64_t>& sim_ps() { static std::atomic<uint64_t> t{0}; return t; }  // last kernel time seen

private:
    static std::atomic<const char*>& note() { static std::atomic<const char*> n{nullptr}; return n; }
};

class Watchdog : public sc_core::sc_module {
public:
    // progress(): any counter that grows while the pipeline works; committed():
    // the latest time the pipeline has already scheduled work until (under
    // temporal decoupling the front end may be waiting for a time its
    // triangles are accepted at: that is not a stall); status(): where the
    // frame is (e.g. "frontend sent 12 of 500 triangles").
    Watchdog(sc_core::sc_module_name name, sc_core::sc_time stall, sc_core::sc_time sim_bound,
             std::function<uint64_t()> progress, std::function<sc_core::sc_time()> committed,
             std::function<std::string()> status);
    void frame_done();
    bool tripped() const { return !message_.empty(); }
    const std::string& message() const { return message_; }

private:
    void run();
    sc_core::sc_time stall_, bound_;
    std::function<uint64_t()> progress_;
    std::function<sc_core::sc_time()> committed_;
    std::function<std::string()> status_;
    sc_core::sc_event done_ev_;
    bool done_ = false;
    std::string message_;
};

// Wall-clock bound of one frame; disarmed by its destructor.
class WallWatchdog {
public:
    WallWatchdog(double limit_ms, std::function<std::string()> status);
    ~WallWatchdog();

private:
    std::mutex m_;
    std::condition_variable cv_;
    bool stop_ = false;
    std::thread th_;
};

}  // namespace stochz
