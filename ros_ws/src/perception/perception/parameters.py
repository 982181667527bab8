"""The perception node's parameters, defined once (see navgrasp_common.core.params).

Core parameters set fields of :class:`~perception.core.config.PerceptionConfig` (whose
defaults are these parameters' defaults); the rest belong to the node.
"""
from __future__ import annotations

import dataclasses

from navgrasp_common.core.params import Param, ParamTable

from .core.config import PerceptionConfig
from .core.segmentation import CUBE_COLOR_NAMES, TABLE_COLOR, TARGET_COLOR, HsvRange

NODE_NAME = "perception"
COLORS = (TARGET_COLOR, *CUBE_COLOR_NAMES, TABLE_COLOR)


def _hsv_param(color: str) -> Param:
    def get(cfg: PerceptionConfig):
        return list(dataclasses.astuple(cfg.pipeline.segmentation.by_name(color).hsv))

    def set_(cfg: PerceptionConfig, box) -> PerceptionConfig:
        if len(box) != 6:
            raise ValueError(f"parameter hsv_{color} needs 6 values, got {list(box)}")
        seg = cfg.pipeline.segmentation
        classes = tuple(dataclasses.replace(c, hsv=HsvRange(*map(int, box))) if c.name == color else c
                        for c in seg.classes)
        pipeline = dataclasses.replace(cfg.pipeline, segmentation=dataclasses.replace(seg, classes=classes))
        return dataclasses.replace(cfg, pipeline=pipeline)

    return Param(f"hsv_{color}", f"HSV box of '{color}' [h_min, h_max, s_min, s_max, v_min, v_max] "
                 "(OpenCV units: hue 0..179, h_min > h_max wraps through 0).", get=get, set=set_)


def _both_tracks(name: str):
    """get/set of a TrackParams field shared by the target and the cube tracks."""
    def get(cfg: PerceptionConfig):
        value = getattr(cfg.scene.target, name)
        return 0.0 if value is None else value

    def set_(cfg: PerceptionConfig, value) -> PerceptionConfig:
        if name == "gate_chi2":
            value = float(value) if value > 0 else None
        else:
            value = int(value)
        scene = dataclasses.replace(cfg.scene, target=dataclasses.replace(cfg.scene.target, **{name: value}),
                                    cube=dataclasses.replace(cfg.scene.cube, **{name: value}))
        return dataclasses.replace(cfg, scene=scene)

    return get, set_


_gate_get, _gate_set = _both_tracks("gate_chi2")
_reinit_get, _reinit_set = _both_tracks("reinit_after")

