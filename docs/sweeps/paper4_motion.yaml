# Paper IV on the motion-blur scenes (Fig. 10 style; docs/RESULTS.md): culled
# tiles counted in 4x4x1 = 16-sample tiles.
description: Paper IV, the HiZ family on chess_motion and spheres_motion
scenes: [scenes/chess_motion.json, scenes/spheres_motion.json]
cases:
  oracle: {hiz.algorithm: oracle}
  forward: {hiz.algorithm: forward}
  tzslice: {hiz.algorithm: tzslice}
  zmask 64 samples: {hiz.algorithm: zmask, hiz.zmask_samples: 64}
  zmask: {hiz.algorithm: zmask}
  packed_zmask: {hiz.algorithm: packed_zmask}
metrics: [hiz.culled_16, memory.bytes.depth_read, memory.bytes.depth_write, memory.bytes.hiz_read,
          memory.bytes.hiz_write, memory.bytes.total, depth_buffer.hash]
