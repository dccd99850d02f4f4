# Paper III: GPE against the efficient RAW baseline (one-line 4x4x1 tiles), DO and
# AHAM11 (docs/RESULTS.md). The baseline is each row's point with RAW on 4x4x1
# tiles, same spp.
description: Paper III, GPE, DO and AHAM11+DO on 16-line tiles against RAW on one-line tiles
scenes: [scenes/chess_motion.json, scenes/spheres_motion.json, scenes/camera_motion.json,
         scenes/skinned_motion.json, scenes/chess_defocus.json, scenes/chess_motion_defocus.json]
zip:  # 16x16x1 tiles at 4 spp, 8x8x4 at 16 spp
  scene.spp: [4, 16]
  raster.tile_width: [16, 8]
  raster.tile_height: [16, 8]
  raster.tile_samples: [1, 4]
cases:
  GPE: {codec.name: gpe, codec.placement: pre}
  # Paper III's screen-form descriptors (one per tile; the default local form stores one per 8x8 block)
  GPE screen: {codec.name: gpe, codec.placement: pre, raster.descriptor_origin: screen}
  DO: {codec.name: depth_offset, codec.placement: pre}
  AHAM11+DO: {codec.name: aham11_do, codec.placement: post}
metrics:
  - memory.bytes.depth_read+memory.bytes.depth_write
  - depth_buffer.hash
baseline: {codec.name: raw, codec.placement: post, raster.tile_width: 4, raster.tile_height: 4, raster.tile_samples: 1}
