%YAML:1.ÿ
  -a
--a
-fareÔ:
  -a
-firnmin_scan_hL: 00
