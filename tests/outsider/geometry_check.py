#!/usr/bin/env python3
"""Outsider's checker for `artic plan --object`.

Written only from docs/geometry.md ("Executable: the one definition"), the
README, the model files and the KB examples -- no Rust source was read.  Plain
Python 3 (standard library only).

    python3 tests/outsider/geometry_check.py --instances N --seed S \
        [--artic PATH] [--budget STATES] [--regressions] [--save DIR] [--link-clearance M]

See README.md next to this file.
"""

import argparse
import collections
import json
import math
import os
import random
import subprocess
import sys
import tempfile
import time

try:
    import tomllib
except ImportError:  # pragma: no cover
    tomllib = None

# --------------------------------------------------------------------------
# Tolerances (docs/geometry.md, "Tolerances")
# --------------------------------------------------------------------------
TOUCH = 0.05e-3   # tau: cores are the rectangles shrunk by this on every side
TABLE = 0.1e-3    # a corner may be this far outside the table edge (state rule g2)
NUM = 1e-9        # slack of every other comparison (metres) ...
NUM_DEG = 1e-9    # ... and degrees

REPO = os.path.abspath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))


# --------------------------------------------------------------------------
# Small geometry helpers (degrees everywhere)
# --------------------------------------------------------------------------
def cosd(a):
    r = a % 360.0
    if r == 0.0:
        return 1.0
    if r == 90.0 or r == 270.0:
        return 0.0
    if r == 180.0:
        return -1.0
    return math.cos(math.radians(r))


def sind(a):
    r = a % 360.0
    if r == 0.0 or r == 180.0:
        return 0.0
    if r == 90.0:
        return 1.0
    if r == 270.0:
        return -1.0
    return math.sin(math.radians(r))


def atan2d(y, x):
    return math.degrees(math.atan2(y, x))


def norm180(a):
    """Angle in (-180, 180]."""
    r = a % 360.0
    if r > 180.0:
        r -= 360.0
    return r


def rot(p, c, phi):
    """p rotated by phi degrees about c."""
    cs, sn = cosd(phi), sind(phi)
    dx, dy = p[0] - c[0], p[1] - c[1]
    return (c[0] + cs * dx - sn * dy, c[1] + sn * dx + cs * dy)


def dist(a, b):
    return math.hypot(a[0] - b[0], a[1] - b[1])


def in_arc(a0, delta, beta):
    """Is direction beta on the arc of directions a0 .. a0+delta (signed)?"""
    if delta >= 0:
        return (beta - a0) % 360.0 <= delta
    return (a0 - beta) % 360.0 <= -delta


class Arc:
    """The circle arc of a point q turning about c by 0..delta degrees."""

    __slots__ = ("c", "rho", "a0", "delta")

    def __init__(self, q, c, delta):
        self.c = c
        self.rho = dist(q, c)
        self.a0 = atan2d(q[1] - c[1], q[0] - c[0])
        self.delta = delta

    def point(self, phi):
        a = self.a0 + phi
        return (self.c[0] + self.rho * math.cos(math.radians(a)),
                self.c[1] + self.rho * math.sin(math.radians(a)))

    def ends(self):
        return [self.point(0.0), self.point(self.delta)]

    def dot_range(self, d):
        """(min, max) over the arc of d . point."""
        vals = [d[0] * p[0] + d[1] * p[1] for p in self.ends()]
        dc = d[0] * self.c[0] + d[1] * self.c[1]
        dn = math.hypot(d[0], d[1])
        g = atan2d(d[1], d[0])
        if self.rho > 0:
            if in_arc(self.a0, self.delta, g):
                vals.append(dc + self.rho * dn)
            if in_arc(self.a0, self.delta, g + 180.0):
                vals.append(dc - self.rho * dn)
        return min(vals), max(vals)

    def max_dist(self, b):
        vals = [dist(p, b) for p in self.ends()]
        d = dist(self.c, b)
        if d > 0 and self.rho > 0 and in_arc(self.a0, self.delta,
                                              atan2d(self.c[1] - b[1], self.c[0] - b[0])):
            vals.append(d + self.rho)
        return max(vals)

    def min_dist(self, b):
        vals = [dist(p, b) for p in self.ends()]
        d = dist(self.c, b)
        if d > 0 and self.rho > 0 and in_arc(self.a0, self.delta,
                                              atan2d(b[1] - self.c[1], b[0] - self.c[0])):
            vals.append(abs(d - self.rho))
        return min(vals)


def rect(a, ang, length, w, shrink):
    """Corners (ccw) of the rectangle on the segment a .. a + length*u(ang),
    width w, shrunk by `shrink` on every side."""
    ux, uy = cosd(ang), sind(ang)
    nx, ny = -uy, ux
    h = w / 2.0 - shrink
    s = shrink
    ax, ay = a[0] + s * ux, a[1] + s * uy
    bx, by = a[0] + (length - s) * ux, a[1] + (length - s) * uy
    return [(ax - h * nx, ay - h * ny), (bx - h * nx, by - h * ny),
            (bx + h * nx, by + h * ny), (ax + h * nx, ay + h * ny)]


def overlap_depth(P, angP, Q, angQ):
    """Separating-axis overlap depth of two rectangles (<= 0: disjoint or touching)."""
    depth = float("inf")
    for ang in (angP, angP + 90.0, angQ, angQ + 90.0):
        ax, ay = cosd(ang), sind(ang)
        pa = [x * ax + y * ay for x, y in P]
        qa = [x * ax + y * ay for x, y in Q]
        d = min(max(pa), max(qa)) - max(min(pa), min(qa))
        if d < depth:
            depth = d
            if depth <= NUM:
                return depth
    return depth


def collide(P, angP, Q, angQ):
    """Closed cores intersect (overlap by more than NUM: touching is allowed)."""
    return overlap_depth(P, angP, Q, angQ) > NUM


def _dist_point_poly(p, P):
    """Distance from p to the convex polygon P (0 inside)."""
    inside = True
    best = float("inf")
    k = len(P)
    for i in range(k):
        a, b = P[i], P[(i + 1) % k]
        ex, ey = b[0] - a[0], b[1] - a[1]
        cross = ex * (p[1] - a[1]) - ey * (p[0] - a[0])
        if cross < 0:
            inside = False
        L2 = ex * ex + ey * ey
        t = 0.0 if L2 == 0 else max(0.0, min(1.0, ((p[0] - a[0]) * ex + (p[1] - a[1]) * ey) / L2))
        best = min(best, math.hypot(p[0] - a[0] - t * ex, p[1] - a[1] - t * ey))
    return 0.0 if inside else best


def _norm_phi(phi, delta):
    s = 1.0 if delta >= 0 else -1.0
    psi = (s * phi) % 360.0
    if psi > 360.0 - 1e-9:
        psi = 0.0
    if psi <= abs(delta) + 1e-9:
        return s * min(psi, abs(delta))
    return None


def _contact_events(V, E, c, delta, sign, out):
    """Angles phi in [0, delta] where a vertex of V turning by sign*phi about c
    lies on an edge (segment, slightly extended) of polygon E."""
    k = len(E)
    for v in V:
        rho = dist(v, c)
        if rho < 1e-15:
            continue
        al = atan2d(v[1] - c[1], v[0] - c[0])
        for i in range(k):
            a, b = E[i], E[(i + 1) % k]
            ex, ey = b[0] - a[0], b[1] - a[1]
            L = math.hypot(ex, ey)
            nx, ny = -ey / L, ex / L
            s = (nx * (a[0] - c[0]) + ny * (a[1] - c[1])) / rho
            if s > 1.0 + 1e-12 or s < -1.0 - 1e-12:
                continue
            s = max(-1.0, min(1.0, s))
            g = atan2d(ny, nx)
            ac = math.degrees(math.acos(s))
            for beta in (g + ac, g - ac):
                px = c[0] + rho * math.cos(math.radians(beta))
                py = c[1] + rho * math.sin(math.radians(beta))
                t = ((px - a[0]) * ex + (py - a[1]) * ey) / (L * L)
                if t < -1e-6 or t > 1 + 1e-6:
                    continue
                phi = sign * (beta - al)
                ph = _norm_phi(phi, delta)
                if ph is not None:
                    out.append(ph)


def swept_collide(A, angA, B, angB, c, delta):
    """Exact test: does rectangle B, turning about c by every phi in [0, delta],
    ever overlap the static rectangle A (by more than NUM)?  The closed sets'
    intersection status only changes when a vertex of one touches an edge of
    the other (vertex arcs of B against edges of A, and vertex arcs of A turning
    by -phi against edges of B in B's frame); the status is tested at every such
    event and in every interval between events."""
    # broad phase: annuli about the pivot
    dminA, dmaxA = _dist_point_poly(c, A), max(dist(v, c) for v in A)
    dminB, dmaxB = _dist_point_poly(c, B), max(dist(v, c) for v in B)
    if dmaxA < dminB - 1e-9 or dmaxB < dminA - 1e-9:
        return None
    ev = [0.0, float(delta)]
    _contact_events(B, A, c, delta, 1.0, ev)
    _contact_events(A, B, c, delta, -1.0, ev)
    ev = sorted(set(ev), key=lambda x: abs(x))
    tests = []
    for i, e in enumerate(ev):
        tests.append(e)
        if i + 1 < len(ev):
            tests.append((e + ev[i + 1]) / 2.0)
    for phi in tests:
        Bp = [rot(v, c, phi) for v in B]
        if collide(A, angA, Bp, angB + phi):
            return phi
    return None


