#include "tlm/at_pipeline.h"

#include "tlm/trace.h"

namespace stochz {

using namespace sc_core;

namespace {
AtOpExtension* ext_of(tlm::tlm_generic_payload& gp) {
    AtOpExtension* e = gp.get_extension<AtOpExtension>();
    if (!e) {
        e = new AtOpExtension;
        gp.set_extension(e);
    }
    return e;
}
void* ext_of_item(tlm::tlm_generic_payload& gp) {
    AtItemExtension* e = gp.get_extension<AtItemExtension>();
    if (!e || !e->item) SC_REPORT_FATAL("stochz.at", "a pipeline payload without its item");
    return e->item;
}
}  // namespace

// ---------------------------------------------------------------- runner

AtJobRunner::AtJobRunner(sc_module_name name, int contexts, AtUnits& units)
    : sc_module(name), units_(units), ctx_(size_t(contexts)), wake_(this, &AtJobRunner::wake_cb) {
    for (int i = 0; i < kAtCaches; ++i) {
        to_cache[i].register_nb_transport_bw(this, &AtJobRunner::nb_transport_bw, i);
        ext_of(ports_[i].token)->tag = uint32_t(i);
    }
    for (int c = contexts - 1; c >= 0; --c) {
        free_ctx_.push_back(c);
        ext_of(ctx_[size_t(c)].token)->tag = uint32_t(c);
    }
}

int AtJobRunner::take_context() {
    if (free_ctx_.empty()) SC_REPORT_FATAL(name(), "no free context");
    int c = free_ctx_.back();
    free_ctx_.pop_back();
    return c;
}

void AtJobRunner::release(int ctx) {
    ctx_[size_t(ctx)].job = nullptr;
    free_ctx_.push_back(ctx);
}

void AtJobRunner::retire_job(AtJob* job) {
    job->finished = true;
    if (job->outstanding == 0) recycle(job);
}

void AtJobRunner::run(int ctx, AtJob* job, uint32_t from, uint32_t until) {
    Ctx& c = ctx_[size_t(ctx)];
    c.job = job;
    c.pos = from;
    c.pending = 0;
    c.until = until;
    advance(ctx);
}

void AtJobRunner::resume(int ctx, uint32_t until) {
    ctx_[size_t(ctx)].until = until;
    advance(ctx);
}

void AtJobRunner::advance(int ctx) {
    Ctx& c = ctx_[size_t(ctx)];
    c.blocked = false;
    AtJob& job = *c.job;
    const sc_time now = sc_time_stamp();
    const uint32_t end = std::min<uint32_t>(c.until, uint32_t(job.items.size()));
    while (c.pos < end) {
        const AtItem& it = job.items[c.pos];
        if (it.kind == AtItem::Op) {
            tlm::tlm_generic_payload* gp = payloads_.take();
            AtOpExtension* e = ext_of(*gp);
            e->item = &it;
            e->job = &job;
            e->tag = uint32_t(ctx);
            gp->set_command(it.write ? tlm::TLM_WRITE_COMMAND : tlm::TLM_READ_COMMAND);
            gp->set_response_status(tlm::TLM_INCOMPLETE_RESPONSE);
            if (it.wait) ++c.pending;
            ++job.outstanding;
            ++c.pos;
            // Oldest tile first: a port's waiting accesses leave in job
            // order (the later stage of an older tile before the reads of a
            // younger one, as an in-order pipeline drains), FIFO within a job.
            const int port = int(it.cache);
            auto& q = ports_[port].q;
            auto pos = q.end();
            while (pos != q.begin() && std::prev(pos)[0]->get_extension<AtOpExtension>()->job->seq > job.seq) --pos;
            q.insert(pos, gp);
            send(port);
            continue;
        }
        // Barrier.
        if (c.pending) {
            c.blocked = true;
            return;
        }
        if (!barrier_ready(ctx, it)) return;  // parked until its turn
        sc_time resume_at = now + it.latency;
        if (it.resource != AtResource::None) resume_at = units_.book(it.resource, now, it.occupancy) + it.latency;
        ++c.pos;
        barrier_booked(ctx, it);
        if (resume_at > now) {
            wake_.notify(c.token, tlm::BEGIN_REQ, resume_at - now);
            return;
        }
    }
    if (c.pending) {
        c.blocked = true;
        return;
    }
    on_stop(ctx);
}

void AtJobRunner::send(int port) {
    Port& p = ports_[port];
    while (!p.busy && !p.q.empty()) {
        tlm::tlm_generic_payload* gp = p.q.front();
        p.q.pop_front();
        tlm::tlm_phase ph = tlm::BEGIN_REQ;
        sc_time d = SC_ZERO_TIME;
        tlm::tlm_sync_enum s = to_cache[port]->nb_transport_fw(*gp, ph, d);
        if (s == tlm::TLM_UPDATED && ph == tlm::END_REQ) {
            if (d > SC_ZERO_TIME) {  // the port takes it later: hold the next request until then
                p.busy = true;
                wake_.notify(p.token, tlm::END_REQ, d);
            }
        } else if (s == tlm::TLM_ACCEPTED) {
            p.busy = true;  // END_REQ comes on the backward path
        } else {
            SC_REPORT_FATAL(name(), "unsupported cache return path");
        }
    }
}

void AtJobRunner::wake_cb(tlm::tlm_generic_payload& token, const tlm::tlm_phase& ph) {
    const int tag = int(ext_of(token)->tag);
    if (ph == tlm::END_REQ) {
        ports_[tag].busy = false;
        send(tag);
        return;
    }
    advance(tag);  // a barrier's time is over
}

tlm::tlm_sync_enum AtJobRunner::nb_transport_bw(int port, tlm::tlm_generic_payload& gp, tlm::tlm_phase& ph, sc_time&) {
    if (ph == tlm::END_REQ) {
        ports_[port].busy = false;
        send(port);
        return tlm::TLM_ACCEPTED;
    }
    if (ph != tlm::BEGIN_RESP) SC_REPORT_FATAL(name(), "unexpected phase from a cache");
    AtOpExtension* e = ext_of(gp);
    const AtItem* item = e->item;
    AtJob* job = const_cast<AtJob*>(e->job);
    const int ctx = int(e->tag);
    payloads_.give(&gp);
    --job->outstanding;
    if (item->wait) {
        Ctx& c = ctx_[size_t(ctx)];
        if (--c.pending == 0 && c.blocked) advance(ctx);
    } else if (job->finished && job->outstanding == 0) {
        recycle(job);
    }
    return tlm::TLM_COMPLETED;
}

// ---------------------------------------------------------------- HiZ stage

AtHizStage::AtHizStage(sc_module_name name, uint32_t fifo_depth, uint32_t tests_in_flight, double clock_mhz,
                       AtUnits& units)
    : AtJobRunner(name, int(tests_in_flight), units), tiles_in("tiles_in"), to_depth("to_depth"),
      cycle_(cycles(1, clock_mhz)), fifo_depth_(fifo_depth), slots_(tests_in_flight) {
    tiles_in.register_nb_transport_fw(this, &AtHizStage::in_fw);
    to_depth.register_nb_transport_bw(this, &AtHizStage::depth_bw);
    SC_HAS_PROCESS(AtHizStage);
    SC_METHOD(try_issue);
    sensitive << issue_ev_;
    dont_initialize();
    if (TraceRecorder::active()) trace_ = TraceRecorder::active()->track(this->name());
}

tlm::tlm_sync_enum AtHizStage::in_fw(tlm::tlm_generic_payload& gp, tlm::tlm_phase& ph, sc_time&) {
    if (ph == tlm::END_RESP) return tlm::TLM_COMPLETED;
    if (ph != tlm::BEGIN_REQ) SC_REPORT_FATAL(name(), "unexpected phase");
    issue_ev_.notify(SC_ZERO_TIME);
    if (fifo_.size() < fifo_depth_ && !in_parked_) {
        take(gp);
        return tlm::TLM_COMPLETED;  // taken at once: nothing more follows on this link
    }
    if (in_parked_) SC_REPORT_FATAL(name(), "a second tile sent before END_REQ of the first");
    ++fifo_full_;
    in_parked_ = &gp;  // END_REQ when a tile issues (the FIFO holds tiles not yet issued)
    return tlm::TLM_ACCEPTED;
}

void AtHizStage::take(tlm::tlm_generic_payload& gp) {
    const TileTxn& t = *static_cast<const TileTxn*>(ext_of_item(gp));
    fifo_.push_back(Entry{t, *t.cov});
}

void AtHizStage::try_issue() {
    while (!fifo_.empty()) {
        const sc_time now = sc_time_stamp();
        if (have_issue_ && now < last_issue_ + cycle_) {
            issue_ev_.notify(last_issue_ + cycle_ - now);
            return;
        }
        if (free_contexts() == 0) {  // woken when a test slot is free
            if (!slot_wait_counted_) ++slot_waits_;
            slot_wait_counted_ = true;
            return;
        }
        slot_wait_counted_ = false;
        issuing_entry_ = std::move(fifo_.front());
        fifo_.pop_front();
        last_issue_ = now;
        have_issue_ = true;
        ++tiles_;
        if (in_parked_) {  // a slot freed: the waiting tile enters
            tlm::tlm_generic_payload* p = in_parked_;
            in_parked_ = nullptr;
            take(*p);
            tlm::tlm_phase ph = tlm::BEGIN_RESP;  // END_REQ implied: taken now
            sc_time d = SC_ZERO_TIME;
            tiles_in->nb_transport_bw(*p, ph, d);
        }
        AtJob* j = jobs_.take();
        j->reset();
        j->posted_writes = true;
        issuing_ = j;
        issuing_entry_.tile.cov = &issuing_entry_.cov;
        on_issue(issuing_entry_.tile);  // the functional test; ends with launch(j)
        issuing_ = nullptr;
    }
}

void AtHizStage::launch(AtJob* job) {
    const int ctx = take_context();
    slots_[size_t(ctx)] = Slot{seq_++, false, sc_time_stamp()};
    run(ctx, job, 0, job->forward_at);
}

void AtHizStage::on_stop(int ctx) {
    if (slots_[size_t(ctx)].forwarded) {
        finish(ctx);
        return;
    }
    parked_.push_back(ctx);  // decided: forward in issue order
    forward_ready();
}

void AtHizStage::forward_ready() {
    while (!depth_req_out_ && !parked_.empty()) {
        size_t k = 0;
        while (k < parked_.size() && slots_[size_t(parked_[k])].seq != next_forward_) ++k;
        if (k == parked_.size()) return;  // an earlier tile is still being tested
        const int ctx = parked_[k];
        parked_.erase(parked_.begin() + long(k));
        AtJob* next = job_of(ctx)->next;
        if (!next) {
            after_forward(ctx);  // culled (or every sample discarded): nothing goes on
            continue;
        }
        tlm::tlm_generic_payload* gp = forwards_.take();
        AtOpExtension* e = ext_of(*gp);
        e->job = next;
        e->item = nullptr;
        e->tag = uint32_t(ctx);
        tlm::tlm_phase ph = tlm::BEGIN_REQ;
        sc_time d = SC_ZERO_TIME;
        depth_req_out_ = true;
        fwd_from_ = sc_time_stamp();
        tlm::tlm_sync_enum s = to_depth->nb_transport_fw(*gp, ph, d);
        if (s == tlm::TLM_UPDATED && ph == tlm::END_REQ) {
            depth_req_out_ = false;
            after_forward(ctx);
        } else if (s != tlm::TLM_ACCEPTED) {
            SC_REPORT_FATAL(name(), "unsupported depth-stage return path");
        }
    }
}

void AtHizStage::after_forward(int ctx) {
    ++next_forward_;
    if (trace_ >= 0)
        TraceRecorder::active()->complete(trace_, job_of(ctx)->next ? "test" : "test (culled)", slots_[size_t(ctx)].issued,
                                          sc_time_stamp(), job_of(ctx)->tile);
    slots_[size_t(ctx)].forwarded = true;
    resume(ctx, UINT32_MAX);  // the rest of the job: posted coarse writes, TZSLICE's feedback
}

tlm::tlm_sync_enum AtHizStage::depth_bw(tlm::tlm_generic_payload& gp, tlm::tlm_phase& ph, sc_time&) {
    if (ph == tlm::END_REQ) {  // the depth FIFO took the tile: the test slot is free
        depth_req_out_ = false;
        forward_wait_ += sc_time_stamp() - fwd_from_;
        after_forward(int(ext_of(gp)->tag));
        forward_ready();
        return tlm::TLM_ACCEPTED;
    }
    forwards_.give(&gp);  // BEGIN_RESP: the depth unit is done with the tile
    return tlm::TLM_COMPLETED;
}

void AtHizStage::finish(int ctx) {
    AtJob* job = job_of(ctx);
    release(ctx);
    retire_job(job);
    issue_ev_.notify(SC_ZERO_TIME);  // a test slot is free
    if (idle()) idle_ev_.notify();
    forward_ready();
}

void AtHizStage::report(nlohmann::json& st) const {
    st["at.hiz.tiles"] = tiles_;
    st["at.hiz.issue_waits_for_test_slot"] = slot_waits_;
    st["at.hiz.fifo_full"] = fifo_full_;
    st["at.hiz.forward_wait_ns"] = forward_wait_.to_seconds() * 1e9;
}

// ---------------------------------------------------------------- depth stage

AtDepthStage::AtDepthStage(sc_module_name name, uint32_t fifo_depth, uint32_t tiles_in_flight, uint32_t tile_count,
                           double clock_mhz, AtUnits& units)
    : AtJobRunner(name, int(tiles_in_flight) + 1, units), tiles_in("tiles_in"), fifo_depth_(fifo_depth),
      cycle_(cycles(1, clock_mhz)), in_flight_(tile_count, 0), ctx_gp_(tiles_in_flight + 1, nullptr),
      ctx_issue_(tiles_in_flight + 1), tile_contexts_(int(tiles_in_flight)), in_peq_(this, &AtDepthStage::in_cb) {
    tiles_in.register_nb_transport_fw(this, &AtDepthStage::nb_transport_fw);
    if (TraceRecorder::active()) trace_ = TraceRecorder::active()->track(this->name());
    SC_HAS_PROCESS(AtDepthStage);
    SC_METHOD(try_issue);
    sensitive << issue_ev_;
    dont_initialize();
}

AtJob* AtDepthStage::new_job() {
    AtJob* j = jobs_.take();
    j->reset();
    return j;
}

tlm::tlm_sync_enum AtDepthStage::nb_transport_fw(tlm::tlm_generic_payload& gp, tlm::tlm_phase& ph, sc_time& d) {
    if (ph == tlm::END_RESP) return tlm::TLM_COMPLETED;
    if (ph != tlm::BEGIN_REQ) SC_REPORT_FATAL(name(), "unexpected phase");
    if (d > SC_ZERO_TIME) {  // arrives later: the PEQ holds it until then
        in_peq_.notify(gp, ph, d);
        return tlm::TLM_ACCEPTED;
    }
    if (arrive(gp)) {
        ph = tlm::END_REQ;
        return tlm::TLM_UPDATED;
    }
    return tlm::TLM_ACCEPTED;
}

void AtDepthStage::in_cb(tlm::tlm_generic_payload& gp, const tlm::tlm_phase&) {
    if (!arrive(gp)) return;
    tlm::tlm_phase ph = tlm::END_REQ;
    sc_time d = SC_ZERO_TIME;
    tiles_in->nb_transport_bw(gp, ph, d);
}

bool AtDepthStage::arrive(tlm::tlm_generic_payload& gp) {
    AtJob* job = const_cast<AtJob*>(ext_of(gp)->job);
    issue_ev_.notify(SC_ZERO_TIME);
    if (fifo_.size() < fifo_depth_ && !parked_) {
        fifo_.push_back({job, &gp});
        return true;
    }
    if (parked_) SC_REPORT_FATAL(name(), "a second tile sent before END_REQ of the first");
    ++fifo_full_;
    parked_ = &gp;  // END_REQ when a tile leaves the FIFO
    return false;
}

void AtDepthStage::try_issue() {
    while (!fifo_.empty()) {
        const sc_time now = sc_time_stamp();
        if (have_issue_ && now < last_issue_ + cycle_) {
            issue_ev_.notify(last_issue_ + cycle_ - now);
            return;
        }
        if (window_.size() >= size_t(tile_contexts_)) return;  // woken when the oldest tile is done
        const Entry e = fifo_.front();
        if (in_flight_[e.job->tile]) {  // scoreboard: the previous access to this tile is in flight
            if (!head_blocked_) ++interlock_waits_;
            head_blocked_ = true;
            return;
        }
        head_blocked_ = false;
        fifo_.pop_front();
        last_issue_ = now;
        have_issue_ = true;
        ++tiles_;
        if (parked_) {
            tlm::tlm_generic_payload* p = parked_;
            parked_ = nullptr;
            fifo_.push_back({const_cast<AtJob*>(ext_of(*p)->job), p});
            tlm::tlm_phase ph = tlm::END_REQ;
            sc_time d = SC_ZERO_TIME;
            tiles_in->nb_transport_bw(*p, ph, d);
        }
        const int ctx = take_context();
        ++busy_tiles_;
        ctx_gp_[size_t(ctx)] = e.gp;
        ctx_issue_[size_t(ctx)] = now;
        ++in_flight_[e.job->tile];
        e.job->seq = tiles_ - 1;
        window_.push_back(false);
        run(ctx, e.job, 0, UINT32_MAX);
    }
}

// Only a job's first Compute barrier is ordered; a job that ends without one
// passes its turn when it ends.
bool AtDepthStage::barrier_ready(int ctx, const AtItem& it) {
    const AtJob* j = job_of(ctx);
    if (it.resource != AtResource::Compute || j->computed || j->seq == next_compute_) return true;
    compute_parked_.push_back(ctx);
    return false;
}

void AtDepthStage::barrier_booked(int ctx, const AtItem& it) {
    AtJob* j = job_of(ctx);
    if (it.resource != AtResource::Compute || j->computed) return;
    j->computed = true;
    pass_compute_turn(j->seq);
}

void AtDepthStage::pass_compute_turn(uint64_t seq) {
    if (seq != next_compute_) {  // ended without computing before its turn
        compute_skipped_.insert(seq);
        return;
    }
    ++next_compute_;
    while (compute_skipped_.erase(next_compute_)) ++next_compute_;
    for (size_t i = 0; i < compute_parked_.size(); ++i) {
        const int c = compute_parked_[i];
        if (job_of(c)->seq != next_compute_) continue;
        compute_parked_.erase(compute_parked_.begin() + long(i));
        continue_at_barrier(c);  // its turn: books the ALUs now
        return;
    }
}

void AtDepthStage::flush(AtJob* job) {
    flush_ctx_ = take_context();
    run(flush_ctx_, job, 0, UINT32_MAX);
}

void AtDepthStage::on_stop(int ctx) {
    AtJob* job = job_of(ctx);
    const sc_time now = sc_time_stamp();
    last_done_ = max_t(last_done_, now);
    if (ctx == flush_ctx_) {
        flush_ctx_ = -1;
        release(ctx);
        job->finished = true;  // owned by the caller
        idle_ev_.notify();
        return;
    }
    --in_flight_[job->tile];
    --busy_tiles_;
    if (!job->computed) pass_compute_turn(job->seq);
    window_[size_t(job->seq - window_base_)] = true;
    while (!window_.empty() && window_.front()) {
        window_.pop_front();
        ++window_base_;
    }
    if (on_feedback)
        for (const FeedbackMessage& m : job->feedback) on_feedback(m);
    if (job->early_shade > SC_ZERO_TIME) units_.book(AtResource::Lanes, now, job->early_shade);
    if (on_tile_done) on_tile_done(ctx_issue_[size_t(ctx)], now);
    if (trace_ >= 0) TraceRecorder::active()->complete(trace_, "tile", ctx_issue_[size_t(ctx)], now, job->tile);
    tlm::tlm_generic_payload* gp = ctx_gp_[size_t(ctx)];
    release(ctx);
    retire_job(job);
    tlm::tlm_phase ph = tlm::BEGIN_RESP;
    sc_time d = SC_ZERO_TIME;
    tiles_in->nb_transport_bw(*gp, ph, d);
    issue_ev_.notify(SC_ZERO_TIME);
    if (idle()) idle_ev_.notify();
}

void AtDepthStage::report(nlohmann::json& st) const {
    st["at.depth.tiles"] = tiles_;
    st["at.depth.interlock_waits"] = interlock_waits_;
    st["at.depth.fifo_full"] = fifo_full_;
    st["at.units.compute_busy_ns"] = units_.busy[int(AtResource::Compute)].to_seconds() * 1e9;
    st["at.units.compressor_busy_ns"] = units_.busy[int(AtResource::Compressor)].to_seconds() * 1e9;
    st["at.units.decompressor_busy_ns"] = units_.busy[int(AtResource::Decompressor)].to_seconds() * 1e9;
    st["at.units.shader_lanes_busy_ns"] = units_.busy[int(AtResource::Lanes)].to_seconds() * 1e9;
}

}  // namespace stochz
