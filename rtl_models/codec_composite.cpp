#include "codec_composite.h"

#include <cstring>
#include <stdexcept>

#include "codec_aham.h"
#include "codec_depth_offset.h"

namespace stochz {

CompositeMember CompositeMember::with_modes(std::unique_ptr<TileCodec> c, std::vector<uint8_t> member_modes,
                                            uint32_t max_lines, uint32_t max_percent) {
    CompositeMember m;
    m.codec = std::move(c);
    m.modes = std::move(member_modes);
    m.max_lines = max_lines;
    m.max_percent = max_percent;
    return m;
}

CompositeMember CompositeMember::by_lines(std::unique_ptr<TileCodec> c, uint32_t max_lines, uint32_t max_percent) {
    CompositeMember m;
    m.codec = std::move(c);
    m.line_indexed = true;
    m.max_lines = max_lines;
    m.max_percent = max_percent;
    return m;
}

CompositeCodec::CompositeCodec(std::string name, std::vector<CompositeMember> members)
    : name_(std::move(name)), members_(std::move(members)) {
    auto claim = [&](uint8_t want, int member, uint8_t member_mode) {
        if (want == 0) {  // next free
            for (uint8_t c = 1; c < 16 && !want; ++c)
                if (table_[c].member < 0) want = c;
            if (!want) throw std::invalid_argument(name_ + ": more than 15 modes");
        }
        if (want > 15 || table_[want].member >= 0)
            throw std::invalid_argument(name_ + ": tile-table mode " + std::to_string(want) + " claimed twice or out of range");
        table_[want] = Slot{member, member_mode};
    };
    // Explicit composite modes first, so "next free" never takes a reserved one.
    for (int pass = 0; pass < 2; ++pass)
        for (size_t i = 0; i < members_.size(); ++i) {
            CompositeMember& m = members_[i];
            if (!m.codec) throw std::invalid_argument(name_ + ": null member");
            if (m.line_indexed) {
                if ((m.line_indexed_mode != 0) == (pass == 0)) claim(m.line_indexed_mode, int(i), 0);
                continue;
            }
            if (m.modes.empty()) throw std::invalid_argument(name_ + ": member without modes");
            if (!m.composite_modes.empty() && m.composite_modes.size() != m.modes.size())
                throw std::invalid_argument(name_ + ": composite_modes and modes differ in length");
            for (size_t j = 0; j < m.modes.size(); ++j) {
                if (m.modes[j] == 0 || m.modes[j] > 15) throw std::invalid_argument(name_ + ": member mode out of 1..15");
                const uint8_t want = m.composite_modes.empty() ? 0 : m.composite_modes[j];
                if ((want != 0) == (pass == 0)) claim(want, int(i), m.modes[j]);
            }
        }
    for (const auto& m : members_) needs_fns_ = needs_fns_ || m.codec->needs_functions();
    scratch_.resize(members_.size());
    wins_.assign(members_.size(), 0);
}

bool CompositeCodec::within_budget(const CompositeMember& m, const TileContext& ctx, uint32_t lines) const {
    return lines <= m.max_lines && uint64_t(lines) * 100 <= uint64_t(m.max_percent) * ctx.raw_lines();
}

const char* CompositeCodec::mode_name(uint8_t mode) const {
    if (mode == 0) return "raw";
    const Slot& s = table_[mode & 15];
    if (mode > 15 || s.member < 0) return "invalid";
    const TileCodec& c = *members_[size_t(s.member)].codec;
    if (s.member_mode) return c.mode_name(s.member_mode);
    // Line-indexed: the name of the member mode this slot last carried.
    return last_lines_[mode] ? c.mode_name(last_lines_[mode]) : c.name();
}

CompressResult CompositeCodec::compress(const TileContext& ctx, TileSamples& in, uint8_t* out) {
    CompressResult best;
    int best_m = -1;
    const size_t bytes = size_t(ctx.raw_lines()) * kLineBytes;
    for (size_t i = 0; i < members_.size(); ++i) {
        CompositeMember& m = members_[i];
        if (m.codec->needs_functions() && !in.fns) continue;  // a function codec without functions: skip
        auto& buf = scratch_[i];
        if (buf.size() < bytes) buf.resize(bytes);
        const CompressResult r = m.codec->compress(ctx, in, buf.data());
        if (!r.ok || !within_budget(m, ctx, r.lines)) continue;
        // Which tile-table mode carries it?
        int cm = -1;
        for (int c = 1; c < 16 && cm < 0; ++c)
            if (table_[c].member == int(i) && (m.line_indexed ? table_[c].member_mode == 0 : table_[c].member_mode == r.mode))
                cm = c;
        if (cm < 0) continue;  // a member mode the composite does not carry
        if (best_m < 0 || r.lines < best.lines) {
            best = r;
            best.mode = uint8_t(cm);
            best_m = int(i);
        }
    }
    if (best_m < 0) return CompressResult{};
    std::memcpy(out, scratch_[size_t(best_m)].data(), size_t(best.lines) * kLineBytes);
    ++wins_[size_t(best_m)];
    if (table_[best.mode].member_mode == 0) last_lines_[best.mode] = uint8_t(best.lines);
    return best;
}

bool CompositeCodec::decompress(const TileContext& ctx, const uint8_t* in, uint32_t lines, uint8_t mode,
                                TileSamples& out) {
    out.refs_valid = false;
    if (mode == 0 || mode > 15) return false;
    const Slot& s = table_[mode];
    if (s.member < 0) return false;
    CompositeMember& m = members_[size_t(s.member)];
    if (!within_budget(m, ctx, lines) || lines > 255) return false;  // the encoder never stores such a tile
    const uint8_t member_mode = s.member_mode ? s.member_mode : uint8_t(lines);
    if (s.member_mode == 0) last_lines_[mode] = uint8_t(lines);
    return m.codec->decompress(ctx, in, lines, member_mode, out);
}

std::unique_ptr<CompositeCodec> make_aham11_do(uint32_t do_ref_bits, bool do_opportunistic) {
    std::vector<CompositeMember> ms;
    // AHAM11's tile-table modes are Paper II's mode bits; keep them as they are.
    std::vector<uint8_t> am;
    for (uint8_t mode = 1; mode < 16; ++mode)
        if (Aham11Codec::valid_mode(mode)) am.push_back(mode);
    CompositeMember a = CompositeMember::with_modes(std::make_unique<Aham11Codec>(), am);
    a.composite_modes = am;
    ms.push_back(std::move(a));
    CompositeMember d = CompositeMember::by_lines(std::make_unique<DepthOffsetCodec>(do_ref_bits, do_opportunistic));
    d.line_indexed_mode = 4;  // mode bits 1 = 00, mode bits 2 = 01
    ms.push_back(std::move(d));
    return std::make_unique<CompositeCodec>("aham11_do", std::move(ms));
}

}  // namespace stochz
