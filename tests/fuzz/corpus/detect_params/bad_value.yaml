%YAML:1.0
---
hardware:
  gaussian_ksize: 4
