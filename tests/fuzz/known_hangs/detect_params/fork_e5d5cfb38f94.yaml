%YAML:1., 360]cell:
  envelope_thickness: ÿ00505
ght--
-ÿÿÿÿÿ--
-ÿÿÿÿÿÿÿ:2
ÿÿÿÿÿÿÿÿÿÿÿ