// Approximately-timed mode (timing.mode=at): the work of one tile as the
// timed blocks will replay it.
//
// AT here is functional-first: the blocks' functional cores run in program
// order exactly as in `functional` mode (so the depth buffer and every byte
// count are the functional ones), and while they run they record what each
// tile asks of the shared hardware: cache accesses with their outcome (hit,
// miss, the bus transactions of the victim write-back and the fill), and the
// units it occupies (depth-test ALUs, compressor, decompressor, shader lanes,
// fixed pipeline latencies). The AT blocks (tlm/at_cache.h, tlm/at_bus.h,
// tlm/at_pipeline.h) then decide *when* each of those happens, in simulated
// time, through nb_transport with the four base-protocol phases and payload
// event queues: port arbitration and back-pressure (END_REQ only when a port
// or FIFO slot is free), MSHR-style waits on lines still being filled, and
// the bus arbiter in front of the memory or DRAM model. The HiZ test of a
// tile runs when the AT HiZ stage issues it, so HiZ feedback is applied at
// the simulated time it arrives (docs/TIMING.md, "AT").
//
// A job is a list of items in recording order. Consecutive cache ops run in
// parallel (one BEGIN_REQ per port at a time, back-pressured by END_REQ); a
// barrier waits for every waited-on op before it, then occupies its resource.
#pragma once
#include <cstdint>
#include <memory>
#include <vector>

#include <systemc>

#include "rtl_models/hiz_core.h"

namespace stochz {

// Objects (payloads, jobs) reused instead of allocated per transaction: the
// pool owns them all; take() hands out a free one, give() returns it.
template <class T>
class AtPool {
public:
    T* take() {
        if (free_.empty()) {
            owned_.push_back(std::make_unique<T>());
            return owned_.back().get();
        }
        T* t = free_.back();
        free_.pop_back();
        return t;
    }
    void give(T* t) { free_.push_back(t); }

private:
    std::vector<std::unique_ptr<T>> owned_;
    std::vector<T*> free_;
};

enum class AtCacheId : uint8_t { Depth = 0, TileTable = 1, Hiz = 2, None = 3 };
constexpr int kAtCaches = 3;

// Units a barrier may occupy (booked in simulated-time order by the AT blocks).
enum class AtResource : uint8_t { None, Compute, Compressor, Decompressor, Lanes };

struct AtBusTxn {
    uint64_t addr;
    bool write;
};

struct AtItem {
    enum Kind : uint8_t { Op, Barrier } kind = Op;
    // Op: one 64-byte access at a cache port.
    AtCacheId cache = AtCacheId::None;
    bool write = false, hit = true;
    bool wait = true;        // the job waits for its response (HiZ's coarse writes are posted)
    uint32_t slot = 0;       // cache slot (line frame): a hit waits for that frame's fill
    uint32_t txn_begin = 0, txn_end = 0;  // bus transactions of this access (miss: write-back, fill)
    sc_core::sc_time extra;  // on the fill path below the cache (post-cache decompressor)
    // Barrier: wait for the ops before it, then occupy `resource` for
    // `occupancy` and continue after `latency`.
    AtResource resource = AtResource::None;
    sc_core::sc_time latency, occupancy;
};

struct AtJob {
    uint32_t tile = 0;          // depth tile (the depth unit's scoreboard key)
    uint64_t seq = 0;           // issue order in its stage
    uint32_t triangle_id = 0;
    std::vector<AtItem> items;
    std::vector<AtBusTxn> txns;
    // HiZ jobs: items [0, forward_at) run before the tile goes on to the
    // depth unit (`next`, null when culled or every sample was discarded).
    uint32_t forward_at = UINT32_MAX;
    AtJob* next = nullptr;
    // Depth jobs: messages to HiZ when the tile is done (+ hiz.feedback_latency_ns),
    // and the early-Z shading of its passing samples (shader lanes, after done).
    std::vector<FeedbackMessage> feedback;
    sc_core::sc_time early_shade;
    bool posted_writes = false;  // HiZ: coarse-entry writes are posted (nothing waits for them)
    // Lifetime: a job is reused once its stage is done with it and no access
    // of it is still at a cache (posted ones outlive the job's stage).
    uint32_t outstanding = 0;
    bool finished = false;
    bool computed = false;  // depth jobs: booked its (first) Compute barrier

    void reset() {
        items.clear();
        txns.clear();
        feedback.clear();
        forward_at = UINT32_MAX;
        next = nullptr;
        early_shade = sc_core::SC_ZERO_TIME;
        posted_writes = false;
        outstanding = 0;
        finished = false;
        computed = false;
    }
};

// Collects the items of the job whose functional work is running. One per
// AT frame (active() is null in functional and LT runs).
class AtRecorder {
public:
    static AtRecorder*& active_ref() { static AtRecorder* a = nullptr; return a; }
    static AtRecorder* active() { return active_ref(); }
    static void set_active(AtRecorder* r) { active_ref() = r; }

    AtJob* current() const { return job_; }
    // Switch the job being recorded (never inside a cache access).
    AtJob* swap(AtJob* j) { AtJob* o = job_; job_ = j; open_ = kNone; return o; }

    // A cache access begins / ends (nested ones, e.g. a post-cache codec's
    // header access inside a depth-cache miss, fold into the outer access).
    void cache_begin(AtCacheId c, bool write) {
        if (depth_ && job_) ++folded[int(c)];
        if (depth_++ || !job_) return;
        AtItem it;
        it.kind = AtItem::Op;
        it.cache = c;
        it.write = write;
        it.wait = !(write && job_->posted_writes);
        it.txn_begin = it.txn_end = uint32_t(job_->txns.size());
        open_ = job_->items.size();
        job_->items.push_back(it);
    }
    void cache_end(bool hit, uint32_t slot) {
        if (--depth_ || !job_ || open_ == kNone) return;
        AtItem& it = job_->items[open_];
        it.hit = hit;
        it.slot = slot;
        it.txn_end = uint32_t(job_->txns.size());
        open_ = kNone;
    }
    // A bus transaction, inside the open cache access.
    void bus(uint64_t addr, bool write) {
        if (job_) job_->txns.push_back({addr, write});
    }
    // Time on the fill path of the open access (post-cache decompression).
    void fill_extra(const sc_core::sc_time& t) {
        if (job_ && open_ != kNone && !job_->items[open_].write) job_->items[open_].extra += t;
    }
    bool in_cache_access() const { return depth_ > 0; }
    void barrier(AtResource r = AtResource::None, const sc_core::sc_time& latency = sc_core::SC_ZERO_TIME,
                 const sc_core::sc_time& occupancy = sc_core::SC_ZERO_TIME) {
        if (!job_ || depth_) return;  // inside a cache access: part of that access
        AtItem it;
        it.kind = AtItem::Barrier;
        it.resource = r;
        it.latency = latency;
        it.occupancy = occupancy;
        job_->items.push_back(it);
    }
    // The depth job the depth unit recorded last (for the HiZ job and the early-Z shader).
    AtJob* last_depth_job = nullptr;
    // Accesses folded into an outer one, per cache (their bus transactions
    // are the outer access's; their port cycle is not modelled).
    uint64_t folded[kAtCaches] = {};

private:
    AtJob* job_ = nullptr;
    static constexpr size_t kNone = SIZE_MAX;
    size_t open_ = kNone;
    int depth_ = 0;
};

}  // namespace stochz
