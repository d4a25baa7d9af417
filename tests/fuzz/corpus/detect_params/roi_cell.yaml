%YAML:1.0
---
roi: [0, 0, 640, 360]
cell:
  envelope_thickness: 0.000775
  notch_offset: 0.015
  min_stack_height: 0.05
  max_notches: 32
