# ROS camera_info of artic's synthetic head camera (640×480, vertical field of view 50°,
# an ideal pinhole: the MuJoCo renderer draws no lens distortion). A real camera's file
# comes from its calibration (ROS camera_calibration, or OpenCV calibrateCamera: both read).
image_width: 640
image_height: 480
camera_name: sim_head
camera_matrix:
  rows: 3
  cols: 3
  data: [514.681661, 0.0, 319.5, 0.0, 514.681661, 239.5, 0.0, 0.0, 1.0]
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
  data: [514.681661, 0.0, 319.5, 0.0, 0.0, 514.681661, 239.5, 0.0, 0.0, 0.0, 1.0, 0.0]
