%YAML:1.0s-
   rs.ÿÿWWWWWWW%YAML:1.0
--
-# ROS ca-erai“£ge_he--
-<<<<<<<<<<<<<<<<1., 0., 1., 0.5, 0., 0<<<<<<<<<<<<<<<<<<<<<<<<<<<<
--
-# Rõõõõõõõõõõõõõõõõõõõýõidth: 640
image_height: 480
<<<<<<<<<<<
--
-# ROS came<<<<<<<<<<<<<<<<<<<<<<<<<<<<<<<<<<<<<<<<<




€























, "rows": 3, "cols":&3, "dt": "d",
     














, 0., 0., 0., 1., 0.5, 0., 0., 0., 1. 
   rs.ÿÿWWWWWWWWWWWWWWWWWWWWWWWWWWWWWW]WWWWÿûYAM
35.13,L: 