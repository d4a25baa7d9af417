%YAML:1.0
---
# A real RealSense D455 colour calibration (1280x720), inverse Brown-Conrady as the
# device reports it, with a separate depth stream (unaligned depth; values of the same
# class of device: depth 1280x720 with its own optics, ~59 mm baseline to colour).
image_width: 1280
image_height: 720
camera_matrix: !!opencv-matrix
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
   rows: 4
   cols: 4
   dt: d
   data: [ 0., 1., 0., 0.80,
           1., 0., 0., 0.0,
           0., 0., -1., 1.0,
           0., 0., 0., 1. ]
depth_image_width: 1280
depth_image_height: 720
depth_camera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 643.0, 0., 640.5, 0., 643.0, 358.2, 0., 0., 1. ]
depth_distortion_model: none
depth_distortion_coefficients: !!opencv-matrix
   rows: 1
   cols: 5
   dt: d
   data: [ 0., 0., 0., 0., 0. ]
color_T_depth: !!opencv-matrix
   rows: 4
   cols: 4
   dt: d
   data: [ 1., 0., 0., -0.059,
           0., 1., 0., 0.0001,
           0., 0., 1., 0.0002,
           0., 0., 0., 1. ]
