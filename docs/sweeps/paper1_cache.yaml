# Paper I Fig. 6 (depth bandwidth against depth-cache size) and Fig. 7 (compress /
# decompress calls relative to post-cache DO) on large_terrain (docs/RESULTS.md).
description: Paper I Fig. 6 and 7, each placement against the depth-cache size on large_terrain
scenes: [scenes/large_terrain.json]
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
  Post C: {codec.name: combined, codec.placement: post}
  Pre C: {codec.name: combined, codec.placement: pre}
grid:
  cache.depth.size_kb: [2, 4, 8, 16, 32, 64, 128]
metrics:
  - memory.bytes.depth_read+memory.bytes.depth_write
  - codec.compress_calls
  - codec.decompress_calls
  - depth_buffer.hash
baseline: {case: Post DO}
