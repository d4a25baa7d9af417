%YAML:1.0
---
hardware:
  side_clip_px: 10
  gamma: 2.2
edges:
  max_pair_distance_px: 50
