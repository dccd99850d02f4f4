// Composite codec: several codecs behind one tile-table mode field. Compress
// tries every member and keeps the fewest lines (ties: the earlier member);
// a member only counts within its own budget (max_lines, max_percent of the
// raw size), as in Paper I's combined codec (plane encoding at 25%, depth
// offset at 50%) and Paper II's AHAM11 + depth offset.
//
// The 4-bit tile-table mode (1..15) names a member and the member's mode
// through a fixed table built at construction:
//  - a member with explicit modes maps each to a composite mode (given, or
//    the next free number in member order);
//  - a line-indexed member (its mode is its line count, as depth offset)
//    takes ONE composite mode; the decoder recovers the member mode from the
//    tile table's line count. docs/CODECS_SAMPLE.md has the tables.
#pragma once
#include <string>
#include <vector>

#include "codec.h"

namespace stochz {

struct CompositeMember {
    std::unique_ptr<TileCodec> codec;
    uint32_t max_lines = 31;     // counts only at <= max_lines lines
    uint32_t max_percent = 100;  // ... and at <= max_percent % of the tile's raw lines
    bool line_indexed = false;   // member mode == its line count (one composite mode)
    std::vector<uint8_t> modes;            // explicit member modes (not line_indexed)
    std::vector<uint8_t> composite_modes;  // their tile-table modes; empty = next free
    uint8_t line_indexed_mode = 0;         // line_indexed: its tile-table mode; 0 = next free

    static CompositeMember with_modes(std::unique_ptr<TileCodec> c, std::vector<uint8_t> member_modes,
                                      uint32_t max_lines = 31, uint32_t max_percent = 100);
    static CompositeMember by_lines(std::unique_ptr<TileCodec> c, uint32_t max_lines = 31, uint32_t max_percent = 100);
};

class CompositeCodec : public TileCodec {
public:
    // Throws std::invalid_argument if the members need more than 15 modes or
    // two claim the same one.
    CompositeCodec(std::string name, std::vector<CompositeMember> members);

    const char* name() const override { return name_.c_str(); }
    bool needs_functions() const override { return needs_fns_; }
    const char* mode_name(uint8_t mode) const override;
    CompressResult compress(const TileContext& ctx, TileSamples& in, uint8_t* out) override;
    bool decompress(const TileContext& ctx, const uint8_t* in, uint32_t lines, uint8_t mode,
                    TileSamples& out) override;

    // The mode table: member index and member mode (0 = line-indexed) of a
    // tile-table mode, member < 0 if unused.
    struct Slot {
        int member = -1;
        uint8_t member_mode = 0;
    };
    const Slot& slot(uint8_t mode) const { return table_[mode & 15]; }
    size_t member_count() const { return members_.size(); }
    TileCodec& member(size_t i) { return *members_[i].codec; }
    // Tiles each member won (compress calls that kept its output).
    uint64_t wins(size_t i) const { return wins_[i]; }

private:
    bool within_budget(const CompositeMember& m, const TileContext& ctx, uint32_t lines) const;

    std::string name_;
    std::vector<CompositeMember> members_;
    Slot table_[16];
    bool needs_fns_ = false;
    std::vector<std::vector<uint8_t>> scratch_;
    std::vector<uint64_t> wins_;
    mutable uint8_t last_lines_[16] = {};
};

// Paper II's combination: AHAM11 with its own mode bits as tile-table modes,
// depth offset at mode 4 (mode bits 1 = 00, mode bits 2 = 01, §4).
std::unique_ptr<CompositeCodec> make_aham11_do(uint32_t do_ref_bits, bool do_opportunistic);

}  // namespace stochz
