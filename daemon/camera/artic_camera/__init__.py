"""artic's camera node: camera images in, tag poses out.

Modules: `protocol` (the ctypes mirror of artic.TagPoseFrame.v2 and the
service it is published on: needs only the iceoryx2 package), `geometry`
(rigid transforms), `calib` (intrinsics, camera → table, tag → link),
`detect` (AprilTag 36h11 detection and square-marker PnP), `sources` (V4L2,
video file, image folder, synthetic), `synthetic` (MuJoCo renderer of the
simulated object), `node` (the publishing loop), `cli` (`artic-camera`).
Nothing here is imported by this file, so `artic_camera.protocol` works
without OpenCV.
"""