# --------------------------------------------------------------------------
# Link clearance (rule 2 with q > NUM): "distance <= q somewhere along the arc"
# --------------------------------------------------------------------------
def _separated(P, Q):
    """Is there a separating axis (edge normal of P or Q) with a positive gap?
    (No early exit on a small overlap: a later axis may still separate.)"""
    for poly in (P, Q):
        k = len(poly)
        for i in range(k):
            a, b = poly[i], poly[(i + 1) % k]
            nx, ny = a[1] - b[1], b[0] - a[0]
            pa = [x * nx + y * ny for x, y in P]
            qa = [x * nx + y * ny for x, y in Q]
            if max(pa) < min(qa) or max(qa) < min(pa):
                return True
    return False


def core_dist(P, Q):
    """Euclidean distance between the convex polygons P and Q (0 when they touch
    or overlap).  For disjoint convex polygons the distance is attained at a
    vertex of one of them, so it is the least vertex-to-polygon distance."""
    if not _separated(P, Q):
        return 0.0
    return min(min(_dist_point_poly(v, Q) for v in P), min(_dist_point_poly(v, P) for v in Q))


def _closer_event(V, E, c, delta, sign, q):
    """The first-found phi in [0, delta] at which a vertex of V, turning by
    sign*phi about c, lies on the boundary of E's q-neighbourhood -- on an edge
    of E moved by q along its normal (either side; the point then lies within q
    of that edge, hence of E) or on the circle of radius q about a vertex of E
    (the point lies q from that vertex).  Every such point is within q of E, so
    any event is a violation of "more than q"; None if there is none."""
    k = len(E)
    for v in V:
        rho = dist(v, c)
        if rho < 1e-15:
            continue        # on the pivot: does not move, its distance is the start's
        al = atan2d(v[1] - c[1], v[0] - c[0])
        for i in range(k):
            a, b = E[i], E[(i + 1) % k]
            ex, ey = b[0] - a[0], b[1] - a[1]
            L = math.hypot(ex, ey)
            nx, ny = -ey / L, ex / L
            g = atan2d(ny, nx)
            s0 = nx * (a[0] - c[0]) + ny * (a[1] - c[1])
            # edge a..b moved by +q and -q along n: n.(p - a) = +-q
            for off in (q, -q):
                s = (s0 + off) / rho
                if s > 1.0 + 1e-12 or s < -1.0 - 1e-12:
                    continue
                s = max(-1.0, min(1.0, s))
                ac = math.degrees(math.acos(s))
                for beta in (g + ac, g - ac):
                    px = c[0] + rho * math.cos(math.radians(beta))
                    py = c[1] + rho * math.sin(math.radians(beta))
                    t = ((px - a[0]) * ex + (py - a[1]) * ey) / (L * L)
                    # the moved edge has the edge's extent; beyond it the circles
                    # about the vertices take over, so no extension is needed
                    if t < -1e-12 or t > 1 + 1e-12:
                        continue
                    ph = _norm_phi(sign * (beta - al), delta)
                    if ph is not None:
                        return ph
            # circle of radius q about vertex a (each vertex once: a = E[i])
            d = dist(a, c)
            if d < 1e-15:
                continue    # concentric: |v(phi) - a| = rho for every phi, no crossing
            ca = (rho * rho + d * d - q * q) / (2.0 * rho * d)
            if ca > 1.0 + 1e-12 or ca < -1.0 - 1e-12:
                continue
            ca = max(-1.0, min(1.0, ca))
            gam = atan2d(a[1] - c[1], a[0] - c[0])
            ac = math.degrees(math.acos(ca))
            for beta in (gam + ac, gam - ac):
                ph = _norm_phi(sign * (beta - al), delta)
                if ph is not None:
                    return ph
    return None


def swept_closer(A, B, c, delta, q):
    """Exact test for rule 2 with a link clearance: does core B, turning about
    c by some phi in [0, delta], come within q (distance <= q) of the static core
    A?  Returns such a phi, or None when B stays more than q from A all the way.

    Why events suffice: f(phi) = dist(A, B(phi)) is continuous.  If f(0) <= q,
    phi = 0 is returned.  Otherwise, if f <= q anywhere, there is a first phi*
    with f(phi*) = q > 0; there A and B(phi*) are disjoint, so the distance is
    attained at a vertex: a vertex of B lies on the boundary of A's
    q-neighbourhood (A's edges moved out by q, and circles of radius q about
    A's vertices), or a vertex of A lies on the boundary of B's one -- in B's
    frame, that vertex turning by -phi.  Conversely each such event point is
    itself within q of the other core (see _closer_event).  So "f <= q
    somewhere" <=> f(0) <= q or an event exists in [0, delta]: no status needs
    testing between events (unlike swept_collide, whose events are only
    candidates).  Unlike swept_collide this is a true distance (SAT without
    the NUM slack, then vertex-polygon distances), as rule 2 now states."""
    # broad phase: annuli about the pivot more than q apart
    dminA, dmaxA = _dist_point_poly(c, A), max(dist(v, c) for v in A)
    dminB, dmaxB = _dist_point_poly(c, B), max(dist(v, c) for v in B)
    if dmaxA + q < dminB - 1e-9 or dmaxB + q < dminA - 1e-9:
        return None
    if core_dist(A, B) <= q:
        return 0.0
    ph = _closer_event(B, A, c, delta, 1.0, q)
    if ph is None:
        ph = _closer_event(A, B, c, delta, -1.0, q)
    return ph


# --------------------------------------------------------------------------
# Models
# --------------------------------------------------------------------------
def load_toml(path):
    with open(path, "rb") as f:
        return tomllib.load(f)


