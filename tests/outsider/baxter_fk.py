#!/usr/bin/env python3
"""Outsider's forward-kinematics oracle for the Baxter robot.

Written from the URDF text (example-robot-data 6.0.0,
robots/baxter_description/urdf/baxter.urdf) and the URDF specification
alone: no Rust source of this project was read, and nothing under
solver/kinematics.  Plain Python 3, standard library only (no numpy).

Conventions (URDF spec):
  * every <joint> that is a direct child of <robot> links <parent link> to
    <child link>; <origin xyz rpy> (missing = identity, missing attribute =
    zeros) places the joint frame in the parent link frame, with
    R = Rz(yaw) . Ry(pitch) . Rx(roll) (fixed axes x, then y, then z);
  * <axis xyz> (default 1 0 0, normalised here) is expressed in the joint
    frame;  T_parent_child = T_origin . Rot(axis, q) for revolute and
    continuous joints, T_origin . Trans(axis * q) for prismatic ones,
    T_origin for fixed ones;
  * a joint with <mimic joint=J multiplier=m offset=o> takes m * q_J + o
    (so with every prismatic joint at 0, the mimicking fingers stay at 0);
  * poses are given in the frame of the root link (the link that is no
    joint's child: "base" for Baxter).

Call:
  python3 tests/outsider/baxter_fk.py --urdf PATH
      reads one JSON object per line on stdin:
        {"joints": {"left_s0": 0.1, ...}, "links": ["left_gripper", ...]}
      joints not given are 0 ("joints" may be omitted; "links" omitted =
      every link); an unknown joint or link name, a fixed joint given a
      non-zero value, a mimic joint given a value, or a malformed line is an
      error: message on stderr, exit 2.  Writes one JSON line per input line
      (flushed):
        {"links": {"left_gripper": {"position": [x, y, z],
                   "rotation": [[r00, r01, r02], [r10, r11, r12],
                                [r20, r21, r22]]}, ...}}
      position in metres in the root frame; rotation row-major, its columns
      are the link frame's axes in root coordinates.  Blank lines are skipped.
  python3 tests/outsider/baxter_fk.py --urdf PATH --limits
      prints {"left_s0": {"lower":..., "upper":..., "velocity":...,
      "effort":...}, ...} for every revolute joint (a missing attribute is
      null) and exits 0.
  python3 tests/outsider/baxter_fk.py --urdf PATH --self-test [--seed N]
      checks the oracle against facts read off the URDF (see self_test());
      exit 1 on failure.
"""

import argparse
import json
import math
import random
import sys
import xml.etree.ElementTree as ET

# ---------------------------------------------------------------------------
# 3x3 / rigid-transform arithmetic (lists of lists, row-major)
# ---------------------------------------------------------------------------


def mat_mul(a, b):
    return [[sum(a[i][k] * b[k][j] for k in range(3)) for j in range(3)]
            for i in range(3)]


def mat_vec(a, v):
    return [sum(a[i][k] * v[k] for k in range(3)) for i in range(3)]


def transpose(a):
    return [[a[j][i] for j in range(3)] for i in range(3)]


def identity():
    return [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]


def det3(a):
    return (a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1])
            - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
            + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0]))


def rot_x(t):
    c, s = math.cos(t), math.sin(t)
    return [[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]]


def rot_y(t):
    c, s = math.cos(t), math.sin(t)
    return [[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]]


def rot_z(t):
    c, s = math.cos(t), math.sin(t)
    return [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]


def rpy_matrix(roll, pitch, yaw):
    """URDF rpy: R = Rz(yaw) . Ry(pitch) . Rx(roll)."""
    return mat_mul(rot_z(yaw), mat_mul(rot_y(pitch), rot_x(roll)))


def axis_angle(axis, q):
    """Rodrigues: rotation by q about the unit vector axis."""
    x, y, z = axis
    c, s = math.cos(q), math.sin(q)
    C = 1.0 - c
    return [[c + x * x * C, x * y * C - z * s, x * z * C + y * s],
            [y * x * C + z * s, c + y * y * C, y * z * C - x * s],
            [z * x * C - y * s, z * y * C + x * s, c + z * z * C]]


def compose(t1, t2):
    """(R1, p1) . (R2, p2) = (R1 R2, R1 p2 + p1)."""
    r1, p1 = t1
    r2, p2 = t2
    rp = mat_vec(r1, p2)
    return (mat_mul(r1, r2), [rp[i] + p1[i] for i in range(3)])


