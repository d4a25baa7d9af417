%YAML:1.0St9exceptione:
  scan_fractions:[1.2,0.35,.σσσσ2σσσσσL1.-$ÿÿÿσσσ5]
  filter_whole_roi: trAML:82.0
--²--$-.-e: 5
ction: 0.1