class Model:
    def __init__(self, obj, cell):
        self.name = obj.get("name", "?")
        self.L = [float(x) for x in obj["lengths"]]
        self.w = float(obj["thickness"])
        self.n = len(self.L)
        self.tmin = tuple(float(x) for x in cell["table_min"])
        self.tmax = tuple(float(x) for x in cell["table_max"])
        self.spacing = float(cell["min_gripper_spacing"])
        self.max_fold = float(cell.get("max_fold_deg", 150.0))
        self.object_base = tuple(float(x) for x in cell["object_base"])
        self.clearance = float(cell.get("edge_clearance", 0.0))
        self.link_clearance = float(cell.get("link_clearance", 0.0))   # rule 2 (0: cores only apart)
        self._dcache = {}
        self.arms = {side: (tuple(float(x) for x in cell[side]["base"]), float(cell[side]["reach"]))
                     for side in ("left", "right")}

    # ---- placing --------------------------------------------------------
    def joints(self, base, ang):
        pts = [tuple(base)]
        for i in range(self.n):
            x, y = pts[-1]
            pts.append((x + self.L[i] * cosd(ang[i]), y + self.L[i] * sind(ang[i])))
        return pts

    def rects(self, pts, ang, shrink):
        return [rect(pts[i], ang[i], self.L[i], self.w, shrink) for i in range(self.n)]

    def margin_pts(self, corners):
        m = float("inf")
        x0, y0 = self.tmin
        x1, y1 = self.tmax
        for x, y in corners:
            m = min(m, x - x0, x1 - x, y - y0, y1 - y)
        return m

    def margin(self, base, ang, links=None):
        pts = self.joints(base, ang)
        R = self.rects(pts, ang, 0.0)
        idx = range(self.n) if links is None else links
        return self.margin_pts([p for i in idx for p in R[i]])

    def reachable(self, p, side=None):
        sides = ("left", "right") if side is None else (side,)
        return any(dist(p, self.arms[s][0]) <= self.arms[s][1] + NUM for s in sides)

    # ---- states: g1-g4 ----------------------------------------------------
    def violations(self, base, ang):
        v = []
        pts = self.joints(base, ang)
        C = self.rects(pts, ang, TOUCH)
        for i in range(self.n):
            for j in range(i + 2, self.n):
                if collide(C[i], ang[i], C[j], ang[j]):
                    v.append("g1 links %d,%d collide" % (i + 1, j + 1))
        m = self.margin_pts([p for r in self.rects(pts, ang, 0.0) for p in r])
        if m < -TABLE - NUM:
            v.append("g2 off the table (margin %.6g m)" % m)
        for i in range(self.n):
            mid = ((pts[i][0] + pts[i + 1][0]) / 2, (pts[i][1] + pts[i + 1][1]) / 2)
            if not self.reachable(mid):
                v.append("g3 link %d out of reach" % (i + 1))
        for i in range(self.n - 1):
            f = norm180(ang[i + 1] - ang[i])
            if abs(f) > self.max_fold + NUM_DEG:
                v.append("g4 fold %d-%d of %g deg" % (i + 1, i + 2, f))
        return v

    def least_core_distance(self, base, ang):
        """d(s): the least distance between the cores of two non-adjacent links."""
        key = (tuple(base), tuple(ang))
        d = self._dcache.get(key)
        if d is None:
            pts = self.joints(base, ang)
            C = self.rects(pts, ang, TOUCH)
            d = min((core_dist(C[i], C[j]) for i in range(self.n) for j in range(i + 2, self.n)),
                    default=float("inf"))
            if len(self._dcache) > 500000:
                self._dcache.clear()
            self._dcache[key] = d
        return d

    def sweep_q(self, base, ang):
        """q of rule 2 for a move from state s = (base, ang):
        max(min(link_clearance, d(s)) - NUM, NUM); NUM (the old rule, d(s) not
        even computed) when link_clearance is 0."""
        if self.link_clearance <= 0.0:
            return NUM
        return max(min(self.link_clearance, self.least_core_distance(base, ang)) - NUM, NUM)

    # ---- moves ----------------------------------------------------------
    def apply(self, base, ang, move, g):
        """New (base, angles) after move = (kind 'f'|'b', J, d=+-1)."""
        kind, J, d = move
        delta = d * g
        pts = self.joints(base, ang)
        if kind == "f":
            new = tuple(a if i < J - 1 else (a + delta) % 360 for i, a in enumerate(ang))
            return tuple(base), new
        new = tuple((a + delta) % 360 if i < J else a for i, a in enumerate(ang))
        pj = pts[J]
        x, y = pj
        for i in range(J):
            x -= self.L[i] * cosd(new[i])
            y -= self.L[i] * sind(new[i])
        return (x, y), new

    def moves(self, mode):
        ms = []
        if mode in ("forward", "both"):
            ms += [("f", J, d) for J in range(1, self.n + 1) for d in (1, -1)]
        if mode in ("backward", "both"):
            ms += [("b", J, d) for J in range(1, self.n) for d in (1, -1)]
        return ms

    def check_move(self, base, ang, move, g, assume_start_ok=True):
        """None if the move is executable from the (executable) state, else the
        reason.  On success returns ('ok', new_base, new_ang, info)."""
        kind, J, d = move
        delta = float(d * g)
        n = self.n
        if not assume_start_ok:
            v = self.violations(base, ang)
            if v:
                return "start state not executable: " + "; ".join(v)
        pts = self.joints(base, ang)
        if kind == "f":
            moving = list(range(J - 1, n))
            static = list(range(0, J - 1))
            c = pts[J - 1]
            held = J - 2 if J >= 2 else None           # 0-based index of the held link
        else:
            moving = list(range(0, J))
            static = list(range(J, n))
            c = pts[J]
            held = J
        # 1. fold at the turned joint
        if kind == "f" and J >= 2:
            f = norm180(ang[J - 1] - ang[J - 2]) + delta
            if abs(f) > self.max_fold + NUM_DEG:
                return "fold: joint %d-%d reaches %g deg" % (J - 1, J, f)
        if kind == "b":
            f = norm180(ang[J] - ang[J - 1]) - delta
            if abs(f) > self.max_fold + NUM_DEG:
                return "fold: joint %d-%d reaches %g deg" % (J, J + 1, f)
        # 4. end state (cheap, before the sweeps)
        nb, na = self.apply(base, ang, move, g)
        v = self.violations(nb, na)
        if v:
            return "end state: " + "; ".join(v)
        # 5. arms
        arms = self.arm_assignment(pts, ang, kind, J, delta, c, held)
        if arms is None:
            return "arms: no assignment works"
        # 3. swept table margin
        R = self.rects(pts, ang, 0.0)
        r = min(self.clearance, self.margin_pts([p for rr in R for p in rr]))
        x0, y0 = self.tmin
        x1, y1 = self.tmax
        for i in moving:
            for q in R[i]:
                arc = Arc(q, c, delta)
                lox, hix = arc.dot_range((1.0, 0.0))
                loy, hiy = arc.dot_range((0.0, 1.0))
                m = min(lox - x0, x1 - hix, loy - y0, y1 - hiy)
                if m < r - NUM:
                    return "sweep margin %.9g < r=%.9g (link %d)" % (m, r, i + 1)
        # 2. swept self-collision and link clearance: moving cores stay more
        # than q from static non-adjacent cores.  q = NUM (no clearance, or a
        # state within 2 NUM of touching) is the old rule "cores stay
        # apart", decided by the old exact test (swept_collide, unchanged, so
        # with link_clearance = 0 nothing differs from before); q > NUM by the
        # exact distance sweep swept_closer.  Pairs of two moving or two static
        # links keep their distance, >= d(s) > q, so they need no test.
        C = self.rects(pts, ang, TOUCH)
        q = self.sweep_q(base, ang)
        for i in moving:
            for j in static:
                if abs(i - j) < 2:
                    continue
                if q > NUM:
                    phi = swept_closer(C[j], C[i], c, delta, q)
                    if phi is not None:
                        return ("sweep clearance links %d,%d within q=%.9g at phi=%.6g"
                                % (i + 1, j + 1, q, phi))
                    continue
                phi = swept_collide(C[j], ang[j], C[i], ang[i], c, delta)
                if phi is not None:
                    return "sweep collision links %d,%d at phi=%.6g" % (i + 1, j + 1, phi)
        return ("ok", nb, na, arms)

    def grasps(self, pts, ang, kind, J, held):
        """(turning grasp at the start, holding grasp or None)."""
        i = J - 1
        t = ((pts[i][0] + pts[i + 1][0]) / 2, (pts[i][1] + pts[i + 1][1]) / 2)
        if held is None:
            return t, None
        dd = min(0.05, self.L[held] / 2)
        if kind == "f":
            p = pts[J - 1]
            h = (p[0] - dd * cosd(ang[held]), p[1] - dd * sind(ang[held]))
        else:
            p = pts[J]
            h = (p[0] + dd * cosd(ang[held]), p[1] + dd * sind(ang[held]))
        return t, h

    def arm_assignment(self, pts, ang, kind, J, delta, c, held):
        t, h = self.grasps(pts, ang, kind, J, held)
        arc = Arc(t, c, delta)
        if held is None:
            for turn in ("right", "left"):
                b, reach = self.arms[turn]
                if arc.max_dist(b) <= reach + NUM:
                    return (None, turn)
            return None
        for hold, turn in (("left", "right"), ("right", "left")):
            tb, treach = self.arms[turn]
            hb, hreach = self.arms[hold]
            if arc.max_dist(tb) > treach + NUM:
                continue
            if dist(h, hb) > hreach + NUM:
                continue
            if arc.min_dist(h) < self.spacing - NUM:
                continue
            lo, hi = arc.dot_range((0.0, 1.0))
            if turn == "left" and lo < h[1] - NUM:
                continue
            if turn == "right" and h[1] < hi - NUM:
                continue
            return (hold, turn)
        return None


# --------------------------------------------------------------------------
# Breadth-first search over executable states
# --------------------------------------------------------------------------
def bkey(base, ang):
    return (ang, round(base[0] * 1e7), round(base[1] * 1e7))


def goal_ok(ang, goal):
    return all(ang[j - 1] % 360 == a % 360 for j, a in goal.items())


def bfs(model, base, ang, goal, g, mode, budget):
    """('plan', [moves]) | ('none', None) | ('undecided', depth fully explored)."""
    ang = tuple(a % 360 for a in ang)
    if model.violations(base, ang):
        return ("rejected", None)
    if goal_ok(ang, goal):
        return ("plan", [])
    moves = model.moves(mode)
    k0 = bkey(base, ang)
    parent = {k0: None}
    level = [(k0, tuple(base), ang)]
    depth = 0
    while level:
        nxt = []
        for k, b, a in level:
            for mv in moves:
                nb, na = model.apply(b, a, mv, g)
                k2 = bkey(nb, na)
                if k2 in parent:
                    continue
                res = model.check_move(b, a, mv, g)
                if not isinstance(res, tuple):
                    continue
                parent[k2] = (k, mv)
                if goal_ok(na, goal):
                    plan = []
                    kk = k2
                    while parent[kk] is not None:
                        kk, m = parent[kk]
                        plan.append(m)
                    return ("plan", plan[::-1])
                if len(parent) > budget:
                    return ("undecided", depth)
                nxt.append((k2, nb, na))
        level = nxt
        depth += 1
    return ("none", None)


# --------------------------------------------------------------------------
# KB files and instances
# --------------------------------------------------------------------------
def kb_text(n, g, start, goal, comment=""):
    lines = []
    if comment:
        lines += ["% " + l for l in comment.splitlines()]
    lines.append("joint(1..%d). " % n + " ".join("isLinked(%d,%d)." % (i, i + 1) for i in range(1, n)))
    lines.append(" ".join("angle(%d)." % a for a in range(0, 360, g)))
    lines.append("#const granularity = %d. time(0..timemax)." % g)
    lines.append(" ".join("hasAngle(%d,%d,0)." % (i + 1, a) for i, a in enumerate(start)))
    lines.append(" ".join("goal(%d,%d)." % (j, a) for j, a in sorted(goal.items())))
    return "\n".join(lines) + "\n"