def norm(v):
    return math.sqrt(sum(c * c for c in v))


# ---------------------------------------------------------------------------
# URDF model
# ---------------------------------------------------------------------------


class UrdfError(Exception):
    pass


def _floats(text, n, what):
    parts = text.split()
    if len(parts) != n:
        raise UrdfError("%s: expected %d numbers, got %r" % (what, n, text))
    try:
        return [float(p) for p in parts]
    except ValueError:
        raise UrdfError("%s: not numbers: %r" % (what, text))


class Joint:
    def __init__(self, el):
        self.name = el.get("name")
        self.type = el.get("type")
        if not self.name or not self.type:
            raise UrdfError("joint without name or type")
        if self.type not in ("revolute", "continuous", "prismatic", "fixed"):
            raise UrdfError("joint %s: unsupported type %s" % (self.name, self.type))
        p, c = el.find("parent"), el.find("child")
        if p is None or c is None or not p.get("link") or not c.get("link"):
            raise UrdfError("joint %s: missing parent or child" % self.name)
        self.parent = p.get("link")
        self.child = c.get("link")
        o = el.find("origin")
        xyz = [0.0, 0.0, 0.0]
        rpy = [0.0, 0.0, 0.0]
        if o is not None:
            if o.get("xyz") is not None:
                xyz = _floats(o.get("xyz"), 3, "joint %s origin xyz" % self.name)
            if o.get("rpy") is not None:
                rpy = _floats(o.get("rpy"), 3, "joint %s origin rpy" % self.name)
        self.xyz = xyz
        self.rpy = rpy
        self.origin = (rpy_matrix(*rpy), list(xyz))
        a = el.find("axis")
        axis = [1.0, 0.0, 0.0]
        if a is not None and a.get("xyz") is not None:
            axis = _floats(a.get("xyz"), 3, "joint %s axis" % self.name)
        n = norm(axis)
        if self.type != "fixed":
            if n == 0.0:
                raise UrdfError("joint %s: zero axis" % self.name)
            axis = [c / n for c in axis]
        self.axis = axis
        lim = el.find("limit")
        self.limit = None
        if lim is not None:
            self.limit = {}
            for k in ("lower", "upper", "velocity", "effort"):
                v = lim.get(k)
                self.limit[k] = float(v) if v is not None else None
        m = el.find("mimic")
        self.mimic = None
        if m is not None:
            self.mimic = (m.get("joint"), float(m.get("multiplier", "1")),
                          float(m.get("offset", "0")))

    def transform(self, q):
        if self.type in ("revolute", "continuous"):
            return compose(self.origin, (axis_angle(self.axis, q), [0.0, 0.0, 0.0]))
        if self.type == "prismatic":
            return compose(self.origin, (identity(), [c * q for c in self.axis]))
        return self.origin


