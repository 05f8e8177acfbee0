"""The ctypes mirror of `artic.TagPoseFrame.v2` (docs/ipc.md) and its service.

The one Python copy of the layout: the camera node and the example client
(`sim/python/publish_tag_poses.py`) both use it. iceoryx2's Python binding
matches a service's payload by type name, size and alignment, read from the
structures' `type_name()` and ctypes layout.
"""

import ctypes
import os

PROTOCOL_VERSION = 2
MAX_LINKS = 64
TAG_POSES = "artic/v1/tag_poses"
# The camera simulator's exact poses, for a synthetic camera to render (`artic-sim camera --truth`).
SIM_TAG_TRUTH = "artic/v1/sim/tag_truth"
TAG_VALID = 1
TAG_MISSING = 0
PREFIX_ENV = "ARTIC_IPC_PREFIX"


class TagPose(ctypes.Structure):
    _fields_ = [
        ("link", ctypes.c_uint16),
        ("valid", ctypes.c_uint8),
        ("_pad", ctypes.c_uint8 * 5),
        ("position", ctypes.c_double * 3),
        ("orientation", ctypes.c_double * 4),
    ]

    @staticmethod
    def type_name() -> str:
        return "artic.TagPose.v2"


class TagPoseFrame(ctypes.Structure):
    _fields_ = [
        ("version", ctypes.c_uint32),
        ("count", ctypes.c_uint32),
        ("sequence", ctypes.c_uint64),
        ("capture_time_ns", ctypes.c_uint64),
        ("source_id", ctypes.c_uint64),
        ("tags", TagPose * MAX_LINKS),
    ]

    @staticmethod
    def type_name() -> str:
        return "artic.TagPoseFrame.v2"


assert ctypes.sizeof(TagPose) == 64 and ctypes.alignment(TagPose) == 8
assert ctypes.sizeof(TagPoseFrame) == 32 + 64 * MAX_LINKS


def node(iox2):
    """An iceoryx2 node in artic's domain (resource prefix from ARTIC_IPC_PREFIX)."""
    config = iox2.config.default()
    config.global_cfg.prefix = iox2.FileName.new(os.environ.get(PREFIX_ENV, "iox2_"))
    return iox2.NodeBuilder.new().config(config).create(iox2.ServiceType.Ipc)


def tag_pose_service(iox2, n, name=TAG_POSES):
    """The tag-pose service `name` with artic's QoS (docs/ipc.md, "Services"), and its event service."""
    service_name = iox2.ServiceName.new(name)
    service = (
        n.service_builder(service_name)
        .publish_subscribe(TagPoseFrame)
        .history_size(1)
        .subscriber_max_buffer_size(8)
        .max_publishers(4)
        .max_subscribers(8)
        .open_or_create()
    )
    event = n.service_builder(service_name).event().open_or_create()
    return service, event
