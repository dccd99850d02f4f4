# Paper IV: feedback delay from late-Z shading cost on foliage (docs/RESULTS.md).
description: Paper IV, feedback with late-Z leaves on foliage
scenes: [scenes/foliage.json]
cases:
  oracle: {hiz.algorithm: oracle}
  forward: {hiz.algorithm: forward}
  feedback shader.samples_per_cycle=32: {hiz.algorithm: feedback, hiz.feedback_latency_ns: 0, shader.samples_per_cycle: 32}
  feedback shader.samples_per_cycle=4: {hiz.algorithm: feedback, hiz.feedback_latency_ns: 0, shader.samples_per_cycle: 4}
  feedback shader.samples_per_cycle=1: {hiz.algorithm: feedback, hiz.feedback_latency_ns: 0, shader.samples_per_cycle: 1}
metrics: [hiz.culled_16, memory.bytes.depth_read, memory.bytes.depth_write, memory.bytes.hiz_read,
          memory.bytes.hiz_write, memory.bytes.total, hiz.feedback_observed.delay_tiles_mean,
          hiz.feedback_observed.delay_tiles_p99, hiz.feedback_observed.delay_ns_mean, depth_buffer.hash]
