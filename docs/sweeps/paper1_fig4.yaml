# Paper I Fig. 4: depth bandwidth relative to RAW (docs/RESULTS.md, scripts/results.py).
# 8x8-sample tiles of four 512-bit lines = 4x4 pixels x 4 spp; a hashed depth-cache
# set index for every placement (the "modulo index" case shows what the plain one costs).
description: Paper I Fig. 4, depth bandwidth of each codec placement relative to RAW
scenes: [scenes/large_terrain.json, scenes/engine.json, scenes/clearcoat.json, scenes/default.json]
set:
  raster.tile_width: 4
  raster.tile_height: 4
  scene.spp: 4
  cache.depth.set_index: xor
cases:
  RAW: {codec.name: raw}
  Post DO: {codec.name: depth_offset, codec.placement: post, codec.depth_offset.max_percent: 50}
  Pre DO: {codec.name: depth_offset, codec.placement: pre, codec.depth_offset.max_percent: 50}
  Pre DO opportunistic: {codec.name: depth_offset, codec.placement: pre, codec.depth_offset.update: opportunistic,
                         codec.depth_offset.max_percent: 50}
  Hybrid DO: {codec.name: depth_offset, codec.placement: hybrid, codec.depth_offset.max_percent: 50}
  Pre DO, modulo index: {codec.name: depth_offset, codec.placement: pre, codec.depth_offset.max_percent: 50,
                         cache.depth.set_index: modulo}
  Post C: {codec.name: combined, codec.placement: post}
  Pre C: {codec.name: combined, codec.placement: pre}
metrics:
  - memory.bytes.depth_read+memory.bytes.depth_write
  - memory.bytes.total
  - codec.compress_calls
  - codec.decompress_calls
  - depth_buffer.hash
baseline: {case: RAW}
