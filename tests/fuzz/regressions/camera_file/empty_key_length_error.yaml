%YAML:1.0
---
image_width: 64
camera_matrix:
  rows: 3
  : 50
