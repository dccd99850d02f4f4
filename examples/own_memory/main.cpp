// Example 2: the depth pipeline bound to a memory target written here.
//
//   own_memory [SCENE] [--set key.path=value ...]
//
// Three pipelines render the same frame in one simulation, each on its own
// FixedLatencyMemory (below) of 50, 100 and 200 ns. The frame time follows
// the latency, the depth buffer does not: the example exits 1 unless every
// hash is equal and every doubling of the latency gives a longer frame.
// Runs in LT (the default) and AT (--set timing.mode=at).
#include <cstring>
#include <iomanip>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include <stochz/stochz.h>
#include <systemc>
#include <tlm>
#include <tlm_utils/simple_target_socket.h>

// A memory of your own: a byte array that answers every access after a fixed
// latency (no bandwidth limit, no contention). Blocking transport is all it
// implements; in AT the socket's built-in conversion turns the pipeline's
// four phases into these calls.
struct FixedLatencyMemory : sc_core::sc_module {
    tlm_utils::simple_target_socket<FixedLatencyMemory> target;

    FixedLatencyMemory(sc_core::sc_module_name name, uint64_t bytes, sc_core::sc_time latency)
        : sc_module(name), target("target"), store_(bytes, 0), latency_(latency) {
        target.register_b_transport(this, &FixedLatencyMemory::b_transport);
        target.register_transport_dbg(this, &FixedLatencyMemory::transport_dbg);
    }
    uint64_t accesses() const { return accesses_; }

private:
    bool in_range(const tlm::tlm_generic_payload& gp) const {
        const uint64_t a = gp.get_address(), n = gp.get_data_length();
        return a + n <= store_.size() && a + n >= a;
    }
    void copy(tlm::tlm_generic_payload& gp) {
        uint8_t* m = store_.data() + gp.get_address();
        if (gp.is_read()) std::memcpy(gp.get_data_ptr(), m, gp.get_data_length());
        else if (gp.is_write()) std::memcpy(m, gp.get_data_ptr(), gp.get_data_length());
    }
    void b_transport(tlm::tlm_generic_payload& gp, sc_core::sc_time& delay) {
        if (gp.get_command() == tlm::TLM_IGNORE_COMMAND) {  // e.g. the pipeline's Fence: nothing to do
            gp.set_response_status(tlm::TLM_OK_RESPONSE);
            return;
        }
        if (!in_range(gp)) {
            gp.set_response_status(tlm::TLM_ADDRESS_ERROR_RESPONSE);
            return;
        }
        // In AT the data has already moved by debug transport: timing only.
        if (!gp.get_extension<stochz::TimingOnly>()) copy(gp);
        ++accesses_;
        delay += latency_;
        gp.set_response_status(tlm::TLM_OK_RESPONSE);
    }
    unsigned int transport_dbg(tlm::tlm_generic_payload& gp) {
        if (!in_range(gp)) return 0;
        copy(gp);
        return gp.get_data_length();
    }
    std::vector<uint8_t> store_;
    sc_core::sc_time latency_;
    uint64_t accesses_ = 0;
};

int sc_main(int argc, char** argv) {
    std::string scene_file;
    std::vector<std::string> sets;
    for (int i = 1; i < argc; ++i) {
        if (std::string(argv[i]) == "--set" && i + 1 < argc) sets.push_back(argv[++i]);
        else scene_file = argv[i];
    }
    try {
        const stochz::ResolvedConfig rc = stochz::resolve_config("", "", sets);
        const stochz::Scene scene = stochz::resolve_scene_size(
            scene_file.empty() ? stochz::default_scene() : stochz::load_scene_file(scene_file), rc.cfg);
        stochz::PipelineOptions opt;
        opt.width = scene.width;
        opt.height = scene.height;

        const double latencies_ns[] = {50, 100, 200};
        std::vector<std::unique_ptr<stochz::DepthPipeline>> gpus;
        std::vector<std::unique_ptr<FixedLatencyMemory>> mems;
        for (double l : latencies_ns) {
            const std::string n = std::to_string(int(l));
            gpus.push_back(std::make_unique<stochz::DepthPipeline>(("gpu_" + n).c_str(), rc.cfg, opt));
            mems.push_back(std::make_unique<FixedLatencyMemory>(("mem_" + n + "ns").c_str(), gpus.back()->memory_end(),
                                                                sc_core::sc_time(l, sc_core::SC_NS)));
            gpus.back()->memory.bind(mems.back()->target);
            gpus.back()->render(scene);
        }
        sc_core::sc_start();

        bool ok = true;
        std::cout << "scene " << scene.name << " (" << rc.cfg.timing.mode << "): latency -> frame time\n";
        for (size_t i = 0; i < gpus.size(); ++i) {
            if (!gpus[i]->finished()) {
                std::cerr << "own_memory: " << gpus[i]->stall_message() << "\n";
                return 1;
            }
            const stochz::FrameResult& f = gpus[i]->frames().at(0);
            std::cout << "  " << std::setw(4) << int(latencies_ns[i]) << " ns: " << std::fixed << std::setprecision(3)
                      << f.simulated_ns / 1e3 << " us, " << mems[i]->accesses() << " accesses, " << f.hash << "\n";
            const stochz::FrameResult& first = gpus[0]->frames().at(0);
            if (f.hash != first.hash) {
                std::cerr << "own_memory: the depth buffer changed with the memory latency\n";
                ok = false;
            }
            if (i > 0 && !(f.simulated_ns > gpus[i - 1]->frames().at(0).simulated_ns)) {
                std::cerr << "own_memory: doubling the latency did not lengthen the frame\n";
                ok = false;
            }
        }
        std::cout << "depth_buffer.hash " << gpus[0]->frames().at(0).hash << "\n";
        return ok ? 0 : 1;
    } catch (const stochz::InputError& e) {
        std::cerr << "own_memory: " << e.what() << "\n";
        return 2;
    }
}
