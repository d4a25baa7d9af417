%YAML:1.0
---
# A r it, with a separate depth stream (unaligned depth; vŸ˜ues ws: 3
   cols: 3
   dt: d
   data: ML:1.0
-ep--t
# 