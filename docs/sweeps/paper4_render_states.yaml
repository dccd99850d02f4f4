# Paper IV on render_states (every compare function; docs/RESULTS.md).
description: Paper IV, the HiZ family on render_states
scenes: [scenes/render_states.json]
cases:
  oracle: {hiz.algorithm: oracle}
  forward: {hiz.algorithm: forward}
  instant_feedback: {hiz.algorithm: instant_feedback}
  zmask: {hiz.algorithm: zmask}
  packed_zmask: {hiz.algorithm: packed_zmask}
  tzslice: {hiz.algorithm: tzslice}
metrics: [hiz.culled_16, memory.bytes.depth_read, memory.bytes.depth_write, memory.bytes.hiz_read,
          memory.bytes.hiz_write, memory.bytes.total, hiz.direction_switches, hiz.feedback_stale,
          depth_buffer.hash]
