"""An outsider's camera node for artic, written from docs/ipc.md only.

Written on 2026-12-17 by a helper that read only docs/ipc.md, README.md,
docs/camera.md and config/ (no source code), to find what the page leaves out
(its findings are in docs/ipc.md since). Kept as it was written, but for
`--exit-at-goal` (added for the test `tests/tests/outsider_client.rs`).

Publishes artic.TagPoseFrame.v2 on artic/v1/tag_poses at 30 Hz for the 5-link
object (config/objects/5-link.toml) in the Baxter cell, starting at the Figure 4
configuration; follows the arm's executed motions from arm_command +
arm_feedback; prints supervisor_status changes; plays a person once.
"""

import argparse
import ctypes as C
import math
import os
import random
import sys
import time

import iceoryx2 as iox2

# ---------------------------------------------------------------- payloads


class TagPose(C.Structure):
    _fields_ = [
        ("link", C.c_uint16),
        ("valid", C.c_uint8),
        ("_pad", C.c_uint8 * 5),
        ("position", C.c_double * 3),
        ("orientation", C.c_double * 4),
    ]

    @staticmethod
    def type_name():
        return "artic.TagPose.v2"


class TagPoseFrame(C.Structure):
    _fields_ = [
        ("version", C.c_uint32),
        ("count", C.c_uint32),
        ("sequence", C.c_uint64),
        ("capture_time_ns", C.c_uint64),
        ("source_id", C.c_uint64),
        ("tags", TagPose * 64),
    ]

    @staticmethod
    def type_name():
        return "artic.TagPoseFrame.v2"


class ActionRecord(C.Structure):
    _fields_ = [
        ("step", C.c_uint16),
        ("link", C.c_uint16),
        ("hold", C.c_uint16),
        ("side", C.c_uint8),
        ("has_execution", C.c_uint8),
        ("from_mdeg", C.c_uint32),
        ("to_mdeg", C.c_uint32),
        ("arm_hold", C.c_uint8),
        ("arm_turn", C.c_uint8),
        ("steps", C.c_uint16),
        ("turn_mdeg", C.c_int32),
        ("grasp_hold", C.c_double * 2),
        ("grasp_turn", C.c_double * 2),
        ("pivot", C.c_double * 2),
    ]


class ArmCommand(C.Structure):
    _fields_ = [
        ("version", C.c_uint32),
        ("kind", C.c_uint8),
        ("_pad", C.c_uint8 * 3),
        ("command_id", C.c_uint64),
        ("plan_id", C.c_uint64),
        ("issued_ns", C.c_uint64),
        ("timeout_ms", C.c_uint32),
        ("_pad1", C.c_uint32),
        ("action", ActionRecord),
    ]

    @staticmethod
    def type_name():
        return "artic.ArmCommand.v2"


class ArmFeedback(C.Structure):
    _fields_ = [
        ("version", C.c_uint32),
        ("state", C.c_uint8),
        ("code", C.c_uint8),
        ("_pad", C.c_uint8 * 2),
        ("command_id", C.c_uint64),
        ("time_ns", C.c_uint64),
        ("progress", C.c_double),
        ("achieved_deg", C.c_double),
        ("reason_len", C.c_uint32),
        ("_pad1", C.c_uint32),
        ("reason", C.c_uint8 * 120),
    ]

    @staticmethod
    def type_name():
        return "artic.ArmFeedback.v2"


class SimObjectMotion(C.Structure):
    _fields_ = [
        ("version", C.c_uint32),
        ("link", C.c_uint16),
        ("side", C.c_uint8),
        ("_pad", C.c_uint8),
        ("command_id", C.c_uint64),
        ("delta_deg", C.c_double),
    ]

    @staticmethod
    def type_name():
        return "artic.SimObjectMotion.v2"