class Robot:
    def __init__(self, path):
        try:
            root = ET.parse(path).getroot()
        except (ET.ParseError, OSError) as e:
            raise UrdfError("cannot read URDF %s: %s" % (path, e))
        if root.tag != "robot":
            raise UrdfError("root element is <%s>, not <robot>" % root.tag)
        # Only direct children: <transmission> also holds <joint> elements.
        self.links = [l.get("name") for l in root.findall("link")]
        if len(set(self.links)) != len(self.links):
            raise UrdfError("duplicate link names")
        self.joints = {}
        self.joint_order = []
        self.child_joint = {}  # child link -> joint
        for el in root.findall("joint"):
            j = Joint(el)
            if j.name in self.joints:
                raise UrdfError("duplicate joint %s" % j.name)
            for l in (j.parent, j.child):
                if l not in self.links:
                    raise UrdfError("joint %s names unknown link %s" % (j.name, l))
            if j.child in self.child_joint:
                raise UrdfError("link %s has two parent joints" % j.child)
            self.joints[j.name] = j
            self.joint_order.append(j.name)
            self.child_joint[j.child] = j
        roots = [l for l in self.links if l not in self.child_joint]
        if len(roots) != 1:
            raise UrdfError("expected one root link, found %r" % roots)
        self.root = roots[0]
        for j in self.joints.values():
            if j.mimic is not None and j.mimic[0] not in self.joints:
                raise UrdfError("joint %s mimics unknown joint %s" % (j.name, j.mimic[0]))
        # chain root -> link, as a list of joints; also detects cycles
        self.chain = {}
        for l in self.links:
            ch = []
            cur = l
            seen = set()
            while cur != self.root:
                if cur in seen:
                    raise UrdfError("cycle through link %s" % cur)
                seen.add(cur)
                j = self.child_joint[cur]
                ch.append(j)
                cur = j.parent
            ch.reverse()
            self.chain[l] = ch

    def movable(self):
        return [n for n in self.joint_order if self.joints[n].type != "fixed"]

    def revolute(self):
        return [n for n in self.joint_order if self.joints[n].type == "revolute"]

    def joint_values(self, given):
        """Full map joint name -> value; raises ValueError on a bad request."""
        q = {}
        for name, v in given.items():
            if name not in self.joints:
                raise ValueError("unknown joint %r" % name)
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                raise ValueError("joint %r: value %r is not a number" % (name, v))
            v = float(v)
            if not math.isfinite(v):
                raise ValueError("joint %r: value %r is not finite" % (name, v))
            j = self.joints[name]
            if j.type == "fixed" and v != 0.0:
                raise ValueError("joint %r is fixed; only 0 is allowed" % name)
            if j.mimic is not None:
                raise ValueError("joint %r mimics %r; give the latter" % (name, j.mimic[0]))
            q[name] = v
        out = {}
        for name in self.joint_order:
            j = self.joints[name]
            if j.type == "fixed":
                out[name] = 0.0
            elif j.mimic is not None:
                src, mul, off = j.mimic
                out[name] = mul * q.get(src, 0.0) + off
            else:
                out[name] = q.get(name, 0.0)
        return out

    def fk(self, given, links):
        """Poses (R, p) of the named links in the root frame."""
        q = self.joint_values(given)
        for l in links:
            if l not in self.chain:
                raise ValueError("unknown link %r" % l)
        cache = {self.root: (identity(), [0.0, 0.0, 0.0])}

        def pose(l):
            if l in cache:
                return cache[l]
            j = self.child_joint[l]
            t = compose(pose(j.parent), j.transform(q[j.name]))
            cache[l] = t
            return t

        return {l: pose(l) for l in links}


# ---------------------------------------------------------------------------
# Modes
# ---------------------------------------------------------------------------


def fail_request(msg):
    sys.stderr.write("baxter_fk: %s\n" % msg)
    sys.stderr.flush()
    sys.exit(2)


def serve(robot):
    for lineno, line in enumerate(sys.stdin, 1):
        if not line.strip():
            continue
        try:
            req = json.loads(line)
        except ValueError as e:
            fail_request("line %d: bad JSON: %s" % (lineno, e))
        if not isinstance(req, dict):
            fail_request("line %d: expected a JSON object" % lineno)
        unknown = set(req) - {"joints", "links"}
        if unknown:
            fail_request("line %d: unknown keys %s" % (lineno, sorted(unknown)))
        joints = req.get("joints", {})
        links = req.get("links", robot.links)
        if not isinstance(joints, dict):
            fail_request("line %d: \"joints\" must be an object" % lineno)
        if not isinstance(links, list) or not all(isinstance(l, str) for l in links):
            fail_request("line %d: \"links\" must be a list of names" % lineno)
        try:
            poses = robot.fk(joints, links)
        except ValueError as e:
            fail_request("line %d: %s" % (lineno, e))
        out = {"links": {l: {"position": p, "rotation": r}
                         for l, (r, p) in poses.items()}}
        sys.stdout.write(json.dumps(out) + "\n")
        sys.stdout.flush()


def limits(robot):
    out = {}
    for n in robot.revolute():
        lim = robot.joints[n].limit or {}
        out[n] = {k: lim.get(k) for k in ("lower", "upper", "velocity", "effort")}
    sys.stdout.write(json.dumps(out) + "\n")
    sys.stdout.flush()


# ---------------------------------------------------------------------------
# Self-test
# ---------------------------------------------------------------------------


def quat_mul(a, b):
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return (w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
            w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
            w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2)


def quat_rotate(qt, v):
    w, x, y, z = quat_mul(quat_mul(qt, (0.0, v[0], v[1], v[2])),
                          (qt[0], -qt[1], -qt[2], -qt[3]))
    return [x, y, z]