def moves_to_actions(model, base, ang, plan, g):
    """Human-readable actions of a list of moves."""
    out = []
    b, a = base, tuple(ang)
    for mv in plan:
        kind, J, d = mv
        nb, na = model.apply(b, a, mv, g)
        hold = (J - 1) if kind == "f" else (J + 1)
        out.append("link %d hold %d %d->%d" % (J, hold, a[J - 1], na[J - 1]))
        b, a = nb, na
    return out


def plan_json(model, inst, plan):
    """Our plan in artic's JSON plan form (for `artic validate`)."""
    b, a = inst.base, tuple(inst.start)
    acts, states, bases = [], [list(a)], [list(b)]
    for k, mv in enumerate(plan):
        kind, J, d = mv
        nb, na = model.apply(b, a, mv, inst.g)
        acts.append({"step": k + 1, "link": J, "hold": (J - 1) if kind == "f" else (J + 1),
                     "from": a[J - 1], "to": na[J - 1]})
        b, a = nb, na
        states.append(list(a))
        bases.append(list(b))
    return {"mode": inst.mode, "granularity": inst.g, "length": len(plan), "optimal": True,
            "actions": acts, "states": states, "motions": len(plan), "bases": bases}


def artic_validate(artic, inst, kbpath, plan, timeout):
    """What artic's own validator says about our plan (diagnostics only)."""
    path = kbpath[:-3] + "-ours.json"
    with open(path, "w") as f:
        json.dump(plan_json(inst.model, inst, plan), f)
    cmd = [artic, "validate", kbpath, path, "--object", inst.objpath, "--mode", inst.mode,
           "--base", "%r,%r" % inst.base]
    if inst.cellpath:
        cmd += ["--cell", inst.cellpath]
    try:
        p = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True, timeout=timeout)
    except (subprocess.TimeoutExpired, OSError) as e:
        return "validate failed: %s" % e
    return "exit %d: %s" % (p.returncode, (p.stdout + " " + p.stderr).strip().replace("\n", " ")[:500])


class Instance:
    def __init__(self, objname, model, objpath, cellpath, g, mode, start, base, goal, kind, note=""):
        self.objname, self.model, self.objpath, self.cellpath = objname, model, objpath, cellpath
        self.g, self.mode, self.start, self.base, self.goal = g, mode, tuple(start), tuple(base), goal
        self.kind, self.note = kind, note
        self.expect = None   # for regressions: expected shortest length


def place_box(model, ang):
    """Bounding box of the rectangles' corners relative to p(0) = (0, 0)."""
    pts = model.joints((0.0, 0.0), ang)
    cs = [p for r in model.rects(pts, ang, 0.0) for p in r]
    return (min(p[0] for p in cs), max(p[0] for p in cs),
            min(p[1] for p in cs), max(p[1] for p in cs))


def choose_base(model, ang, rng, kind):
    """A base point for the start angles.  kind: random | edge | clear | nearclear
    | tableout | tableout2 (a corner exactly at the given distance of one edge)."""
    x0, y0 = model.tmin
    x1, y1 = model.tmax
    lx, hx, ly, hy = place_box(model, ang)
    # feasible p(0) ranges so that every corner is inside (margin >= 0)
    fx = (x0 - lx, x1 - hx)
    fy = (y0 - ly, y1 - hy)
    if fx[0] > fx[1] or fy[0] > fy[1]:
        return None
    if kind == "random":
        m = model.clearance if rng.random() < 0.7 else 0.0
        ax, bx = fx[0] + m, fx[1] - m
        ay, by = fy[0] + m, fy[1] - m
        if ax > bx or ay > by:
            ax, bx, ay, by = fx[0], fx[1], fy[0], fy[1]
        return (rng.uniform(ax, bx), rng.uniform(ay, by))
    off = {"edge": 0.0, "clear": model.clearance, "nearclear": model.clearance + 0.03e-3,
           "tableout": -TABLE, "tableout2": -2 * TABLE,
           "inside": rng.uniform(0.0, model.clearance)}[kind]
    edge = rng.choice(["xmin", "xmax", "ymin", "ymax"])
    bx = rng.uniform(fx[0] + max(off, 0), fx[1] - max(off, 0)) if fx[1] - fx[0] > 2 * max(off, 0) else (fx[0] + fx[1]) / 2
    by = rng.uniform(fy[0] + max(off, 0), fy[1] - max(off, 0)) if fy[1] - fy[0] > 2 * max(off, 0) else (fy[0] + fy[1]) / 2
    if edge == "xmin":
        bx = x0 + off - lx
    elif edge == "xmax":
        bx = x1 - off - hx
    elif edge == "ymin":
        by = y0 + off - ly
    else:
        by = y1 - off - hy
    return (bx, by)


def reach_base(model, ang, base0, rng):
    """Move p(0) from base0 towards a far table corner until the farthest link
    middle is exactly at the reach of its nearest arm (rule g3 with equality)."""
    def f(bs):
        pts = model.joints(bs, ang)
        mids = [((pts[i][0] + pts[i + 1][0]) / 2, (pts[i][1] + pts[i + 1][1]) / 2) for i in range(model.n)]
        return max(min(dist(mm, b) - r for b, r in model.arms.values()) for mm in mids)
    if f(base0) >= 0:
        return None
    corner = (model.tmax[0], rng.choice([model.tmin[1], model.tmax[1]]))
    v = (corner[0] - base0[0], corner[1] - base0[1])
    at = lambda s: (base0[0] + s * v[0], base0[1] + s * v[1])
    lo, hi = 0.0, None
    for k in range(1, 201):
        if f(at(k / 100.0)) > 0:
            hi = k / 100.0
            break
        lo = k / 100.0
    if hi is None:
        return None
    for _ in range(200):
        mid = (lo + hi) / 2
        if f(at(mid)) > 0:
            hi = mid
        else:
            lo = mid
    return at(lo)


def random_angles(model, g, rng, fold_limit=False):
    K = 360 // g
    n = model.n
    for _ in range(1000):
        ang = [rng.randrange(K) * g]
        for i in range(1, n):
            r = rng.random()
            if fold_limit and r < 0.3:
                f = rng.choice([-1, 1]) * (int(model.max_fold) // g) * g
            elif r < 0.5:
                f = 0
            else:
                f = rng.randrange(K) * g
            ang.append((ang[-1] + f) % 360)
        ang = tuple(ang)
        pts = model.joints((0.0, 0.0), ang)
        C = model.rects(pts, ang, TOUCH)
        if any(collide(C[i], ang[i], C[j], ang[j]) for i in range(n) for j in range(i + 2, n)):
            continue
        if any(abs(norm180(ang[i + 1] - ang[i])) > model.max_fold + NUM_DEG for i in range(n - 1)):
            continue
        return ang
    return None


def random_walk(model, base, ang, g, mode, steps, rng):
    b, a = base, ang
    seen = {bkey(b, a)}
    for _ in range(steps):
        opts = []
        for mv in model.moves(mode):
            nb, na = model.apply(b, a, mv, g)
            if bkey(nb, na) in seen:
                continue
            if isinstance(model.check_move(b, a, mv, g), tuple):
                opts.append((nb, na))
        if not opts:
            break
        b, a = rng.choice(opts)
        seen.add(bkey(b, a))
    return b, a


# --------------------------------------------------------------------------
# Running artic and judging its answer
# --------------------------------------------------------------------------
def wait_for_binary(path, max_wait=1200, every=30):
    t0 = time.time()
    while not os.path.exists(path):
        if time.time() - t0 > max_wait:
            sys.exit("artic binary %s missing for %d s" % (path, max_wait))
        print("waiting for %s ..." % path, file=sys.stderr)
        time.sleep(every)
    return os.path.getmtime(path)


def run_artic(artic, inst, kbpath, timeout):
    cmd = [artic, "plan", kbpath, "--object", inst.objpath, "--mode", inst.mode,
           "--format", "json", "--base", "%r,%r" % inst.base]
    if inst.cellpath:
        cmd += ["--cell", inst.cellpath]
    for attempt in range(41):
        if not os.path.exists(artic):
            time.sleep(30)
            continue
        try:
            p = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True, timeout=timeout)
        except subprocess.TimeoutExpired:
            return cmd, None, "", "timeout"
        except OSError as e:   # binary replaced under us
            time.sleep(30)
            continue
        return cmd, p.returncode, p.stdout, p.stderr
    return cmd, None, "", "binary missing"


def fmt_moves(model, inst, plan):
    return "; ".join(moves_to_actions(model, inst.base, inst.start, plan, inst.g))


def close(a, b, tol=1e-6):
    return a is not None and b is not None and len(a) == len(b) and all(abs(x - y) <= tol for x, y in zip(a, b))