class SupervisorStatus(C.Structure):
    _fields_ = [
        ("version", C.c_uint32),
        ("state", C.c_uint8),
        ("_pad", C.c_uint8 * 3),
        ("episode", C.c_uint64),
        ("plan_id", C.c_uint64),
        ("step", C.c_uint32),
        ("steps", C.c_uint32),
        ("replans", C.c_uint64),
        ("frames_accepted", C.c_uint64),
        ("frames_dropped", C.c_uint64),
        ("time_ns", C.c_uint64),
        ("links", C.c_uint16),
        ("_pad1", C.c_uint8 * 6),
        ("config_mdeg", C.c_uint32 * 64),
        ("cause_len", C.c_uint32),
        ("_pad2", C.c_uint32),
        ("last_replan_cause", C.c_uint8 * 120),
        ("plans", C.c_uint64),
        ("actions_confirmed", C.c_uint64),
        ("plan_failures", C.c_uint64),
        ("plans_rejected", C.c_uint64),
        ("commands_blocked", C.c_uint64),
        ("commands_stopped", C.c_uint64),
        ("arm_failures", C.c_uint64),
        ("fault", C.c_uint8),
        ("plan_ready", C.c_uint8),
        ("_pad3", C.c_uint8 * 6),
        ("frames_unusable", C.c_uint64),
        ("frames_superseded", C.c_uint64),
        ("feedback_dropped", C.c_uint64),
        ("frames_dropped_by", C.c_uint64 * 16),
    ]

    @staticmethod
    def type_name():
        return "artic.SupervisorStatus.v4"


for t, size in [(TagPose, 64), (TagPoseFrame, 4128), (ActionRecord, 72), (ArmCommand, 112),
                (ArmFeedback, 168), (SimObjectMotion, 24), (SupervisorStatus, 672)]:
    assert C.sizeof(t) == size, (t.__name__, C.sizeof(t), size)
    assert C.alignment(t) == 8 or t is TagPose, (t.__name__, C.alignment(t))

# ---------------------------------------------------------------- the world

LENGTHS = [0.20, 0.20, 0.20, 0.20, 0.20]     # config/objects/5-link.toml
THICKNESS = 0.03
BASE = (0.70, 0.30)                           # config/cells/baxter.toml object_base
START_DEG = [90, 180, 180, 270, 270]          # config/kb/figure4.lp hasAngle(_,_,0)
TABLE_MIN, TABLE_MAX = (0.10, -0.80), (1.10, 0.80)
N = len(LENGTHS)


def log(*a):
    print(f"[{time.monotonic():10.3f}] client:", *a, flush=True)


class World:
    """Joint points p[0..n] and absolute link angles (degrees)."""

    def __init__(self):
        self.ang = [float(a) for a in START_DEG]
        self.p = [BASE]
        for i in range(N):
            self.p.append(self._next(self.p[-1], self.ang[i], LENGTHS[i]))

    @staticmethod
    def _next(p, a, L):
        return (p[0] + L * math.cos(math.radians(a)), p[1] + L * math.sin(math.radians(a)))

    def rotate(self, link, side, delta, pivot=None):
        """Turn links link..n (side 0) or 1..link (side 1) by delta degrees about
        the joint between the turned and the held part."""
        if side == 0:
            idx_links = range(link - 1, N)          # 0-based link indices
            idx_joints = range(link - 1, N + 1)     # p[link-1] is the pivot
            piv = self.p[link - 1]
        else:
            idx_links = range(0, link)
            idx_joints = range(0, link + 1)         # p[link] is the pivot
            piv = self.p[link]
        c, s = math.cos(math.radians(delta)), math.sin(math.radians(delta))
        for j in idx_joints:
            x, y = self.p[j][0] - piv[0], self.p[j][1] - piv[1]
            self.p[j] = (piv[0] + c * x - s * y, piv[1] + s * x + c * y)
        for i in idx_links:
            self.ang[i] = (self.ang[i] + delta) % 360.0
        return piv

    def copy(self):
        w = World.__new__(World)
        w.ang = list(self.ang)
        w.p = list(self.p)
        return w

    def plausible(self):
        """On the table and no two non-adjacent links closer than a thickness."""
        for q in self.p:
            if not (TABLE_MIN[0] + 0.01 <= q[0] <= TABLE_MAX[0] - 0.01 and TABLE_MIN[1] + 0.01 <= q[1] <= TABLE_MAX[1] - 0.01):
                return False
        for i in range(N):
            for j in range(i + 2, N):
                if seg_dist(self.p[i], self.p[i + 1], self.p[j], self.p[j + 1]) < 2 * THICKNESS:
                    return False
        return True

    def cfg(self):
        return " ".join(f"{a:.1f}" for a in self.ang)


