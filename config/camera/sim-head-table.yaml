# Camera → table for artic-camera: the pose of the camera's optical frame
# (OpenCV: x right, y down, z along the view) in the table frame (x forward,
# y left, z up, table top z = 0). Written by `artic-camera calibrate-table`.
frame: table_from_camera
reference: 'the synthetic head camera: at (0.30, 0, 1.25) m looking at (0.62, 0, 0)'
translation: [0.300000, 0.000000, 1.250000]   # metres
rotation: [-0.70156244, 0.70156244, -0.08837503, 0.08837503]   # quaternion x, y, z, w