def judge(inst, rc, out, err, bfsres):
    """Returns (verdict, details) with verdict agree | disagree | undecided."""
    m = inst.model
    start_v = m.violations(inst.base, inst.start)
    full_goal = len(inst.goal) == m.n
    goal_v = []
    if full_goal:
        gang = tuple(inst.goal[j + 1] for j in range(m.n))
        goal_v = m.violations(inst.base, gang)
    mine = {"plan": "plan of %s" % (len(bfsres[1]) if bfsres[0] == "plan" else "?"),
            "none": "proven no plan", "undecided": "BFS undecided (depth %s fully explored)" % bfsres[1],
            "rejected": "start rejected: " + "; ".join(start_v)}[bfsres[0]]
    mine += " [start margin %.9g m]" % m.margin(inst.base, inst.start)
    if m.link_clearance > 0 and not start_v:
        mine += " [link_clearance %r, start d(s) %.9g m, q %.9g m]" % (
            m.link_clearance, m.least_core_distance(inst.base, inst.start), m.sweep_q(inst.base, inst.start))
    if goal_v:
        mine += " | goal at p(0) violates: " + "; ".join(goal_v)
    problems = []
    if rc is None and err == "timeout":
        return "artic-timeout", ["artic gave no answer within the timeout"], mine
    if rc is None:
        return "disagree", ["artic did not answer (%s)" % err.strip()[:300]], mine
    # goal rules that do not depend on the base (g1, g4) and those that do (g2, g3)
    goal_fixed = [x for x in goal_v if x[:2] in ("g1", "g4")]
    goal_based = [x for x in goal_v if x[:2] in ("g2", "g3")]
    # exit 1 is required when the start fails.  A full goal that fails g1/g4, or
    # (forward: p(0) never moves) fails g2/g3 at p(0), admits no plan: the spec's
    # exit table can be read as exit 1 ("the start (and the goal ...) violates")
    # or exit 3 ("a cheap argument"); both are accepted.
    must_reject = bool(start_v)
    goal_blocks = bool(goal_fixed or (goal_based and inst.mode == "forward"))
    may_reject = must_reject or bool(goal_v)
    if rc == 1:
        low = err.lower()
        if not start_v and ("initial configuration" in low or "start configuration" in low
                            or "start state" in low):
            problems.append("artic rejected the start, which is an executable state (margin %.9g m): %s"
                            % (m.margin(inst.base, inst.start), err.strip()[:400]))
        elif not may_reject:
            problems.append("artic rejected the start/goal (exit 1) but both are executable states: "
                            + err.strip()[:400])
        elif not must_reject and bfsres[0] == "plan" and "goal" not in low:
            problems.append("artic exit 1 without naming the start or the goal, while a plan of %d exists (%s): %s"
                            % (len(bfsres[1]), fmt_moves(m, inst, bfsres[1]), err.strip()[:400]))
        elif not must_reject and bfsres[0] == "plan":
            return "ambiguous", ["artic rejected the goal placed at the start's p(0) (exit 1), but an executable "
                                 "plan reaches it at another base: %s" % fmt_moves(m, inst, bfsres[1])], mine
        return ("disagree" if problems else "agree"), problems, mine
    if rc == 3:
        if must_reject:
            problems.append("artic: exit 3 (no plan) but the start violates g1-g4: expected exit 1")
        elif goal_blocks:
            pass
        elif bfsres[0] == "plan":
            problems.append("artic: no plan (exit 3) but a plan of %d exists: %s"
                            % (len(bfsres[1]), fmt_moves(m, inst, bfsres[1])))
        elif bfsres[0] == "undecided":
            return "undecided", [], mine
        return ("disagree" if problems else "agree"), problems, mine
    if rc == 4:
        if must_reject:
            problems.append("artic: budget (exit 4) but the start violates g1-g4: expected exit 1")
        elif goal_blocks:
            problems.append("artic: budget (exit 4) but the goal violates g1-g4: expected exit 1 or 3")
        elif bfsres[0] == "none":
            problems.append("artic: budget (exit 4); BFS proves there is no plan (expected exit 3)")
        elif bfsres[0] == "plan":
            return "artic-budget", ["artic gave up (exit 4); BFS plan of %d" % len(bfsres[1])], mine
        return ("disagree" if problems else "undecided"), problems, mine
    if rc != 0:
        return "disagree", ["artic exit %d: %s" % (rc, err.strip()[:400])], mine
    # ---- a plan: replay it with our own predicate ----
    try:
        js = json.loads(out)
    except ValueError:
        return "disagree", ["artic exit 0 but its output is not JSON: %r" % out[:200]], mine
    acts = js.get("actions", [])
    L = len(acts)
    if js.get("length", L) != L:
        problems.append("length field %s != %d actions" % (js.get("length"), L))
    if start_v:
        problems.append("artic planned from a start our predicate rejects: " + "; ".join(start_v))
    if must_reject or goal_blocks:
        problems.append("artic planned although the start/goal violates g1-g4 (expected exit 1/3): "
                        + "; ".join(start_v + goal_v))
    b, a = inst.base, inst.start
    bases = js.get("bases")
    states = js.get("states")
    g = inst.g
    for s, act in enumerate(acts):
        J, hold, fr, to = act.get("link"), act.get("hold"), act.get("from"), act.get("to")
        if J is None or not (1 <= J <= m.n):
            problems.append("step %d: bad link %r" % (s + 1, J))
            break
        if hold == J - 1:
            kind = "f"
        elif hold == J + 1:
            kind = "b"
        else:
            problems.append("step %d: link %d held by %r" % (s + 1, J, hold))
            break
        if (kind == "f" and inst.mode == "backward") or (kind == "b" and inst.mode == "forward"):
            problems.append("step %d: %s move in mode %s" % (s + 1, kind, inst.mode))
        if kind == "b" and J == m.n:
            problems.append("step %d: the last link turned backward" % (s + 1))
            break
        if fr % 360 != a[J - 1]:
            problems.append("step %d: from=%s but link %d is at %d" % (s + 1, fr, J, a[J - 1]))
            break
        if (to - fr) % 360 == g % 360:
            d = 1
        elif (fr - to) % 360 == g % 360:
            d = -1
        else:
            problems.append("step %d: %s->%s is not one step of %d" % (s + 1, fr, to, g))
            break
        mv = (kind, J, d)
        pts = m.joints(b, a)
        res = m.check_move(b, a, mv, g, assume_start_ok=(s > 0 or not start_v))
        if not isinstance(res, tuple):
            problems.append("step %d (link %d hold %d %d->%d) not executable: %s"
                            % (s + 1, J, hold, fr, to, res))
            break
        # reported pivot, grasps, arms
        piv = pts[J - 1] if kind == "f" else pts[J]
        held = (J - 2 if J >= 2 else None) if kind == "f" else J
        t, h = m.grasps(pts, a, kind, J, held)
        if not close(act.get("pivot"), piv):
            problems.append("step %d: pivot %s, expected %s" % (s + 1, act.get("pivot"), piv))
        if not close(act.get("grasp_turn"), t):
            problems.append("step %d: grasp_turn %s, expected %s" % (s + 1, act.get("grasp_turn"), t))
        if h is not None and not close(act.get("grasp_hold"), h):
            problems.append("step %d: grasp_hold %s, expected %s" % (s + 1, act.get("grasp_hold"), h))
        hold_arm, turn_arm = res[3]
        if act.get("arm_turn") != turn_arm or act.get("arm_hold") != hold_arm:
            problems.append("step %d: arms hold=%s turn=%s, the first working assignment is hold=%s turn=%s"
                            % (s + 1, act.get("arm_hold"), act.get("arm_turn"), hold_arm, turn_arm))
        b, a = res[1], res[2]
        if states and s + 1 < len(states) and tuple(x % 360 for x in states[s + 1]) != a:
            problems.append("step %d: states[%d]=%s, replay gives %s" % (s + 1, s + 1, states[s + 1], list(a)))
        if bases and s + 1 < len(bases) and not close(bases[s + 1], b):
            problems.append("step %d: bases[%d]=%s, replay gives %s" % (s + 1, s + 1, bases[s + 1], b))
    else:
        if not goal_ok(a, inst.goal):
            problems.append("the plan ends at %s, not at the goal" % (list(a),))
    if not problems and isinstance(js.get("motions"), int):
        runs, prev = 0, None
        for act in acts:
            k = (act.get("link"), act.get("hold"), (act.get("to") - act.get("from")) % 360,
                 act.get("arm_hold"), act.get("arm_turn"))
            if k != prev:
                runs += 1
            prev = k
        if runs != js["motions"]:
            problems.append("motions=%s, merging consecutive equal turns gives %d" % (js["motions"], runs))
    if bfsres[0] == "plan":
        B = len(bfsres[1])
        if L == B and js.get("optimal") is not True:
            problems.append("a shortest plan, but \"optimal\" is %r" % js.get("optimal"))
        if L > B:
            problems.append("artic's plan has %d actions; a shorter executable plan of %d exists: %s"
                            % (L, B, fmt_moves(m, inst, bfsres[1])))
        elif L < B and not problems:
            problems.append("INTERNAL: artic's %d-action plan replays as executable but BFS found %d" % (L, B))
    elif bfsres[0] == "none" and not problems:
        problems.append("INTERNAL: BFS proved no plan but artic's plan replays as executable")
    if inst.expect is not None and L != inst.expect:
        problems.append("regression: expected %d action(s), artic gave %d" % (inst.expect, L))
    if problems:
        return "disagree", problems, mine
    if bfsres[0] == "undecided":
        return "undecided", [], mine
    return "agree", [], mine