PARAMS = ParamTable(NODE_NAME, [
    Param("base_frame", "The robot's base frame: /localization/pose gives map -> this frame.",
          default="base_link"),
    Param("use_robot_description", "Take the camera mounting from /robot_description (fixed joints from "
          "base_frame to the images' frame); until it arrives, and when false, use camera_mount_xyz/rpy.",
          default=True),
    Param("camera_mount_xyz", "Optical frame position in base_frame [x, y, z]; as in the URDF (camera "
          "link at (0.07, 0, 1.0) pitched 0.2 rad down).", "m", default=[0.07, 0.0, 1.0]),
    Param("camera_mount_rpy", "Optical frame orientation in base_frame [roll, pitch, yaw] (URDF "
          "convention); as in the URDF (optical: z forward, x right, y down).", "rad",
          default=[-1.7707963267948966, 0.0, -1.5707963267948966]),
    Param("min_depth_m", "Nearer depth is ignored.", "m", field="pipeline.min_depth_m"),
    Param("max_depth_m", "Farther depth is ignored.", "m", field="pipeline.max_depth_m"),
    Param("table_max_points", "Table pixels back-projected for the plane fit (random subset beyond).",
          field="pipeline.table_max_points"),
    Param("table_height_range_m", "A table plane outside [min, max] height is dropped.", "m",
          field="pipeline.table_height_range_m"),
    Param("plane_iterations", "RANSAC hypotheses for the table plane.", field="pipeline.plane.iterations"),
    Param("plane_inlier_threshold_m", "Point-to-plane distance counted as an inlier.", "m",
          field="pipeline.plane.inlier_threshold_m"),
    Param("plane_max_tilt_deg", "The table plane's normal must be within this of vertical.", "deg",
          field="pipeline.plane.max_tilt_deg"),
    Param("seed", "Seed of the per-frame random generator (RANSAC, point subsets): a frame always "
          "gives the same answer.", field="pipeline.plane.seed"),
    Param("target_radius_m", "Known radius of the target cylinder.", "m", field="pipeline.target.radius_m"),
    Param("target_height_m", "Known height of the target cylinder.", "m", field="pipeline.target.height_m"),
    Param("target_max_width_m", "Gate: a red blob's silhouette at most this wide.", "m",
          field="pipeline.target.max_width_m"),
    Param("target_max_tall_m", "Gate: a red blob's silhouette at most this tall.", "m",
          field="pipeline.target.max_tall_m"),
    Param("target_min_on_table_ratio", "Gate: this fraction of a red blob's points must lie on the "
          "table plane's slab.", field="pipeline.target.min_on_table_ratio"),
    Param("cube_size_m", "Known edge length of the cubes.", "m", field="pipeline.cube.size_m"),
    Param("cube_min_pixels", "Gate: pixels a cube-coloured blob needs.", field="pipeline.cube.min_pixels"),
    Param("cube_max_range_m", "Cubes farther than this from the camera are not reported: depth noise "
          "grows with range squared.", "m", field="pipeline.cube.max_range_m"),
    Param("cube_min_silhouette_iou", "Gate: the fitted cube drawn into the image must overlap its blob "
          "at least this well (intersection over union, 0..1); a cube partly hidden behind a nearer one "
          "does not.", field="pipeline.cube.min_silhouette_iou"),
    Param("min_target_confidence", "Target detections below this confidence (0..1) are not fused.",
          field="scene.min_target_confidence"),
    Param("target_process_noise_m", "Target track: std dev of its random walk per update.", "m",
          field="scene.target.process_noise_m"),
    Param("cube_process_noise_m", "Cube tracks: std dev of the random walk per update.", "m",
          field="scene.cube.process_noise_m"),
    Param("gate_chi2", "Mahalanobis^2 gate of the tracks (0: the 99 % chi-square quantile).",
          get=_gate_get, set=_gate_set),
    Param("reinit_after", "A track restarts after this many consistent detections outside its gate "
          "(the object was moved).", get=_reinit_get, set=_reinit_set),
    Param("max_pose_gap_s", "A frame between two poses further apart than this is dropped.", "s",
          field="sync.max_pose_gap_s"),
    Param("max_pending_frames", "Frames waiting for their pose; older ones are dropped.",
          field="sync.max_pending_frames"),
    Param("late_tolerance_s", "An input this much older than the newest means time went back (bag "
          "loop): the node forgets its frames, poses and scene map; once /clock is heard only /clock "
          "going back does.", "s", field="sync.late_tolerance_s"),
    Param("max_stamp_offset_s", "Inputs stamped further than this from the latest /clock are dropped "
          "with a warning (a stray stamp never resets the scene; /clock going back does). 0: no check.",
          "s", default=5.0),
    Param("lockstep", "Take part in the sim bridge's lockstep barrier as node 'perception'.", default=True),
    Param("lockstep_join_settle_s", "Wall time the inputs must stay matched before joining the lockstep.",
          "s", default=0.2),
    Param("reliable_inputs", "Subscribe to the images with reliable QoS (lockstep determinism needs "
          "every frame); false: sensor-data QoS (best effort).", default=True),
    Param("marker_lifetime_s", "Lifetime of the detection markers (0: until replaced).", "s", default=0.0),
    Param("warn_throttle_s", "Wall seconds between repeats of the same warning.", "s", default=2.0),
    *(_hsv_param(c) for c in COLORS),
], PerceptionConfig)

PARAMETER_TABLES = (PARAMS,)
