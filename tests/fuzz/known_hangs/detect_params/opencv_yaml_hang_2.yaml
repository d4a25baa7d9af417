%YAML:1.0 envelope_thickness: 0.000775
  notch:ÿÿÿ
----
d_offset: 0.015

---
roi: [0, 0, 640, 360]
c,ll:
  envelope_thiccness: 0.000775
  not:$:ch_o$ffse