# --------------------------------------------------------------------------
# Instance generation
# --------------------------------------------------------------------------
OBJECTS = ["3x40", "5-link", "7x20", "4x25", "4x17s"]
GRANS = [90, 45, 30]
MODES = ["forward", "backward", "both"]
BOUNDARY = ["random", "random", "edge", "clear", "nearclear", "inside", "tableout", "tableout2", "foldlimit",
            "randgoal", "reach"]

FOUR_LINK = 'name = "4x25"\nlengths = [0.25, 0.25, 0.25, 0.25]\nthickness = 0.03\n'
# Links of 2*sqrt(0.0075) m: at a 90 deg fold the turning grasp (link middle) and
# the holding grasp (5 cm from the pivot) are exactly min_gripper_spacing = 0.1 m apart.
SPACING_LINK = 'name = "4x17s"\nlengths = [%r, %r, %r, %r]\nthickness = 0.03\n' % ((2 * math.sqrt(0.0075),) * 4)


def setup_models(tmp):
    cell = load_toml(os.path.join(REPO, "config/cells/baxter.toml"))
    models = {}
    for name in OBJECTS:
        if name in ("4x25", "4x17s"):
            path = os.path.join(tmp, name + ".toml")
            with open(path, "w") as f:
                f.write(FOUR_LINK if name == "4x25" else SPACING_LINK)
        else:
            path = os.path.join(REPO, "config/objects/%s.toml" % name)
        models[name] = (path, load_toml(path))
    return cell, models


def cell_copy(tmp, name, key, line):
    """A copy of the Baxter cell file at tmp/name with every line starting
    with `key` replaced by `line`; its path."""
    path = os.path.join(tmp, name)
    if not os.path.exists(path):
        with open(os.path.join(REPO, "config/cells/baxter.toml")) as f:
            txt = f.read()
        lines = [line if l.startswith(key) else l for l in txt.splitlines()]
        with open(path, "w") as f:
            f.write("\n".join(lines) + "\n")
    return path


def fold_cell(tmp, cell, g):
    """A copy of the Baxter cell whose max_fold_deg is the largest multiple of g
    not above 150 (so folds exactly at the limit occur on the grid)."""
    mf = (150 // g) * g
    path = cell_copy(tmp, "baxter-fold%d.toml" % mf, "max_fold_deg", "max_fold_deg = %d.0" % mf)
    c = dict(cell)
    c["max_fold_deg"] = float(mf)
    return path, c


def reach_cell(tmp, cell, reach=1.0):
    """A copy of the Baxter cell with both arms' reach cut to `reach` m, so that
    rule g3 and the reach along the arcs bind on the table (with 1.21 m no link
    middle can be out of reach while the object is on the table)."""
    path = cell_copy(tmp, "baxter-reach%g.toml" % reach, "reach", "reach = %r" % reach)
    c = json.loads(json.dumps(cell))
    for side in ("left", "right"):
        c[side]["reach"] = reach
    return path, c


def link_clearance_cell(tmp, cellpath, cell, lc):
    """A copy of the cell file `cellpath` (None: config/cells/baxter.toml) with
    `link_clearance = lc` (replacing such a line, else inserted before the first
    [table]: it is a top-level key), passed to artic with --cell like the fold
    and reach cells; lc is written with repr, so artic reads the same double.
    Returns (path, cell dict)."""
    src = cellpath or os.path.join(REPO, "config/cells/baxter.toml")
    base = os.path.basename(src)[:-len(".toml")]
    path = os.path.join(tmp, "%s-lc%r.toml" % (base, lc))
    if not os.path.exists(path):
        with open(src) as f:
            lines = f.read().splitlines()
        line = "link_clearance = %r" % lc
        if any(l.startswith("link_clearance") for l in lines):
            lines = [line if l.startswith("link_clearance") else l for l in lines]
        else:
            at = next((i for i, l in enumerate(lines) if l.lstrip().startswith("[")), len(lines))
            while at > 0 and not lines[at - 1].strip():
                at -= 1
            lines[at:at] = ["# rule 2 (docs/geometry.md): written by geometry_check.py", line]
        with open(path, "w") as f:
            f.write("\n".join(lines) + "\n")
    c = json.loads(json.dumps(cell))
    c["link_clearance"] = lc
    return path, c


# link_clearance of the random instances when --link-clearance is not given:
# the cell's own value, or (a quarter of the instances) one aimed at the
# boundary of q = max(min(link_clearance, d(s)) - NUM, NUM) at the start.
LC_AIMS = ["d", "d+", "d-", 0.005, 0.01]


def aimed_link_clearance(aim, d):
    """The link clearance for aim (LC_AIMS) and the start's d(s); None if none."""
    if aim == "d":
        return d
    if aim == "d+":
        return d + 1e-5
    if aim == "d-":
        return d - 1e-5 if d - 1e-5 > 0 else None
    return float(aim)


def gen_instance(rng, tmp, cell, models, objname, g, mode, kinds=None, lc=None, lrng=None):
    """lc: link_clearance for this instance (None: the cell's, or one aimed at
    the start's d(s) for a quarter of the instances, drawn from lrng, a stream of
    its own so that the instances are those of the main stream otherwise)."""
    objpath, obj = models[objname]
    kind = rng.choice(kinds or BOUNDARY)
    cellpath, c = None, cell
    if kind == "foldlimit" and 150 % g != 0:
        cellpath, c = fold_cell(tmp, cell, g)
    if kind == "reach":
        cellpath, c = reach_cell(tmp, cell)
    cell_lc = float(cell.get("link_clearance", 0.0))
    aim = None
    if lc is None and lrng is not None and lrng.random() < 0.25:
        aim = lrng.choice(LC_AIMS)
    if lc is not None and lc != cell_lc:
        cellpath, c = link_clearance_cell(tmp, cellpath, c, lc)
    model = Model(obj, c)
    cellpath0, c0 = cellpath, c
    for _ in range(200):
        cellpath, c = cellpath0, c0
        model.link_clearance = float(c.get("link_clearance", 0.0))
        ang = random_angles(model, g, rng, fold_limit=(kind == "foldlimit"))
        if ang is None:
            continue
        bkind = kind if kind in ("edge", "clear", "nearclear", "tableout", "tableout2", "inside") else "random"
        if kind in ("random", "foldlimit", "randgoal") and rng.random() < 0.3:
            bkind = rng.choice(["edge", "clear"])
        base = choose_base(model, ang, rng, bkind)
        if base is None:
            continue
        if kind == "reach":
            base = reach_base(model, ang, base, rng)
            if base is None:
                continue
        v = model.violations(base, ang)
        if v and kind != "tableout2":
            continue
        if aim is not None:
            alc = aimed_link_clearance(aim, model.least_core_distance(base, ang))
            if alc is not None and alc != float("inf") and alc != cell_lc:
                cellpath, c = link_clearance_cell(tmp, cellpath0, c0, alc)
                model.link_clearance = alc
        if kind == "tableout2":
            if not (len(v) == 1 and v[0].startswith("g2")):
                continue
            goal = {j + 1: ang[j] for j in range(model.n)}
            goal[model.n] = (goal[model.n] + g) % 360
            return Instance(objname, model, objpath, cellpath, g, mode, ang, base, goal, kind,
                            lc_note(model, base, ang, aim))
        if kind == "randgoal":
            K = 360 // g
            ks = rng.sample(range(1, model.n + 1), rng.randint(1, min(2, model.n)))
            goal = {j: rng.randrange(K) * g for j in ks}
        else:
            steps = rng.randint(1, 6)
            gb, ga = random_walk(model, base, ang, g, mode, steps, rng)
            if ga == ang:
                continue
            if rng.random() < 0.3:
                diff = [j + 1 for j in range(model.n) if ga[j] != ang[j]]
                ks = set(rng.sample(diff, 1)) | set(j for j in range(1, model.n + 1) if rng.random() < 0.4)
                goal = {j: ga[j - 1] for j in sorted(ks)}
            else:
                goal = {j + 1: ga[j] for j in range(model.n)}
        if goal_ok(ang, goal):
            continue
        return Instance(objname, model, objpath, cellpath, g, mode, ang, base, goal, kind,
                        lc_note(model, base, ang, aim))
    return None


def lc_note(model, base, ang, aim):
    if model.link_clearance <= 0.0:
        return ""
    return "link_clearance %r%s (start d(s) %r, q %r)" % (
        model.link_clearance, "" if aim is None else " aimed %s" % aim,
        model.least_core_distance(base, ang), model.sweep_q(base, ang))


def regressions(cell, models):
    out = []
    # R1: the 5-link preset, 90 deg, forward, at the cell's object_base.
    path, obj = models["5-link"]
    m = Model(obj, cell)
    i = Instance("5-link", m, path, None, 90, "forward", (270, 180, 270, 0, 0), m.object_base,
                 {1: 270, 2: 180, 3: 180, 4: 270, 5: 270}, "R1", "1 action: link 3 -90 holding link 2")
    i.expect = 1
    out.append(i)
    # R2: 3x40, 30 deg, both: link 3 (at 0 deg) ends exactly at the table's x_max.
    path, obj = models["3x40"]
    m = Model(obj, cell)
    ang = (240, 300, 0)
    lx, hx, ly, hy = place_box(m, ang)
    base = (m.tmax[0] - hx, m.object_base[1])
    i = Instance("3x40", m, path, None, 30, "both", ang, base, {1: 240, 2: 270, 3: 330}, "R2",
                 "link 3's end exactly on x_max (margin 0 < clearance)")
    i.expect = 1
    out.append(i)
    # R3: 3x40, 10 deg, forward: the object 10.03 mm inside the table's x_max edge.
    ang = (20, 250, 180)
    edge, base = regression_r3_base(m, ang)
    i = Instance("3x40", m, path, None, 10, "forward", ang, base, {1: 30, 2: 260, 3: 190}, "R3",
                 "object 10.03 mm inside the %s edge" % edge)
    i.expect = 1
    out.append(i)
    return out


def regression_r3_base(m, ang):
    """The base point putting the object exactly 10.03 mm (clearance + 0.03 mm)
    inside the table's x_max edge, at the cell's object_base y.  (Of the four
    edges, x_max is the one where the single action, link 1 +10 deg about p(0),
    is executable -- it moves the x_max-most corners inward -- yet the old
    planner answered "no plan"; at x_min it agreed, at y_min/y_max the goal
    itself is off the table.)"""
    lx, hx, ly, hy = place_box(m, ang)
    off = m.clearance + 0.03e-3
    return "x_max", (m.tmax[0] - off - hx, m.object_base[1])



def selftest(seed, count):
    """Cross-check the exact sweep primitives against dense sampling."""
    rng = random.Random(seed)
    bad = 0
    hits = [0, 0]
    for k in range(count):
        c = (rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3))
        delta = rng.choice([-1, 1]) * rng.choice([10, 30, 45, 90, rng.uniform(1, 120)])
        # arcs
        q = (rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5))
        b = (rng.uniform(-1, 1), rng.uniform(-1, 1))
        arc = Arc(q, c, delta)
        samp = [arc.point(delta * i / 4000.0) for i in range(4001)]
        lo, hi = arc.dot_range((0.0, 1.0))
        if abs(lo - min(p[1] for p in samp)) > 1e-6 or abs(hi - max(p[1] for p in samp)) > 1e-6:
            bad += 1
            print("selftest: dot_range", q, c, delta)
        if abs(arc.max_dist(b) - max(dist(p, b) for p in samp)) > 1e-6 or \
                abs(arc.min_dist(b) - min(dist(p, b) for p in samp)) > 1e-6:
            bad += 1
            print("selftest: max/min_dist", q, c, delta, b)
        # swept rectangles (disjoint at phi = 0)
        A = rect((rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3)), rng.uniform(0, 360), rng.uniform(0.05, 0.4),
                 0.03, TOUCH)
        angA = None
        angB = rng.uniform(0, 360)
        B = rect((rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3)), angB, rng.uniform(0.05, 0.4), 0.03, TOUCH)
        angA = atan2d(A[1][1] - A[0][1], A[1][0] - A[0][0])
        if collide(A, angA, B, angB):
            continue
        exact = swept_collide(A, angA, B, angB, c, delta)
        N = 3000
        hit = None
        for i in range(N + 1):
            phi = delta * i / N
            if overlap_depth(A, angA, [rot(v, c, phi) for v in B], angB + phi) > 1e-7:
                hit = phi
                break
        hits[0] += exact is not None
        hits[1] += hit is not None
        if (hit is not None) and exact is None:
            bad += 1
            print("selftest: sweep missed a collision at", hit, A, B, c, delta)
        if exact is not None and overlap_depth(A, angA, [rot(v, c, exact) for v in B], angB + exact) <= NUM:
            bad += 1
            print("selftest: sweep reported a non-collision", exact)
    print("selftest: %d cases, %d failures (sweep collisions: exact %d, sampled %d)" % (count, bad, hits[0], hits[1]))
    return bad + selftest_clearance(seed, count)


