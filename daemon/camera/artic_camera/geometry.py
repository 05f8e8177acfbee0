"""Rigid transforms of the camera node (numpy): a pose is a 4×4 homogeneous
matrix `T_a_b` that maps points of frame b into frame a, so
`T_table_link = T_table_camera @ T_camera_tag @ inv(T_link_tag)`.

Frames: the table frame of docs/ipc.md (x forward, y left, z up, table top at
z = 0); the camera's optical frame of OpenCV (x right, y down, z along the
view); a tag's frame of OpenCV's square-marker PnP (origin at the marker's
centre, x to its right, y up the printed marker, z out of its face); a link's
frame of docs/ipc.md (origin at the link's centre, x from its first joint to
its second, z up).
"""

import math

import numpy as np


def pose(rotation, translation):
    """T from a 3×3 rotation and a translation."""
    t = np.eye(4)
    t[:3, :3] = rotation
    t[:3, 3] = translation
    return t


def inverse(t):
    r = t[:3, :3]
    return pose(r.T, -r.T @ t[:3, 3])


def rot_z(deg):
    a = math.radians(deg)
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rot_x(deg):
    a = math.radians(deg)
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_y(deg):
    a = math.radians(deg)
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def with_yaw(r, yaw):
    """The rotation with `r`'s tilt and the yaw `yaw` (degrees): r = Rz(ψ)·Ry(pitch)·Rx(roll)
    becomes Rz(yaw)·Ry(pitch)·Rx(roll). Its x axis then points at `yaw` seen from above
    (`yaw_deg` gives `yaw` back) and its z axis keeps r's angle to the table's +z
    (`tilt_deg` is unchanged): the yaw of one estimate and the tilt of another."""
    pitch = math.degrees(math.asin(max(-1.0, min(1.0, -float(r[2, 0])))))
    roll = math.degrees(math.atan2(float(r[2, 1]), float(r[2, 2])))
    return rot_z(yaw) @ rot_y(pitch) @ rot_x(roll)


def quaternion_to_matrix(q):
    """Unit quaternion x, y, z, w (Hamilton) → 3×3 rotation."""
    x, y, z, w = np.asarray(q, dtype=float) / np.linalg.norm(q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def matrix_to_quaternion(r):
    """3×3 rotation → unit quaternion x, y, z, w with w ≥ 0 (Shepperd's method:
    the largest of the four squared components first, so no division by a small number)."""
    m = np.asarray(r, dtype=float)
    tr = m[0, 0] + m[1, 1] + m[2, 2]
    squares = [tr, m[0, 0], m[1, 1], m[2, 2]]
    k = int(np.argmax(squares))
    if k == 0:
        w = math.sqrt(max(0.0, 1 + tr)) / 2
        x, y, z = (m[2, 1] - m[1, 2]) / (4 * w), (m[0, 2] - m[2, 0]) / (4 * w), (m[1, 0] - m[0, 1]) / (4 * w)
    elif k == 1:
        x = math.sqrt(max(0.0, 1 + m[0, 0] - m[1, 1] - m[2, 2])) / 2
        w, y, z = (m[2, 1] - m[1, 2]) / (4 * x), (m[0, 1] + m[1, 0]) / (4 * x), (m[0, 2] + m[2, 0]) / (4 * x)
    elif k == 2:
        y = math.sqrt(max(0.0, 1 - m[0, 0] + m[1, 1] - m[2, 2])) / 2
        w, x, z = (m[0, 2] - m[2, 0]) / (4 * y), (m[0, 1] + m[1, 0]) / (4 * y), (m[1, 2] + m[2, 1]) / (4 * y)
    else:
        z = math.sqrt(max(0.0, 1 - m[0, 0] - m[1, 1] + m[2, 2])) / 2
        w, x, y = (m[1, 0] - m[0, 1]) / (4 * z), (m[0, 2] + m[2, 0]) / (4 * z), (m[1, 2] + m[2, 1]) / (4 * z)
    q = np.array([x, y, z, w])
    q /= np.linalg.norm(q)
    return q if q[3] >= 0 else -q


def yaw_deg(r):
    """Yaw of a rotation's x axis in the table plane, degrees in [0, 360): counter-clockwise from +x."""
    return math.degrees(math.atan2(r[1, 0], r[0, 0])) % 360.0


def tilt_deg(r):
    """Angle between a rotation's z axis and the table's +z, degrees."""
    return math.degrees(math.acos(max(-1.0, min(1.0, r[2, 2]))))


def angle_diff_deg(a, b):
    """a − b the short way, in (−180, 180]."""
    d = (a - b) % 360.0
    return d - 360.0 if d > 180.0 else d
