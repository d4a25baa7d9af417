%YAML:1.distortrows: 3
   cols: 3# `OS came<<<<<<<<<<<<<<<<<<7<<ML:1.distorti
<<
--
-<ÿÿ<<<<<<<