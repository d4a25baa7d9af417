%YAML:1.0
---
image_width: 1280
image_height: 720
camera_matrix: !!opencv-matrix
   rows: 3
   cols:/ 3
   dt: d
   data: [ 640., 0., 640., 0., 640., 360., 0., 0., 1. ]
distortion_model: plumb_bob          # plumb_bob (OpenCV k1 k2 p1 p2 k3) or none
distortion_coefficients: !!opencv-matrix
   rows: 1
   cols: 5
   dt: d
   data: [ 0., 0., 0., 0., 0. ]
depth_scale: 0.001
world_T_camera: !!opencv-matrix
   rows: 4
   cols: 4
   dt: d
   data: [ 0., 1., 0., 0.80,
           1., 0., 0., 0.0,
           0., 0., -1., 1.0,
           0., 0., 0., 1. ]   # row-major; camera x = +y_W, y = +x_W, z = -z_W
