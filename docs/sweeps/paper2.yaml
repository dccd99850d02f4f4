# Paper II: AHAM11 against depth offset, post-cache, relative to RAW (docs/RESULTS.md).
# "RAW, whole tiles" is the same whole-tile post-cache organisation with a codec
# that never compresses (depth offset capped at 1% of the lines).
description: Paper II, AHAM11 and depth offset post-cache against RAW at 4 and 16 spp
scenes: [scenes/chess_motion.json, scenes/spheres_motion.json, scenes/camera_motion.json,
         scenes/skinned_motion.json, scenes/large_terrain.json]
zip:  # 8x8x4 tiles at 4 spp, 4x4x16 at 16 spp: 16 lines a tile either way
  scene.spp: [4, 16]
  raster.tile_width: [8, 4]
  raster.tile_height: [8, 4]
cases:
  RAW: {codec.name: raw, codec.placement: post}
  RAW, whole tiles: {codec.name: depth_offset, codec.placement: post, codec.depth_offset.max_percent: 1}
  DO: {codec.name: depth_offset, codec.placement: post}
  AHAM11: {codec.name: aham11, codec.placement: post}
  AHAM11+DO: {codec.name: aham11_do, codec.placement: post}
metrics:
  - memory.bytes.depth_read+memory.bytes.depth_write
  - depth_buffer.hash
baseline: {case: RAW}