def quat_axis(axis, t):
    s = math.sin(t / 2.0)
    return (math.cos(t / 2.0), axis[0] * s, axis[1] * s, axis[2] * s)


def quat_matrix(qt):
    return transpose([quat_rotate(qt, e) for e in
                      ([1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0])])


def fk_quaternion(robot, link, q):
    """A second, separate derivation (unit quaternions, recursion from the
    leaf), used only to cross-check fk()."""
    qt = (1.0, 0.0, 0.0, 0.0)
    p = [0.0, 0.0, 0.0]
    # walk root -> leaf, accumulating (qt, p)
    for j in robot.chain[link]:
        r, pi, y = j.rpy
        qo = quat_mul(quat_axis([0, 0, 1], y),
                      quat_mul(quat_axis([0, 1, 0], pi), quat_axis([1, 0, 0], r)))
        off = quat_rotate(qt, j.xyz)
        p = [p[i] + off[i] for i in range(3)]
        qt = quat_mul(qt, qo)
        if j.type in ("revolute", "continuous"):
            qt = quat_mul(qt, quat_axis(j.axis, q[j.name]))
        elif j.type == "prismatic":
            d = quat_rotate(qt, [c * q[j.name] for c in j.axis])
            p = [p[i] + d[i] for i in range(3)]
    return quat_matrix(qt), p