def _refine_min(f, lo, hi, iters=60):
    """Golden-section search for a local minimum of f on [lo, hi]: (phi, f(phi))."""
    gr = (math.sqrt(5) - 1) / 2
    a, b = lo, hi
    x1, x2 = b - gr * (b - a), a + gr * (b - a)
    f1, f2 = f(x1), f(x2)
    for _ in range(iters):
        if f1 <= f2:
            b, x2, f2 = x2, x1, f1
            x1 = b - gr * (b - a)
            f1 = f(x1)
        else:
            a, x1, f1 = x1, x2, f2
            x2 = a + gr * (b - a)
            f2 = f(x2)
    return (x1, f1) if f1 <= f2 else (x2, f2)


def selftest_clearance(seed, count):
    """swept_closer (rule 2 with q > NUM) against dense sampling of
    f(phi) = core_dist(A, B(phi)), the sampled minima refined by golden-section
    search.  Fails when the exact test says "more than q all the way" while a
    sampled or refined f is <= q - 1e-9, or reports a phi where f > q + 1e-9;
    also when swept_collide finds an overlap that swept_closer misses (a q > 0
    neighbourhood contains every overlap).  q is random (0.1 mm .. 3 cm), the
    Baxter-like 4.9 / 9.9 mm, or boundary-aimed: the refined minimum of f over
    the arc +- 1e-7 and exactly, and f(0) itself (so phi = 0 must be reported).
    Its own random stream: the cases of the sweep self-test above are as before."""
    rng = random.Random(seed * 1000003 + 17)
    bad = 0
    hits = [0, 0]
    kinds = collections.Counter()
    khits = collections.defaultdict(lambda: [0, 0])
    N = 1500
    for k in range(count):
        c = (rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3))
        delta = rng.choice([-1, 1]) * rng.choice([10, 30, 45, 90, rng.uniform(0.5, 120)])
        angA, angB = rng.uniform(0, 360), rng.uniform(0, 360)
        # cores of links of 3 cm; B sometimes hinged at the pivot like a moving link
        A = rect((rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3)), angA, rng.uniform(0.05, 0.4), 0.03, TOUCH)
        pB = c if rng.random() < 0.3 else (rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3))
        B = rect(pB, angB, rng.uniform(0.05, 0.4), 0.03, TOUCH)

        def f(phi):
            return core_dist(A, [rot(v, c, phi) for v in B])
        samp = [(delta * i / N, None) for i in range(N + 1)]
        samp = [(phi, f(phi)) for phi, _ in samp]
        # refine around every sampled local minimum (the three lowest)
        locs = [i for i in range(N + 1)
                if (i == 0 or samp[i][1] <= samp[i - 1][1]) and (i == N or samp[i][1] <= samp[i + 1][1])]
        locs = sorted(locs, key=lambda i: samp[i][1])[:3]
        refined = [_refine_min(f, samp[max(i - 1, 0)][0], samp[min(i + 1, N)][0]) for i in locs]
        fmin = min([v for _, v in samp] + [v for _, v in refined])
        r = rng.random()
        if r < 0.3:
            q, qk = rng.uniform(1e-4, 0.03), "random"
        elif r < 0.4:
            q, qk = rng.choice([0.005, 0.01]) - NUM, "5/10mm"
        elif r < 0.9:
            if fmin <= 1e-6:
                q, qk = rng.uniform(1e-4, 0.03), "random"
            else:
                q, qk = fmin + rng.choice([-1e-7, 0.0, 1e-7]), "boundary"
        else:
            q, qk = core_dist(A, B), "start"    # B itself: rot(., 0) may round differently
        if q <= NUM:
            continue
        kinds[qk] += 1
        exact = swept_closer(A, B, c, delta, q)
        low = [(phi, v) for phi, v in samp + refined if v <= q - 1e-9]
        hits[0] += exact is not None
        hits[1] += bool(low)
        khits[qk][0] += exact is not None
        khits[qk][1] += bool(low)
        if exact is None and low:
            bad += 1
            print("selftest clearance: missed f=%.12g <= q=%.12g at phi=%r (%s)" % (low[0][1], q, low[0][0], qk),
                  A, B, c, delta)
        if exact is not None and f(exact) > q + 1e-9:
            bad += 1
            print("selftest clearance: reported phi=%r with f=%.12g > q=%.12g (%s)" % (exact, f(exact), q, qk),
                  A, B, c, delta)
        if qk == "start" and exact != 0.0:
            bad += 1
            print("selftest clearance: f(0) = q but phi=0 not reported:", exact, A, B, c, delta)
        if exact is None and swept_collide(A, angA, B, angB, c, delta) is not None:
            bad += 1
            print("selftest clearance: swept_collide finds an overlap, swept_closer(q=%g) none" % q, A, B, c, delta)
    print("selftest clearance: %d cases, %d failures (within q: exact %d, sampled %d; per q kind: cases exact/sampled %s)"
          % (sum(kinds.values()), bad, hits[0], hits[1],
             ", ".join("%s %d %d/%d" % (k, v, khits[k][0], khits[k][1]) for k, v in sorted(kinds.items()))))
    return bad

