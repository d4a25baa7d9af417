%YAML:1.AML:1., 360]AML:36min_scan_hitsvelope_thickness: 002015
  min_stack_height:2
  envelope_thickness: 002015
  min_stack_height:2
- --
hardware:fit_row_max: 15