def self_test(robot, seed):
    failures = []
    lines = []

    def check(ok, what):
        lines.append("%s  %s" % ("ok  " if ok else "FAIL", what))
        if not ok:
            failures.append(what)

    def fmt(v):
        return "(" + ", ".join("%.9f" % c for c in v) + ")"

    check(robot.root == "base", "root link is %r (expected 'base')" % robot.root)
    rev = robot.revolute()
    arm = ["s0", "s1", "e0", "e1", "w0", "w1", "w2"]
    expect_rev = ["head_pan"] + ["right_" + a for a in arm] + ["left_" + a for a in arm]
    check(sorted(rev) == sorted(expect_rev),
          "revolute joints: %d (%s)" % (len(rev), " ".join(rev)))

    # 1. zero configuration: grippers mirrored in y
    z = robot.fk({}, ["left_gripper", "right_gripper", "left_arm_mount",
                      "right_arm_mount", "torso"])
    (rl, pl), (rr, pr) = z["left_gripper"], z["right_gripper"]
    lines.append("      q=0 left_gripper  %s" % fmt(pl))
    lines.append("      q=0 right_gripper %s" % fmt(pr))
    # Tolerance 1e-9, not 1e-12: the URDF writes pi/2 as 1.57079632679
    # (error ~1e-12 rad), which leaves the q=0 gripper ~1e-11 m off the
    # mount's xz-plane, so the two arms are mirror images only to ~1e-11 m
    # (with exact pi/2 the deviation is 0).
    mirr = max(abs(pl[0] - pr[0]), abs(pl[1] + pr[1]), abs(pl[2] - pr[2]))
    check(mirr < 1e-9, "q=0: right_gripper = left_gripper mirrored y->-y, same x, z "
          "(max dev %.1e; 1e-9 allowed)" % mirr)
    # rotation mirror: R_right = M R_left M with M = diag(1, -1, 1)
    M = [[1.0, 0, 0], [0, -1.0, 0], [0, 0, 1.0]]
    mrm = mat_mul(M, mat_mul(rl, M))
    dev = max(abs(mrm[i][k] - rr[i][k]) for i in range(3) for k in range(3))
    check(dev < 1e-9, "q=0: R_right_gripper = M R_left_gripper M, M = diag(1,-1,1) "
          "(max dev %.1e)" % dev)

    # 2. left arm mount position
    pm = z["left_arm_mount"][1]
    want = [0.024645, 0.219645, 0.118588]
    d = max(abs(pm[i] - want[i]) for i in range(3))
    check(d < 1e-12, "left_arm_mount at %s, expected %s (dev %.1e)" % (fmt(pm), fmt(want), d))
    pm = z["right_arm_mount"][1]
    want = [0.024645, -0.219645, 0.118588]
    d = max(abs(pm[i] - want[i]) for i in range(3))
    check(d < 1e-12, "right_arm_mount at %s, expected %s (dev %.1e)" % (fmt(pm), fmt(want), d))

    # 3./4. random configurations
    rng = random.Random(seed)
    n_cfg = 200
    worst_dist = worst_orth = worst_det = worst_quat = worst_axis = 0.0
    worst_lim = 0.0
    for k in range(n_cfg):
        given = {}
        for n in rev:
            lim = robot.joints[n].limit
            if k % 2 == 0 and lim and lim["lower"] is not None:
                given[n] = rng.uniform(lim["lower"], lim["upper"])
            else:
                given[n] = rng.uniform(-math.pi, math.pi)
        poses = robot.fk(given, robot.links)
        q = robot.joint_values(given)
        for l in robot.links:
            r, p = poses[l]
            rtr = mat_mul(transpose(r), r)
            e = max(abs(rtr[i][j] - (1.0 if i == j else 0.0))
                    for i in range(3) for j in range(3))
            worst_orth = max(worst_orth, e)
            worst_det = max(worst_det, abs(det3(r) - 1.0))
            rq, pq = fk_quaternion(robot, l, q)
            e = max([abs(rq[i][j] - r[i][j]) for i in range(3) for j in range(3)]
                    + [abs(pq[i] - p[i]) for i in range(3)])
            worst_quat = max(worst_quat, e)
        for name in robot.joint_order:
            j = robot.joints[name]
            rp, pp = poses[j.parent]
            rc, pc = poses[j.child]
            d = norm([pc[i] - pp[i] for i in range(3)])
            worst_dist = max(worst_dist, abs(d - norm(j.xyz)))
            # child origin, seen from the parent, is exactly origin xyz
            loc = mat_vec(transpose(rp), [pc[i] - pp[i] for i in range(3)])
            worst_dist = max(worst_dist, max(abs(loc[i] - j.xyz[i]) for i in range(3)))
            if j.type == "revolute":
                # the joint axis (in the child frame) is fixed by its own angle:
                # R_child . axis = R_parent . R_origin . axis
                a1 = mat_vec(rc, j.axis)
                a2 = mat_vec(rp, mat_vec(j.origin[0], j.axis))
                worst_axis = max(worst_axis, max(abs(a1[i] - a2[i]) for i in range(3)))
                # relative rotation angle equals q (mod 2 pi)
                rel = mat_mul(transpose(mat_mul(rp, j.origin[0])), rc)
                ang = math.acos(max(-1.0, min(1.0, (rel[0][0] + rel[1][1] + rel[2][2] - 1) / 2)))
                want = abs(math.remainder(q[name], 2 * math.pi))
                worst_lim = max(worst_lim, abs(ang - want))
    check(worst_dist < 1e-12,
          "%d random configs x %d joints: |child - parent origin| = |origin xyz| (worst %.1e)"
          % (n_cfg, len(robot.joint_order), worst_dist))
    check(worst_orth < 1e-12, "%d configs x %d links: |R^T R - I| (worst %.1e)"
          % (n_cfg, len(robot.links), worst_orth))
    check(worst_det < 1e-12, "%d configs x %d links: |det R - 1| (worst %.1e)"
          % (n_cfg, len(robot.links), worst_det))
    check(worst_quat < 1e-12, "quaternion re-derivation agrees (worst %.1e)" % worst_quat)
    check(worst_axis < 1e-12, "revolute axes invariant under own angle (worst %.1e)" % worst_axis)
    check(worst_lim < 1e-6, "relative rotation angle = |q| mod 2pi (worst %.1e)" % worst_lim)

    print("\n".join(lines))
    if failures:
        print("self-test FAILED: %d check(s)" % len(failures))
        return 1
    print("self-test passed: %d checks" % sum(1 for l in lines if l.startswith("ok")))
    return 0


def main():
    ap = argparse.ArgumentParser(description="Baxter FK oracle (see module docstring)")
    ap.add_argument("--urdf", required=True, help="path of baxter.urdf")
    ap.add_argument("--limits", action="store_true", help="print revolute joint limits and exit")
    ap.add_argument("--self-test", action="store_true", help="run the self-test and exit")
    ap.add_argument("--seed", type=int, default=1, help="seed of the self-test")
    args = ap.parse_args()
    try:
        robot = Robot(args.urdf)
    except UrdfError as e:
        fail_request(str(e))
    if args.limits:
        limits(robot)
        return 0
    if args.self_test:
        return self_test(robot, args.seed)
    serve(robot)
    return 0


if __name__ == "__main__":
    sys.exit(main())
