%YAML:1.0matrix
   ro   cols: 5
 ncv-matrix
   rows: 1
   cols: 5
   dt: d
   data: [ -0.0539, 0.0600, -1.5e-5, 6.3e-4, -0.0189 ]
depth_scale: 0.001
world_T_camera: !!opencv-matrix
 d   data   rows: 4
   collour).
image_width: 1280
image_height: 720
cav-matr [ 647.0elatrix
   rows: 4   dt:mera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 641.38, 0., 635.13, 0., 640.52, 356.31, 0., 0., 1. ]
distortion_model: inverse_brown_conrady
distortion_coefficients: !!opencv-matrix
   rows: 1
   cols: 5
   dt: d
   data: [ -0.0539, 0.0600, -1.5e-5, 6.3e-4, -0.0189 ]
depth_scale: 0.001
world_T_camera: !!opencv-matrix
 d   data   rows: 4
   cols: 4
 : [ 1.,  dt 5