# --------------------------------------------------------------------------
# Main
# --------------------------------------------------------------------------
def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--instances", type=int, default=50)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--artic", default=os.path.join(REPO, "target/release/artic"))
    ap.add_argument("--budget", type=int, default=20000, help="BFS state budget per instance")
    ap.add_argument("--regressions", action="store_true", help="run only the three known regressions")
    ap.add_argument("--timeout", type=float, default=300.0, help="seconds per artic call")
    ap.add_argument("--save", help="write the KB of every disagreement into this directory")
    ap.add_argument("--objects", default=",".join(OBJECTS))
    ap.add_argument("--grans", default=",".join(map(str, GRANS)))
    ap.add_argument("--modes", default=",".join(MODES))
    ap.add_argument("--kinds", help="only these start kinds: " + ",".join(sorted(set(BOUNDARY))))
    ap.add_argument("--keep", action="store_true", help="keep the temporary directory (KBs, object/cell files)")
    ap.add_argument("-v", "--verbose", action="store_true")
    ap.add_argument("--selftest", type=int, metavar="N", help="check the exact sweep primitives on N random cases")
    ap.add_argument("--link-clearance", type=float, metavar="M", dest="link_clearance",
                    help="link_clearance (m, rule 2) of every random instance, passed to artic in a copy of the "
                         "cell (--cell); default: the cell file's value, and for a quarter of the instances one "
                         "aimed at the start's least non-adjacent core distance d(s) (exactly, +-1e-5) or 5 mm / 1 cm")
    args = ap.parse_args()
    if args.selftest:
        sys.exit(1 if selftest(args.seed, args.selftest) else 0)
    artic = os.path.abspath(args.artic)
    mtime0 = wait_for_binary(artic)
    print("artic: %s (mtime %s)" % (artic, time.strftime("%Y-%m-%d %H:%M:%S", time.localtime(mtime0))))
    rng = random.Random(args.seed)
    tmp = tempfile.mkdtemp(prefix="artic-outsider-")
    cell, models = setup_models(tmp)
    if args.regressions:
        insts = regressions(cell, models)
    else:
        objs = args.objects.split(",")
        grans = [int(x) for x in args.grans.split(",")]
        modes = args.modes.split(",")
        combos = [(o, g, md) for o in objs for g in grans for md in modes]
        insts = []
        k = 0
        if args.link_clearance is not None and args.link_clearance < 0:
            sys.exit("--link-clearance must be >= 0")
        lrng = random.Random(args.seed * 7919 + 1) if args.link_clearance is None else None
        while len(insts) < args.instances:
            o, g, md = combos[k % len(combos)]
            k += 1
            inst = gen_instance(rng, tmp, cell, models, o, g, md, args.kinds.split(",") if args.kinds else None,
                                lc=args.link_clearance, lrng=lrng)
            if inst is not None:
                insts.append(inst)
    table = collections.OrderedDict()
    disagreements = []
    ambiguous = []
    for idx, inst in enumerate(insts):
        kb = kb_text(inst.model.n, inst.g, inst.start, inst.goal,
                     "outsider instance %d: %s %d deg %s, %s %s" % (idx, inst.objname, inst.g, inst.mode,
                                                                    inst.kind, inst.note))
        kbpath = os.path.join(tmp, "inst%04d.lp" % idx)
        with open(kbpath, "w") as f:
            f.write(kb)
        t0 = time.time()
        bres = bfs(inst.model, inst.base, inst.start, inst.goal, inst.g, inst.mode, args.budget)
        t1 = time.time()
        cmd, rc, out, err = run_artic(artic, inst, kbpath, args.timeout)
        t2 = time.time()
        verdict, problems, mine = judge(inst, rc, out, err, bres)
        key = (inst.objname, inst.g, inst.mode)
        row = table.setdefault(key, collections.Counter())
        row["instances"] += 1
        row[verdict] += 1
        try:
            theirs = "exit %s" % rc + ((", plan of %d" % len(json.loads(out)["actions"])) if rc == 0 else "")
        except Exception:
            theirs = "exit %s" % rc
        if verdict == "ambiguous":
            ambiguous.append((idx, problems))
            print("[%d] AMBIGUOUS %s %d %s %s base=%r,%r: %s\n    artic said: %s\n    %s"
                  % (idx, inst.objname, inst.g, inst.mode, inst.kind, inst.base[0], inst.base[1], problems[0],
                     err.strip().replace("\n", " ")[:400], kb.replace("\n", "\n    ")))
        if args.verbose or verdict == "disagree":
            print("[%d] %s %s %d %s %s base=%r,%r: mine=%s artic=%s (bfs %.1fs, artic %.1fs)"
                  % (idx, verdict.upper(), inst.objname, inst.g, inst.mode, inst.kind,
                     inst.base[0], inst.base[1], mine, theirs, t1 - t0, t2 - t1), flush=True)
        if verdict == "disagree":
            d = {"index": idx, "kind": inst.kind, "object": inst.objname, "objpath": inst.objpath, "cell": inst.cellpath,
                 "link_clearance": inst.model.link_clearance,
                 "g": inst.g, "mode": inst.mode, "base": inst.base, "kb": kb, "mine": mine,
                 "artic": theirs, "stderr": err, "problems": problems, "command": " ".join(cmd)}
            disagreements.append(d)
            for p in problems:
                print("    - " + p)
            print("    artic said: " + err.strip().replace("\n", " ")[:600])
            if bres[0] == "plan" and bres[1]:
                print("    artic validate on our plan: " + artic_validate(artic, inst, kbpath, bres[1], args.timeout))
            print("    command: " + " ".join(cmd))
            print("    " + kb.replace("\n", "\n    "))
            if args.save:
                os.makedirs(args.save, exist_ok=True)
                name = "disagree-%d-%s-%d-%s" % (idx, inst.objname, inst.g, inst.mode)
                cellnote = inst.cellpath or "baxter"
                if inst.cellpath and inst.cellpath.startswith(tmp):
                    # the temporary cell (fold, reach, link_clearance) is deleted with tmp: keep a copy
                    import shutil
                    shutil.copyfile(inst.cellpath, os.path.join(args.save, name + ".cell.toml"))
                    cellnote = name + ".cell.toml"
                with open(os.path.join(args.save, name + ".lp"), "w") as f:
                    f.write(kb + "%% base %r,%r  object %s  cell %s  mode %s  link_clearance %r\n"
                                 "%% mine: %s\n%% artic: %s\n"
                            % (inst.base[0], inst.base[1], inst.objpath, cellnote,
                               inst.mode, inst.model.link_clearance, mine, theirs)
                            + "".join("%% %s\n" % p for p in problems))
    # summary
    cols = ["instances", "agree", "disagree", "undecided", "artic-budget", "artic-timeout", "ambiguous"]
    print()
    print("%-8s %4s %-9s " % ("object", "g", "mode") + " ".join("%9s" % c[:9] for c in cols))
    tot = collections.Counter()
    for (o, g, md), row in table.items():
        print("%-8s %4d %-9s " % (o, g, md) + " ".join("%9d" % row[c] for c in cols))
        tot.update(row)
    print("%-8s %4s %-9s " % ("total", "", "") + " ".join("%9d" % tot[c] for c in cols))
    print("(undecided = BFS exhausted its budget of %d states without an answer; ambiguous = exit 1 for a"
          " goal that fails g2/g3 only at the start's p(0) while a backward plan reaches it elsewhere)"
          % args.budget)
    if disagreements:
        print()
        print("disagreements by category x start kind:")
        cat = collections.Counter()
        for d in disagreements:
            p0 = d["problems"][0]
            if "a shorter executable plan" in p0:
                c = "longer than shortest"
            elif "no plan (exit 3) but a plan" in p0:
                c = "exit 3, plan exists"
            elif "expected exit 1" in p0:
                c = "wrong exit for a rejected start/goal"
            elif "exit 1 without naming" in p0:
                c = "exit 1: planner's own plan invalid"
            elif "rejected the start" in p0 or "rejected the start/goal" in p0:
                c = "exit 1 on executable start"
            elif "not executable" in p0:
                c = "non-executable move"
            else:
                c = p0[:40]
            cat[(c, d["kind"])] += 1
        for (c, k), v in sorted(cat.items()):
            print("  %-38s %-10s %4d" % (c, k, v))
    mtime1 = os.path.getmtime(artic) if os.path.exists(artic) else None
    if mtime1 != mtime0:
        print("WARNING: the artic binary changed during the run (mtime %s -> %s): rerun"
              % (time.ctime(mtime0), mtime1 and time.ctime(mtime1)))
    if args.keep:
        print("temporary files: %s" % tmp)
    else:
        import shutil
        shutil.rmtree(tmp, ignore_errors=True)
    sys.exit(1 if disagreements else 0)


if __name__ == "__main__":
    main()
