# ROS camera_info of artic's synthetic head camera (1280×720, vertical field of view 50°,
# an ideal pinhole: the MuJoCo renderer draws no lens distortion). A real camera's file
# comes from its calibration (ROS camera_calibration, or OpenCV calibrateCamera: both read).
image_width: 1280
image_height: 720
camera_name: sim_head
camera_matrix:
  rows: 3
  cols: 3
  data: [772.022491, 0.0, 639.5, 0.0, 772.022491, 359.5, 0.0, 0.0, 1.0]
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data: [0.0, 0.0, 0.0, 0.0, 0.0]
rectification_matrix:
  rows: 3
  cols: 3
  data: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
projection_matrix:
  rows: 3
  cols: 4
  data: [772.022491, 0.0, 639.5, 0.0, 0.0, 772.022491, 359.5, 0.0, 0.0, 0.0, 1.0, 0.0]
