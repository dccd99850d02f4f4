# Paper IV on large_terrain (docs/RESULTS.md, scripts/results.py): every HiZ
# algorithm, feedback delay in tiles and in time, and the delay the timed
# pipeline itself makes (no added delay; memory latency, depth cache, tiles in
# flight, a deep HiZ-to-depth FIFO, feedback on eviction).
description: Paper IV, the HiZ family on large_terrain
scenes: [scenes/large_terrain.json]
cases:
  oracle: {hiz.algorithm: oracle}
  forward: {hiz.algorithm: forward}
  instant_feedback: {hiz.algorithm: instant_feedback}
  zmask: {hiz.algorithm: zmask}
  zmask 3 layers: {hiz.algorithm: zmask, hiz.zmask_layers: 3}
  zmask 4 layers: {hiz.algorithm: zmask, hiz.zmask_layers: 4}
  zmask 128 samples: {hiz.algorithm: zmask, hiz.zmask_samples: 128}
  packed_zmask: {hiz.algorithm: packed_zmask}
  tzslice: {hiz.algorithm: tzslice}
  feedback 0 tiles: {hiz.algorithm: feedback, hiz.feedback_latency_ns: 0, hiz.feedback_delay_tiles: 0}
  feedback 10 tiles: {hiz.algorithm: feedback, hiz.feedback_latency_ns: 0, hiz.feedback_delay_tiles: 10}
  feedback 100 tiles: {hiz.algorithm: feedback, hiz.feedback_latency_ns: 0, hiz.feedback_delay_tiles: 100}
  feedback 1000 tiles: {hiz.algorithm: feedback, hiz.feedback_latency_ns: 0, hiz.feedback_delay_tiles: 1000}
  feedback 10000 tiles: {hiz.algorithm: feedback, hiz.feedback_latency_ns: 0, hiz.feedback_delay_tiles: 10000}
  feedback 100000 tiles: {hiz.algorithm: feedback, hiz.feedback_latency_ns: 0, hiz.feedback_delay_tiles: 100000}
  feedback 1000 ns: {hiz.algorithm: feedback, hiz.feedback_latency_ns: 1000}
  feedback 10000 ns: {hiz.algorithm: feedback, hiz.feedback_latency_ns: 10000}
  feedback 100000 ns: {hiz.algorithm: feedback, hiz.feedback_latency_ns: 100000}
  feedback 1000000 ns: {hiz.algorithm: feedback, hiz.feedback_latency_ns: 1000000}
  pipeline memory.latency_ns=50: {hiz.algorithm: feedback, hiz.feedback_latency_ns: 0, memory.latency_ns: 50}
  pipeline memory.latency_ns=400: {hiz.algorithm: feedback, hiz.feedback_latency_ns: 0, memory.latency_ns: 400}
  pipeline memory.latency_ns=2000: {hiz.algorithm: feedback, hiz.feedback_latency_ns: 0, memory.latency_ns: 2000}
  pipeline memory.latency_ns=8000: {hiz.algorithm: feedback, hiz.feedback_latency_ns: 0, memory.latency_ns: 8000}
  pipeline cache.depth.size_kb=2: {hiz.algorithm: feedback, hiz.feedback_latency_ns: 0, cache.depth.size_kb: 2}
  pipeline cache.depth.size_kb=8: {hiz.algorithm: feedback, hiz.feedback_latency_ns: 0, cache.depth.size_kb: 8}
  pipeline cache.depth.size_kb=128: {hiz.algorithm: feedback, hiz.feedback_latency_ns: 0, cache.depth.size_kb: 128}
  oracle cache.depth.size_kb=2: {hiz.algorithm: oracle, cache.depth.size_kb: 2}
  oracle cache.depth.size_kb=8: {hiz.algorithm: oracle, cache.depth.size_kb: 8}
  oracle cache.depth.size_kb=128: {hiz.algorithm: oracle, cache.depth.size_kb: 128}
  forward cache.depth.size_kb=2: {hiz.algorithm: forward, cache.depth.size_kb: 2}
  forward cache.depth.size_kb=8: {hiz.algorithm: forward, cache.depth.size_kb: 8}
  forward cache.depth.size_kb=128: {hiz.algorithm: forward, cache.depth.size_kb: 128}
  pipeline ztest.tiles_in_flight=1: {hiz.algorithm: feedback, hiz.feedback_latency_ns: 0, ztest.tiles_in_flight: 1}
  pipeline ztest.tiles_in_flight=32: {hiz.algorithm: feedback, hiz.feedback_latency_ns: 0, ztest.tiles_in_flight: 32}
  pipeline memory.latency_ns=2000, ztest.fifo_depth=64:
    {hiz.algorithm: feedback, hiz.feedback_latency_ns: 0, memory.latency_ns: 2000, ztest.fifo_depth: 64}
  pipeline memory.latency_ns=2000, ztest.fifo_depth=512:
    {hiz.algorithm: feedback, hiz.feedback_latency_ns: 0, memory.latency_ns: 2000, ztest.fifo_depth: 512}
  pipeline memory.latency_ns=2000, ztest.fifo_depth=4096:
    {hiz.algorithm: feedback, hiz.feedback_latency_ns: 0, memory.latency_ns: 2000, ztest.fifo_depth: 4096}
  trigger update, cache.depth.size_kb=32:
    {hiz.algorithm: feedback, hiz.feedback_latency_ns: 0, hiz.feedback_trigger: update, cache.depth.size_kb: 32}
  trigger eviction, cache.depth.size_kb=32:
    {hiz.algorithm: feedback, hiz.feedback_latency_ns: 0, hiz.feedback_trigger: eviction, cache.depth.size_kb: 32}
  trigger update, cache.depth.size_kb=2:
    {hiz.algorithm: feedback, hiz.feedback_latency_ns: 0, hiz.feedback_trigger: update, cache.depth.size_kb: 2}
  trigger eviction, cache.depth.size_kb=2:
    {hiz.algorithm: feedback, hiz.feedback_latency_ns: 0, hiz.feedback_trigger: eviction, cache.depth.size_kb: 2}
metrics:
  - hiz.culled_16
  - memory.bytes.depth_read
  - memory.bytes.depth_write
  - memory.bytes.hiz_read
  - memory.bytes.hiz_write
  - memory.bytes.total
  - hiz.feedback_observed.delay_tiles_mean
  - hiz.feedback_observed.delay_tiles_p99
  - hiz.feedback_observed.delay_ns_mean
  - hiz.feedback_messages
  - hiz.packed_line_decodes
  - hiz.packed_writes_mask_forced
  - hiz.packed_blocks_forced
  - cache.hiz.hits
  - cache.hiz.misses
  - config.cache.hiz.size_kb
  - depth_buffer.hash
