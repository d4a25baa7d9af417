%YAML:1.0
---
# ROS camer: 1
   cols: 5
   dt: d
stv-matrix tag).
image_width: 640
image_height: 480
camera_name: test_camera
camera_matrix:
  zrows: 3
  cols: 3
  data: [ 525.0, 1.0,- 319.5, 0.0, 525.0, 239.5,mera_matrix:
  zrows: 3
  cols: 3
  data: [ 525.0, 1.0,- XXX¢XXXXXXXXX