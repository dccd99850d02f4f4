# The README's example: depth traffic and frame time of four codecs (pre-cache,
# Paper I's compressed depth cache) against the depth-cache size, default scene.
description: Depth traffic and frame time against depth-cache size for four pre-cache codecs
scenes: [default]
set: {codec.placement: pre}
grid:
  cache.depth.size_kb: [2, 4, 8, 16, 32, 64]
  codec.name: [raw, depth_offset, plane, combined]
metrics:
  - memory.bytes.depth_read+memory.bytes.depth_write
  - frame.simulated_ns
  - memory.bytes.total
  - cache.depth.misses
  - depth_buffer.hash
baseline: {codec.name: raw}