def seg_dist(a, b, c, d):
    def pd(p, q, r):
        qx, qy = r[0] - q[0], r[1] - q[1]
        L2 = qx * qx + qy * qy
        t = 0.0 if L2 == 0 else max(0.0, min(1.0, ((p[0] - q[0]) * qx + (p[1] - q[1]) * qy) / L2))
        return math.hypot(p[0] - q[0] - t * qx, p[1] - q[1] - t * qy)
    return min(pd(a, c, d), pd(b, c, d), pd(c, a, b), pd(d, a, b))


# ---------------------------------------------------------------- main

STATE_NAMES = {}   # docs/supervisor.md has them; not an allowed source here


def reason(buf, n):
    return bytes(buf[: min(n, 120)]).decode("utf-8", "replace")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--seconds", type=float, default=60)
    ap.add_argument("--rate-hz", type=float, default=30.0)
    ap.add_argument("--person", default="during:2", help="during:K (when the K-th EXECUTE is accepted), after:K (K-th SUCCEEDED), none")
    ap.add_argument("--person-link", type=int, default=5)
    ap.add_argument("--person-deg", type=float, default=90.0, help="sign chosen to keep the object plausible")
    ap.add_argument("--person-ms", type=float, default=400.0, help="how long the person's turn takes")
    ap.add_argument("--noise-m", type=float, default=0.0)
    ap.add_argument("--noise-deg", type=float, default=0.0)
    ap.add_argument("--source-id", type=int, default=7)
    ap.add_argument("--follow", default="feedback", choices=["feedback", "motion"],
                    help="follow the arm from arm_feedback.achieved_deg or sim/object_motion")
    ap.add_argument("--exit-at-goal", action="store_true",
                    help="exit 0 once articd is at its goal after the person's move with a replan; 1 if not within --seconds")
    args = ap.parse_args()

    prefix = os.environ.get("ARTIC_IPC_PREFIX", "iox2_")
    cfg = iox2.config.default()
    cfg.global_cfg.prefix = iox2.FileName.new(prefix)
    node = iox2.NodeBuilder.new().config(cfg).create(iox2.ServiceType.Ipc)
    log("node created, prefix", prefix)

    def pubsub(name, t, hist, buf, pubs, subs):
        return (node.service_builder(iox2.ServiceName.new(name))
                .publish_subscribe(t)
                .history_size(hist).subscriber_max_buffer_size(buf)
                .max_publishers(pubs).max_subscribers(subs)
                .open_or_create())

    def event(name):
        return node.service_builder(iox2.ServiceName.new(name)).event().open_or_create()

    tp = pubsub("artic/v1/tag_poses", TagPoseFrame, 1, 8, 4, 8)
    pub = tp.publisher_builder().create()
    tp_notifier = event("artic/v1/tag_poses").notifier_builder().create()

    sst = pubsub("artic/v1/supervisor_status", SupervisorStatus, 1, 4, 1, 16)
    st_sub = sst.subscriber_builder().create()
    st_listener = event("artic/v1/supervisor_status").listener_builder().create()

    cmd = pubsub("artic/v1/arm_command", ArmCommand, 0, 16, 2, 4)
    cmd_sub = cmd.subscriber_builder().create()
    cmd_listener = event("artic/v1/arm_command").listener_builder().create()

    fb = pubsub("artic/v1/arm_feedback", ArmFeedback, 0, 64, 2, 4)
    fb_sub = fb.subscriber_builder().create()
    fb_listener = event("artic/v1/arm_feedback").listener_builder().create()

    om = pubsub("artic/v1/sim/object_motion", SimObjectMotion, 0, 256, 2, 4)
    om_sub = om.subscriber_builder().create()
    log("services open")

    ws = iox2.WaitSetBuilder.new().create(iox2.ServiceType.Ipc)
    guards = [ws.attach_notification(l) for l in (st_listener, cmd_listener, fb_listener)]

    world = World()
    log("start configuration", world.cfg(), "joints", [(round(x, 3), round(y, 3)) for x, y in world.p])
    commands = {}          # command_id -> ArmCommand copy
    applied = {}           # command_id -> degrees applied so far (feedback following)
    applied_motion = {}    # command_id -> degrees from sim/object_motion (cross-check)
    executes_accepted = 0
    succeeded = 0
    person = None          # dict(link, side, total, done, t0, dur)
    person_done = False
    last_status = None
    seq = 0
    period_ns = int(1e9 / args.rate_hz)
    next_frame = time.monotonic_ns()
    t_end = time.monotonic() + args.seconds
    rng = random.Random(1)
    goal_count = [0]

    def maybe_start_person(trigger):
        nonlocal person
        if person is not None or person_done or args.person == "none":
            return
        kind, k = args.person.split(":")
        if kind != trigger[0] or int(k) != trigger[1]:
            return
        link = args.person_link
        for sign in (1, -1):
            w = world.copy()
            w.rotate(link, 0, sign * args.person_deg)
            if w.plausible():
                break
        else:
            log("PERSON: no plausible turn of link", link, "; skipping")
            return
        person = dict(link=link, total=sign * args.person_deg, done=0.0, t0=time.monotonic(), dur=args.person_ms / 1000)
        log(f"PERSON: starts turning link {link} by {sign * args.person_deg:+.1f} deg about joint {link - 1} (forward) over {args.person_ms:.0f} ms; from", world.cfg())

    while time.monotonic() < t_end:
        now_ns = time.monotonic_ns()
        timeout_ns = max(0, next_frame - now_ns)
        res = ws.wait_and_process_with_timeout(iox2.Duration.from_nanos(timeout_ns))
        if isinstance(res, tuple) and len(res) == 2 and res[1] in (iox2.WaitSetRunResult.TerminationRequest, iox2.WaitSetRunResult.Interrupt):
            log("signal: stopping")
            break
        for l in (st_listener, cmd_listener, fb_listener):
            l.try_wait()

        # ---- arm commands
        while True:
            s = cmd_sub.receive()
            if s is None:
                break
            c = ArmCommand.from_buffer_copy(s.payload().contents)
            del s
            a = c.action
            commands[c.command_id] = c
            kname = {1: "EXECUTE", 2: "STOP", 3: "HOLD", 4: "RESUME"}.get(c.kind, c.kind)
            log(f"arm_command {kname} id={c.command_id} plan={c.plan_id} step={a.step} link={a.link} hold={a.hold} side={a.side} "
                f"from={a.from_mdeg} to={a.to_mdeg} steps={a.steps} turn_mdeg={a.turn_mdeg} pivot=({a.pivot[0]:.4f},{a.pivot[1]:.4f}) timeout_ms={c.timeout_ms}")

        # ---- arm feedback: apply achieved rotation to the world
        while True:
            s = fb_sub.receive()
            if s is None:
                break
            f = ArmFeedback.from_buffer_copy(s.payload().contents)
            del s
            c = commands.get(f.command_id)
            if f.state != 2:
                log(f"arm_feedback state={ {1:'ACCEPTED',2:'PROGRESS',3:'SUCCEEDED',4:'FAILED'}.get(f.state, f.state)} code={f.code} "
                    f"id={f.command_id} progress={f.progress:.3f} achieved={f.achieved_deg:.3f} reason={reason(f.reason, f.reason_len)!r}")
            if c is None:
                if f.state != 2:
                    log("  (feedback for a command I never saw)")
                continue
            if f.state == 1 and c.kind == 1:
                executes_accepted += 1
                maybe_start_person(("during", executes_accepted))
            if args.follow == "feedback":
                d = f.achieved_deg - applied.get(f.command_id, 0.0)
                if abs(d) > 1e-9:
                    a = c.action
                    piv = world.rotate(a.link, a.side, d)
                    applied[f.command_id] = f.achieved_deg
                    if abs(piv[0] - a.pivot[0]) > 1e-3 or abs(piv[1] - a.pivot[1]) > 1e-3:
                        log(f"  pivot mismatch: mine ({piv[0]:.4f},{piv[1]:.4f}) command ({a.pivot[0]:.4f},{a.pivot[1]:.4f})")
            if f.state in (3, 4):
                log(f"  world after command {f.command_id}: {world.cfg()} (applied {applied.get(f.command_id, 0.0):.3f}, object_motion sum {applied_motion.get(f.command_id, 0.0):.3f})")
            if f.state == 3:
                succeeded += 1
                maybe_start_person(("after", succeeded))

        # ---- sim object motion (cross-check or follow)
        while True:
            s = om_sub.receive()
            if s is None:
                break
            m = SimObjectMotion.from_buffer_copy(s.payload().contents)
            del s
            applied_motion[m.command_id] = applied_motion.get(m.command_id, 0.0) + m.delta_deg
            if args.follow == "motion":
                world.rotate(m.link, m.side, m.delta_deg)

        # ---- supervisor status
        while True:
            s = st_sub.receive()
            if s is None:
                break
            st = SupervisorStatus.from_buffer_copy(s.payload().contents)
            del s
            if st.version != 2:
                log("status with version", st.version)
                continue
            cfgs = ",".join(f"{st.config_mdeg[i] / 1000:g}" for i in range(min(st.links, 64)))
            key = (st.state, st.plan_id, st.plan_ready, st.step, st.steps, cfgs, st.replans,
                   reason(st.last_replan_cause, st.cause_len), st.fault, st.episode)
            if key != last_status:
                last_status = key
                if st.state == 7:
                    goal_count[0] += 1
                    maybe_start_person(("goal", goal_count[0]))
                    if args.exit_at_goal and person_done and st.replans >= 1:
                        log("goal reached after the person's move, replans", st.replans, "config", cfgs)
                        return 0
                log(f"STATUS state={st.state} ep={st.episode} plan_id={st.plan_id} plan_ready={st.plan_ready} step={st.step}/{st.steps} "
                    f"config=[{cfgs}] replans={st.replans} cause={key[7]!r} fault={st.fault} plans={st.plans} confirmed={st.actions_confirmed} "
                    f"stopped={st.commands_stopped} blocked={st.commands_blocked} arm_failures={st.arm_failures} plan_failures={st.plan_failures} "
                    f"accepted={st.frames_accepted} dropped={st.frames_dropped}")

        # ---- the person's turn (animated)
        if person is not None:
            frac = min(1.0, (time.monotonic() - person["t0"]) / person["dur"])
            target = person["total"] * frac
            d = target - person["done"]
            if abs(d) > 1e-9:
                world.rotate(person["link"], 0, d)
                person["done"] = target
            if frac >= 1.0:
                log("PERSON: done; now", world.cfg())
                person = None
                person_done = True

        # ---- a frame
        now_ns = time.monotonic_ns()
        if now_ns >= next_frame:
            next_frame += period_ns
            if next_frame < now_ns:
                next_frame = now_ns + period_ns
            capture = time.monotonic_ns()       # the "image" is the world as it is now
            seq += 1
            sample = pub.loan_uninit()
            fr = sample.payload().contents
            C.memset(C.addressof(fr), 0, C.sizeof(TagPoseFrame))
            fr.version = 2
            fr.count = N
            fr.sequence = seq
            fr.capture_time_ns = capture
            fr.source_id = args.source_id
            for i in range(N):
                t = fr.tags[i]
                t.link = i + 1
                t.valid = 1
                a = world.ang[i] + (rng.gauss(0, args.noise_deg) if args.noise_deg else 0.0)
                cx = (world.p[i][0] + world.p[i + 1][0]) / 2 + (rng.gauss(0, args.noise_m) if args.noise_m else 0.0)
                cy = (world.p[i][1] + world.p[i + 1][1]) / 2 + (rng.gauss(0, args.noise_m) if args.noise_m else 0.0)
                t.position[0], t.position[1], t.position[2] = cx, cy, THICKNESS / 2
                h = math.radians(a) / 2
                t.orientation[0], t.orientation[1], t.orientation[2], t.orientation[3] = 0.0, 0.0, math.sin(h), math.cos(h)
            sample.assume_init().send()
            tp_notifier.notify()
            if seq % 300 == 1:
                log(f"frame {seq} published, world {world.cfg()}")
    log("done after", seq, "frames")
    return 1 if args.exit_at_goal else 0


if __name__ == "__main__":
    sys.exit(main())
