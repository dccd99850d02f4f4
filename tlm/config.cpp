#include "config.h"

#include <cmath>
#include <fstream>
#include <sstream>

#include "rtl_models/codec.h"
#include "rtl_models/errors.h"
#include "rtl_models/json_util.h"

namespace stochz {

using nlohmann::json;

json default_config_json() {
    Config c;
    auto cache = [](const CacheConfig& k) {
        return json{{"size_kb", k.size_kb}, {"ways", k.ways}, {"hit_cycles", k.hit_cycles},
                    {"line_bytes", k.line_bytes}, {"set_index", k.set_index}};
    };
    return json{
        {"hiz", {{"algorithm", c.hiz.algorithm}, {"latency_cycles", c.hiz.latency_cycles},
                 {"zmask_layers", c.hiz.zmask_layers}, {"zmask_samples", c.hiz.zmask_samples},
                 {"feedback_latency_ns", c.hiz.feedback_latency_ns},
                 {"feedback_delay_tiles", c.hiz.feedback_delay_tiles},
                 {"feedback_trigger", c.hiz.feedback_trigger}, {"core", c.hiz.core}}},
        {"codec",
         {{"name", c.codec.name},
          {"placement", c.codec.placement},
          {"depth_offset", {{"update", c.codec.do_update}, {"ref_bits", c.codec.do_ref_bits}, {"max_percent", c.codec.do_max_percent}}},
          {"plane", {{"max_planes", c.codec.pe_max_planes}}},
          {"compress_cycles", c.codec.compress_cycles},
          {"compress_interval_cycles", c.codec.compress_interval_cycles},
          {"decompress_cycles", c.codec.decompress_cycles},
          {"decompress_interval_cycles", c.codec.decompress_interval_cycles}}},
        {"cache", {{"depth", cache(c.cache.depth)}, {"hiz", cache(c.cache.hiz)},
                   {"tile_table", cache(c.cache.tile_table)}}},
        {"memory",
         {{"latency_ns", c.memory.latency_ns},
          {"bytes_per_cycle", c.memory.bytes_per_cycle},
          {"clock_mhz", c.memory.clock_mhz},
          {"transaction_bytes", c.memory.transaction_bytes},
          {"model", c.memory.model},
          {"channels", c.memory.channels},
          {"page_policy", c.memory.page_policy},
          {"bus_queue_depth", c.memory.bus_queue_depth}}},
        {"timing", {{"mode", c.timing.mode}, {"quantum_ns", c.timing.quantum_ns},
                    {"clock_mhz", c.timing.clock_mhz}, {"allow_large_quantum", c.timing.allow_large_quantum},
                    {"watchdog_ms", c.timing.watchdog_ms}, {"watchdog_sim_ns", c.timing.watchdog_sim_ns},
                    {"stall_ns", c.timing.stall_ns}, {"series_bin_ns", c.timing.series_bin_ns},
                    {"debug_stall", c.timing.debug_stall}, {"bus_order_check", c.timing.bus_order_check}}},
        {"raster",
         {{"tile_width", c.raster.tile_width},
          {"tile_height", c.raster.tile_height},
          {"tile_samples", c.raster.tile_samples},
          {"tile_split", c.raster.tile_split},
          {"defocus_coefficients", c.raster.defocus_coefficients},
          {"descriptor_origin", c.raster.descriptor_origin},
          {"traversal", c.raster.traversal},
          {"sample_table_mb", c.raster.sample_table_mb},
          {"samples_per_cycle", c.raster.samples_per_cycle},
          {"setup_cycles", c.raster.setup_cycles},
          {"fifo_depth", c.raster.fifo_depth}}},
        {"frontend", {{"cycles_per_triangle", c.frontend.cycles_per_triangle}}},
        {"ztest",
         {{"samples_per_cycle", c.ztest.samples_per_cycle},
          {"fifo_depth", c.ztest.fifo_depth},
          {"tiles_in_flight", c.ztest.tiles_in_flight}}},
        {"shader", {{"samples_per_cycle", c.shader.samples_per_cycle}, {"fifo_depth", c.shader.fifo_depth}}},
        {"depth", {{"format", format_name(c.depth.format)}}},
        {"scene", {{"spp", c.scene.spp}, {"seed", c.scene.seed}, {"width", c.scene.width},
                   {"height", c.scene.height}}},
    };
}


static bool same_kind(const json& def, const json& v) {
    if (def.is_object()) return v.is_object();
    if (def.is_boolean()) return v.is_boolean();
    if (def.is_string()) return v.is_string();
    if (def.is_number_float()) return v.is_number();
    if (def.is_number_integer() || def.is_number_unsigned()) {
        if (v.is_number_integer() || v.is_number_unsigned()) return true;
        // 16.0 is accepted for an integer field; 16.5 is not.
        return v.is_number_float() && std::isfinite(v.get<double>()) &&
               v.get<double>() == std::floor(v.get<double>());
    }
    return false;
}

void merge_config(json& base, const json& patch, const std::string& file, const std::string& path) {
    if (!patch.is_object())
        throw input_error(file, path.empty() ? "<root>" : path,
                          std::string("expected an object, got ") + json_type_name(patch));
    for (auto it = patch.begin(); it != patch.end(); ++it) {
        std::string p = path.empty() ? it.key() : path + "." + it.key();
        if (!base.contains(it.key())) throw input_error(file, p, "unknown configuration key");
        json& dst = base[it.key()];
        if (!same_kind(dst, it.value()))
            throw input_error(file, p, std::string("expected ") + json_type_name(dst) + ", got " +
                                           json_type_name(it.value()));
        if (dst.is_object()) merge_config(dst, it.value(), file, p);
        else if ((dst.is_number_integer() || dst.is_number_unsigned()) && it.value().is_number_float())
            dst = int64_t(it.value().get<double>());
        else dst = it.value();
    }
}

void apply_set(json& cfg, const std::string& a) {
    auto eq = a.find('=');
    if (eq == std::string::npos || eq == 0)
        throw input_error("--set", a, "expected key.path=value");
    std::string key = a.substr(0, eq), val = a.substr(eq + 1);
    json v;
    try {
        v = json::parse(val);
    } catch (const json::exception&) {
        v = val;  // bare words are strings: hiz.algorithm=zmask
    }
    // Build the nested patch {"a": {"b": v}} and merge it, so --set obeys the same rules as files.
    json patch = v;
    size_t end = key.size();
    while (true) {
        size_t dot = key.rfind('.', end - 1);
        std::string part = key.substr(dot == std::string::npos ? 0 : dot + 1,
                                      end - (dot == std::string::npos ? 0 : dot + 1));
        if (part.empty()) throw input_error("--set", key, "empty path component");
        patch = json{{part, patch}};
        if (dot == std::string::npos) break;
        end = dot;
    }
    // A leaf that is an object in the schema cannot be set as a whole.
    merge_config(cfg, patch, "--set", "");
}

namespace {
struct Reader {
    const json& root;
    const std::string& file;
    const json& at(const std::string& path) const {
        const json* j = &root;
        size_t s = 0;
        while (true) {
            size_t d = path.find('.', s);
            j = &j->at(path.substr(s, d == std::string::npos ? std::string::npos : d - s));
            if (d == std::string::npos) return *j;
            s = d + 1;
        }
    }
    uint64_t u(const std::string& p, uint64_t lo, uint64_t hi) const {
        const json& j = at(p);
        double v = j.get<double>();
        if (!(v >= double(lo) && v <= double(hi)))
            throw input_error(file, p, "value " + j.dump() + " out of range [" + std::to_string(lo) +
                                           ", " + std::to_string(hi) + "]");
        return uint64_t(v);
    }
    double f(const std::string& p, double lo, double hi, bool lo_open = false) const {
        double v = at(p).get<double>();
        if (!std::isfinite(v) || v < lo || v > hi || (lo_open && v == lo)) {
            std::ostringstream os;
            os << "value " << at(p).dump() << " out of range " << (lo_open ? "(" : "[") << lo
               << ", " << hi << "]";
            throw input_error(file, p, os.str());
        }
        return v;
    }
    std::string s(const std::string& p, std::initializer_list<const char*> allowed) const {
        std::string v = at(p).get<std::string>();
        bool known = false;
        for (auto a : allowed) known = known || v == a;
        if (!known) {
            std::string list;
            for (auto a : allowed) list += std::string(list.empty() ? "" : " | ") + a;
            throw input_error(file, p, "unknown value \"" + v + "\" (expected " + list + ")");
        }
        return v;
    }
};

bool pow2(uint64_t v) { return v && !(v & (v - 1)); }

// Codec x placement x cache combinations the model implements (tlm/codec_unit.h).
void check_codec_combination(const Config& c, const std::string& file) {
    const Config::Codec& k = c.codec;
    if (!k.compressing()) return;  // RAW: the placement changes nothing
    const uint64_t tile_bytes = uint64_t(c.raster.tile_width) * c.raster.tile_height * c.tile_samples() * 4;
    if (k.placement == "hybrid" && k.name != "depth_offset")
        throw input_error(file, "codec.placement",
                          "hybrid (opportunistic pre-cache + brute-force post-cache depth offset) needs codec.name=depth_offset");
    if (k.do_update == "opportunistic" && k.placement == "post")
        throw input_error(file, "codec.depth_offset.update",
                          "opportunistic depth offset needs the triangle's HiZ bounds: placement pre or hybrid");
    if (k.placement == "post") {
        // The post-cache depth cache allocates whole tiles.
        const uint64_t lines = uint64_t(c.cache.depth.size_kb) * 1024 / tile_bytes;
        if (lines == 0)
            throw input_error(file, "cache.depth.size_kb",
                              "a post-cache depth cache holds whole tiles of " + std::to_string(tile_bytes) + " bytes");
        if (c.cache.depth.ways && c.cache.depth.ways <= lines && lines % c.cache.depth.ways)
            throw input_error(file, "cache.depth.ways",
                              "post-cache depth cache of " + std::to_string(lines) + " tiles is not a multiple of " +
                                  std::to_string(c.cache.depth.ways) + " ways");
    } else if (c.cache.depth.line_bytes != kLineBytes) {
        throw input_error(file, "cache.depth.line_bytes",
                          "a pre-cache (compressed) depth cache keys 64-byte lines");
    }
}
}  // namespace

Config parse_config(const json& cfg, const std::string& file) {
    Reader r{cfg, file};
    Config c;
    c.hiz.algorithm = r.s("hiz.algorithm", {"none", "oracle", "forward", "instant_feedback", "feedback", "zmask",
                           "packed_zmask", "tzslice"});
    c.hiz.latency_cycles = uint32_t(r.u("hiz.latency_cycles", 0, 1000));
    c.hiz.zmask_layers = uint32_t(r.u("hiz.zmask_layers", 2, 4));
    c.hiz.feedback_latency_ns = r.f("hiz.feedback_latency_ns", 0.0, 1e9);
    c.hiz.feedback_delay_tiles = r.u("hiz.feedback_delay_tiles", 0, uint64_t(1) << 40);
    if (c.hiz.feedback_delay_tiles && c.hiz.algorithm != "feedback")
        throw input_error(file, "hiz.feedback_delay_tiles", "is only used by hiz.algorithm=feedback (got " + c.hiz.algorithm + ")");
    c.hiz.feedback_trigger = r.s("hiz.feedback_trigger", {"update", "eviction"});
    if (c.hiz.feedback_trigger == "eviction" && c.hiz.algorithm != "feedback" && c.hiz.algorithm != "instant_feedback")
        throw input_error(file, "hiz.feedback_trigger",
                          "eviction is only used by hiz.algorithm=feedback or instant_feedback (got " + c.hiz.algorithm + ")");
    if (c.hiz.algorithm == "packed_zmask" && c.hiz.zmask_layers != 2)
        throw input_error(file, "hiz.zmask_layers", "PACKED ZMASK has two layers (its 128-bit tile has room for three values)");
    c.hiz.core = r.s("hiz.core", {"cpp", "rtl"});
    if (c.hiz.core == "rtl" && c.hiz.algorithm != "zmask")
        throw input_error(file, "hiz.core", "rtl implements the ZMASK test and update only (hiz.algorithm=zmask, got " +
                                                c.hiz.algorithm + ")");
    c.hiz.zmask_samples = uint32_t(r.u("hiz.zmask_samples", 16, 128));
    if (!pow2(c.hiz.zmask_samples)) throw input_error(file, "hiz.zmask_samples", "must be 16, 32, 64 or 128");
    c.codec.placement = r.s("codec.placement", {"pre", "post", "hybrid"});
    c.codec.do_update = r.s("codec.depth_offset.update", {"brute", "opportunistic"});
    c.codec.do_ref_bits = uint32_t(r.u("codec.depth_offset.ref_bits", 16, 32));
    if (c.codec.do_ref_bits != 16 && c.codec.do_ref_bits != 32)
        throw input_error(file, "codec.depth_offset.ref_bits", "must be 16 or 32");
    c.codec.do_max_percent = uint32_t(r.u("codec.depth_offset.max_percent", 1, 100));
    c.codec.pe_max_planes = uint32_t(r.u("codec.plane.max_planes", 1, 8));
    c.codec.compress_cycles = uint32_t(r.u("codec.compress_cycles", 0, 100000));
    c.codec.compress_interval_cycles = uint32_t(r.u("codec.compress_interval_cycles", 0, 100000));
    c.codec.decompress_cycles = uint32_t(r.u("codec.decompress_cycles", 0, 100000));
    c.codec.decompress_interval_cycles = uint32_t(r.u("codec.decompress_interval_cycles", 0, 100000));
    {
        // Every name here is one make_codec builds (rtl_models/codec.cpp).
        const std::string name = r.at("codec.name").get<std::string>();
        bool known = false;
        for (const char* a : {"raw", "depth_offset", "plane", "combined", "anchor", "aham11", "aham11_do", "gpe"})
            known = known || name == a;
        if (!known)
            throw input_error(file, "codec.name", "unknown value \"" + name +
                              "\" (expected raw | depth_offset | plane | combined | anchor | aham11 | aham11_do | gpe)");
        c.codec.name = name;
    }
    auto cache = [&](const std::string& p, CacheConfig& k) {
        k.size_kb = uint32_t(r.u(p + ".size_kb", 1, 1u << 20));
        k.ways = uint32_t(r.u(p + ".ways", 0, 64));
        k.hit_cycles = uint32_t(r.u(p + ".hit_cycles", 0, 1000));
        k.line_bytes = uint32_t(r.u(p + ".line_bytes", 64, 256));
        if (k.line_bytes != 64 && k.line_bytes != 128 && k.line_bytes != 256)
            throw input_error(file, p + ".line_bytes", "must be 64, 128 or 256");
        k.set_index = r.s(p + ".set_index", {"modulo", "xor"});
        uint64_t lines = uint64_t(k.size_kb) * 1024 / k.line_bytes;
        if (k.ways && lines % k.ways)
            throw input_error(file, p + ".ways", "cache of " + std::to_string(lines) +
                                                     " lines is not a multiple of " +
                                                     std::to_string(k.ways) + " ways");
    };
    cache("cache.depth", c.cache.depth);
    cache("cache.hiz", c.cache.hiz);
    cache("cache.tile_table", c.cache.tile_table);
    c.memory.latency_ns = r.f("memory.latency_ns", 0.0, 1e6);
    c.memory.bytes_per_cycle = uint32_t(r.u("memory.bytes_per_cycle", 1, 4096));
    c.memory.clock_mhz = r.f("memory.clock_mhz", 0.0, 1e5, true);
    c.memory.transaction_bytes = uint32_t(r.u("memory.transaction_bytes", 16, 64));
    if (c.memory.transaction_bytes != 16 && c.memory.transaction_bytes != 32 && c.memory.transaction_bytes != 64)
        throw input_error(file, "memory.transaction_bytes", "must be 16, 32 or 64");
    c.memory.model = r.s("memory.model", {"fixed", "ddr4_2400", "lpddr4_3200", "gddr6_16g", "hbm2", "hbm2_14_14_14"});
    c.memory.channels = uint32_t(r.u("memory.channels", 1, 64));
    c.memory.page_policy = r.s("memory.page_policy", {"open", "closed"});
    c.memory.bus_queue_depth = uint32_t(r.u("memory.bus_queue_depth", 0, 4096));
    c.timing.mode = r.s("timing.mode", {"functional", "lt", "at"});
    if (c.hiz.core == "rtl" && c.timing.mode == "at")  // the RTL runs in delta cycles inside the HiZ call (LT)
        throw input_error(file, "hiz.core", "rtl with timing.mode=at is not implemented (use lt or functional)");
    c.timing.quantum_ns = r.f("timing.quantum_ns", 0.0, 1e9, true);
    c.timing.clock_mhz = r.f("timing.clock_mhz", 0.0, 1e5, true);
    c.timing.allow_large_quantum = r.at("timing.allow_large_quantum").get<bool>();
    c.timing.watchdog_ms = r.f("timing.watchdog_ms", 0.0, 1e9);
    c.timing.watchdog_sim_ns = r.f("timing.watchdog_sim_ns", 0.0, 1e15);
    c.timing.stall_ns = r.f("timing.stall_ns", 0.0, 1e12, true);
    c.timing.series_bin_ns = r.f("timing.series_bin_ns", 1.0, 1e9);
    c.timing.bus_order_check = r.at("timing.bus_order_check").get<bool>();
    c.timing.debug_stall = r.s("timing.debug_stall", {"none", "rasterizer", "bus", "rasterizer_spin"});
    c.raster.tile_width = uint32_t(r.u("raster.tile_width", 1, 64));
    c.raster.tile_height = uint32_t(r.u("raster.tile_height", 1, 64));
    if (!pow2(c.raster.tile_width)) throw input_error(file, "raster.tile_width", "must be a power of two");
    if (!pow2(c.raster.tile_height)) throw input_error(file, "raster.tile_height", "must be a power of two");
    c.raster.tile_samples = uint32_t(r.u("raster.tile_samples", 0, 16));
    c.raster.tile_split = r.s("raster.tile_split", {"time", "lens"});
    c.raster.defocus_coefficients = uint32_t(r.u("raster.defocus_coefficients", 6, 8));
    if (c.raster.defocus_coefficients != 6 && c.raster.defocus_coefficients != 8)
        throw input_error(file, "raster.defocus_coefficients", "must be 8 or 6");
    c.raster.descriptor_origin = r.s("raster.descriptor_origin", {"local", "screen", "grid8"});
    c.raster.traversal = r.s("raster.traversal", {"hull", "brute"});
    c.raster.sample_table_mb = uint32_t(r.u("raster.sample_table_mb", 1, 65536));
    c.raster.samples_per_cycle = uint32_t(r.u("raster.samples_per_cycle", 1, 4096));
    c.raster.setup_cycles = uint32_t(r.u("raster.setup_cycles", 0, 10000));
    c.raster.fifo_depth = uint32_t(r.u("raster.fifo_depth", 1, 4096));
    c.frontend.cycles_per_triangle = uint32_t(r.u("frontend.cycles_per_triangle", 0, 100000));
    c.ztest.samples_per_cycle = uint32_t(r.u("ztest.samples_per_cycle", 1, 4096));
    c.ztest.fifo_depth = uint32_t(r.u("ztest.fifo_depth", 1, 4096));
    c.ztest.tiles_in_flight = uint32_t(r.u("ztest.tiles_in_flight", 1, 4096));
    c.shader.samples_per_cycle = uint32_t(r.u("shader.samples_per_cycle", 1, 4096));
    c.shader.fifo_depth = uint32_t(r.u("shader.fifo_depth", 1, 4096));
    std::string fmt = r.at("depth.format").get<std::string>();
    if (!parse_format(fmt, c.depth.format))
        throw input_error(file, "depth.format",
                          "unknown format \"" + fmt +
                              "\" (expected unorm16 | unorm24 | unorm32 | float32 | float32_complementary)");
    c.scene.spp = uint32_t(r.u("scene.spp", 1, 16));
    if (!pow2(c.scene.spp)) throw input_error(file, "scene.spp", "must be 1, 2, 4, 8 or 16");
    c.scene.seed = r.u("scene.seed", 0, (uint64_t(1) << 53));
    c.scene.width = uint32_t(r.u("scene.width", 0, 16384));
    c.scene.height = uint32_t(r.u("scene.height", 0, 16384));
    if (c.raster.tile_samples && (!pow2(c.raster.tile_samples) || c.raster.tile_samples > c.scene.spp))
        throw input_error(file, "raster.tile_samples",
                          "must be 0 (all samples) or a power of two dividing scene.spp = " + std::to_string(c.scene.spp));
    uint64_t tile_samples = uint64_t(c.raster.tile_width) * c.raster.tile_height * c.tile_samples();
    if (tile_samples > 4096)
        throw input_error(file, "raster.tile_width",
                          "tile of " + std::to_string(tile_samples) + " samples exceeds 4096");
    if (c.hiz.algorithm == "zmask" && tile_samples % c.hiz.zmask_samples)
        throw input_error(file, "hiz.zmask_samples",
                          "ZMASK tiles of " + std::to_string(c.hiz.zmask_samples) + " samples do not divide a depth tile of " +
                              std::to_string(tile_samples));
    if (c.hiz.algorithm == "packed_zmask" && tile_samples % 128)
        throw input_error(file, "raster.tile_width",
                          "PACKED ZMASK tiles of 128 samples do not divide a depth tile of " + std::to_string(tile_samples));
    if (c.hiz.algorithm == "tzslice" && (c.raster.tile_width % 4 || c.raster.tile_height % 4))
        throw input_error(file, "raster.tile_width", "TZSLICE slices are 4x4 pixels: tile_width and tile_height must be multiples of 4");
    if ((tile_samples * 4) % kLineBytes)
        throw input_error(file, "raster.tile_width",
                          "tile of " + std::to_string(tile_samples) +
                              " samples is not a whole number of 64-byte lines (needs 16n samples)");
    check_codec_combination(c, file);
    return c;
}

double shortest_loop_latency_ns(const Config& c) {
    if (c.hiz.algorithm != "feedback") return 0.0;
    return c.hiz.feedback_latency_ns + double(c.hiz.latency_cycles + 1) * 1000.0 / c.timing.clock_mhz;
}

void check_quantum_rule(const Config& c, const std::string& file) {
    if (c.timing.mode != "lt" || c.timing.allow_large_quantum) return;
    const double loop = shortest_loop_latency_ns(c);
    if (loop > 0.0 && c.timing.quantum_ns > loop) {
        std::ostringstream os;
        os << "quantum " << c.timing.quantum_ns << " ns exceeds the shortest feedback loop (" << loop
           << " ns: hiz.feedback_latency_ns + HiZ and depth-unit cycles); lower it or set "
              "timing.allow_large_quantum=true";
        throw input_error(file, "timing.quantum_ns", os.str());
    }
}

json read_json_file(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw input_error(path, "", "cannot open file");
    std::stringstream ss;
    ss << in.rdbuf();
    try {
        return json::parse(ss.str());
    } catch (const json::parse_error& e) {
        std::string what = e.what();
        for (auto& ch : what) if (ch == '\n') ch = ' ';
        throw input_error(path, "byte " + std::to_string(e.byte), "malformed JSON (" + what + ")");
    }
}

const std::vector<Preset>& presets() {
    static const std::vector<Preset> p = {
        {"default", "8x8-pixel tiles, RAW codec, FORWARD HiZ, 32 kB depth / 16 kB HiZ / 4 kB tile-table caches, LT timing",
         json::object()},
        {"no_hiz", "the default without HiZ culling: every tile goes to the per-sample depth test",
         json{{"hiz", {{"algorithm", "none"}}}}},
        {"paper1_raw", "Paper I's memory system: 8x8 tiles, 64 B lines, RAW depth, 64 kB tile cache, 4 kB tile-table cache",
         json{{"raster", {{"tile_width", 8}, {"tile_height", 8}}},
              {"cache", {{"depth", {{"size_kb", 64}}}, {"tile_table", {{"size_kb", 4}}}}}}},
        {"paper3_raw_baseline", "Paper III's efficient RAW baseline: tiles of one cache line, 4x4 pixels x 1 sample (any spp)",
         json{{"raster", {{"tile_width", 4}, {"tile_height", 4}, {"tile_samples", 1}}}}},
        {"paper4_forward", "Paper IV's setup with FORWARD HiZ: 32 kB depth cache, 16 kB HiZ cache, LRU, 64 B lines",
         json{{"cache", {{"depth", {{"size_kb", 32}}}, {"hiz", {{"size_kb", 16}}}}}, {"hiz", {{"algorithm", "forward"}}}}},
        {"paper4_zmask", "Paper IV's ZMASK: 32-sample ZMASK tiles, two zmax layers, 16 kB HiZ cache, 32 kB depth cache",
         json{{"cache", {{"depth", {{"size_kb", 32}}}, {"hiz", {{"size_kb", 16}}}}},
              {"hiz", {{"algorithm", "zmask"}, {"zmask_layers", 2}, {"zmask_samples", 32}}}}},
        {"paper4_packed_zmask", "Paper IV's PACKED ZMASK: 128-sample tiles, 4e11m bounds, 82-bit compressed mask, 4 tiles a 112 B HiZ cache line packed to 64 B",
         json{{"cache", {{"depth", {{"size_kb", 32}}}, {"hiz", {{"size_kb", 16}}}}}, {"hiz", {{"algorithm", "packed_zmask"}, {"zmask_layers", 2}}}}},
        {"paper4_tzslice", "Paper IV's motion-blur baseline TZSLICE: a 32-bit zmax per 4x4x1 time slice, forward + instant feedback updates",
         json{{"cache", {{"depth", {{"size_kb", 32}}}, {"hiz", {{"size_kb", 16}}}}}, {"hiz", {{"algorithm", "tzslice"}}}}},
        {"paper2_16spp_4x4x4", "Paper II's 16 spp layout: a 4x4-pixel region is four 4x4x4 tiles split along time",
         json{{"scene", {{"spp", 16}}}, {"raster", {{"tile_width", 4}, {"tile_height", 4}, {"tile_samples", 4}, {"tile_split", "time"}}}}},
        {"paper3_16spp_8x8x4", "Paper III's 16 spp tiles: 8x8 pixels x 4 samples (time strata), 16 lines a tile",
         json{{"scene", {{"spp", 16}}}, {"raster", {{"tile_width", 8}, {"tile_height", 8}, {"tile_samples", 4}, {"tile_split", "time"}}}}},
        {"paper3_4spp_16x16x1", "Paper III's 4 spp tiles: 16x16 pixels x 1 sample, 16 lines a tile",
         json{{"raster", {{"tile_width", 16}, {"tile_height", 16}, {"tile_samples", 1}}}}},
        // Paper I: 8x8-sample tiles with 512-bit lines (4 lines a tile). At our
        // default 4 spp that is 4x4 pixels x 4 samples, so the presets keep the
        // scene's sample pattern (8x8 pixels at 1 spp would change the image).
        {"paper1_do_post", "Paper I post-cache depth offset: 4x4x4 tiles (64 samples, 4 lines), 32 kB depth cache of whole tiles",
         json{{"raster", {{"tile_width", 4}, {"tile_height", 4}}}, {"cache", {{"depth", {{"size_kb", 32}}}}},
              {"codec", {{"name", "depth_offset"}, {"placement", "post"}, {"depth_offset", {{"max_percent", 50}}}}}}},
        {"paper1_do_pre", "Paper I pre-cache depth offset (brute force): compressed tiles in a 32 kB cache of 64 B lines",
         json{{"raster", {{"tile_width", 4}, {"tile_height", 4}}}, {"cache", {{"depth", {{"size_kb", 32}}}}},
              {"codec", {{"name", "depth_offset"}, {"placement", "pre"}, {"depth_offset", {{"max_percent", 50}}}}}}},
        {"paper1_do_opportunistic", "Paper I pre-cache opportunistic depth offset: references grown from the HiZ triangle bounds",
         json{{"raster", {{"tile_width", 4}, {"tile_height", 4}}}, {"cache", {{"depth", {{"size_kb", 32}}}}},
              {"codec", {{"name", "depth_offset"}, {"placement", "pre"}, {"depth_offset", {{"update", "opportunistic"}, {"max_percent", 50}}}}}}},
        {"paper1_combined_pre", "Paper I pre-cache combined codec: plane encoding (4 planes) at 25%, depth offset at 50%",
         json{{"raster", {{"tile_width", 4}, {"tile_height", 4}}}, {"cache", {{"depth", {{"size_kb", 32}}}}},
              {"codec", {{"name", "combined"}, {"placement", "pre"}, {"plane", {{"max_planes", 4}}}}}}},
        {"paper1_combined_post", "Paper I post-cache combined codec: whole tiles cached uncompressed, functions kept beside them, compressed on eviction",
         json{{"raster", {{"tile_width", 4}, {"tile_height", 4}}}, {"cache", {{"depth", {{"size_kb", 32}}}}},
              {"codec", {{"name", "combined"}, {"placement", "post"}, {"plane", {{"max_planes", 4}}}}}}},
        {"paper1_hybrid", "Paper I hybrid: opportunistic depth offset pre-cache, brute force on eviction of a wholly cached RAW tile",
         json{{"raster", {{"tile_width", 4}, {"tile_height", 4}}}, {"cache", {{"depth", {{"size_kb", 32}}}}},
              {"codec", {{"name", "depth_offset"}, {"placement", "hybrid"}, {"depth_offset", {{"max_percent", 50}}}}}}},
        {"paper2_aham11", "Paper II: AHAM11 post-cache on 8x8x4 tiles (4 spp, 16 lines a tile)",
         json{{"raster", {{"tile_width", 8}, {"tile_height", 8}, {"tile_samples", 0}}},
              {"codec", {{"name", "aham11"}, {"placement", "post"}}}}},
        {"paper2_aham11_do", "Paper II: AHAM11 + depth offset post-cache on 8x8x4 tiles (4 spp)",
         json{{"raster", {{"tile_width", 8}, {"tile_height", 8}, {"tile_samples", 0}}},
              {"codec", {{"name", "aham11_do"}, {"placement", "post"}}}}},
        {"paper3_gpe", "Paper III: GPE pre-cache on 16x16x1 tiles (4 spp, 16 lines a tile)",
         json{{"raster", {{"tile_width", 16}, {"tile_height", 16}, {"tile_samples", 1}}},
              {"codec", {{"name", "gpe"}, {"placement", "pre"}}}}},
        {"paper3_gpe_16spp", "Paper III: GPE pre-cache on 8x8x4 tiles at 16 spp (time strata, 16 lines a tile)",
         json{{"scene", {{"spp", 16}}},
              {"raster", {{"tile_width", 8}, {"tile_height", 8}, {"tile_samples", 4}, {"tile_split", "time"}}},
              {"codec", {{"name", "gpe"}, {"placement", "pre"}}}}},
        {"paper3_do", "Paper III's depth offset comparison: DO pre-cache on 16x16x1 tiles (4 spp)",
         json{{"raster", {{"tile_width", 16}, {"tile_height", 16}, {"tile_samples", 1}}},
              {"codec", {{"name", "depth_offset"}, {"placement", "pre"}, {"depth_offset", {{"max_percent", 50}}}}}}},
        {"functional", "untimed functional mode: same depth buffer and byte counts, no simulated time",
         json{{"timing", {{"mode", "functional"}}}}},
    };
    return p;
}

const Preset* find_preset(const std::string& name) {
    for (const auto& p : presets())
        if (p.name == name) return &p;
    return nullptr;
}

ResolvedConfig resolve_config(const std::string& preset, const std::string& file, const std::vector<std::string>& sets) {
    ResolvedConfig r;
    r.json = default_config_json();
    // The same layers over a copy whose quantum is a sentinel tell whether
    // the user chose a quantum at all (the quantum rule, docs/TIMING.md).
    nlohmann::json probe = default_config_json();
    probe["timing"]["quantum_ns"] = -1.0;
    if (!preset.empty()) {
        const Preset* p = find_preset(preset);
        if (!p) throw input_error("--preset", preset, "unknown preset (see `stochz presets`)");
        merge_config(r.json, p->patch, "preset " + p->name);
        merge_config(probe, p->patch, "preset " + p->name);
    }
    std::string cfg_file = "<defaults>";
    if (!file.empty()) {
        nlohmann::json f = read_json_file(file);
        merge_config(r.json, f, file);
        merge_config(probe, f, file);
        cfg_file = file;
    }
    for (const auto& s : sets) {
        apply_set(r.json, s);
        apply_set(probe, s);
    }
    const std::string src = sets.empty() ? cfg_file : cfg_file + " + --set";
    r.cfg = parse_config(r.json, src);
    // No quantum given: the default 1 us, or the shortest feedback loop if shorter.
    const double loop = shortest_loop_latency_ns(r.cfg);
    if (probe["timing"]["quantum_ns"].get<double>() < 0 && loop > 0 && r.cfg.timing.quantum_ns > loop) {
        r.json["timing"]["quantum_ns"] = loop;
        r.cfg.timing.quantum_ns = loop;
    }
    check_quantum_rule(r.cfg, src);
    return r;
}

}  // namespace stochz
