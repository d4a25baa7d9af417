%YAML:1.0
---
hardware:
  scan_fractions: [0.2, 0.35, 0.5]
  filter_whole_roi: true
  gaussian_ksize: 5
  threshold_fraction: 0.1
