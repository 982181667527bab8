"""One camera frame in, target / cubes / table plane out (ROS-free).

``process_frame(rgb, depth, intrinsics, T_map_camera, params)``:

1. validate the input (structural errors raise :class:`InvalidInputError`; a depth image
   with no usable pixel returns an empty :class:`FrameResult` whose ``reason`` says so);
2. segment colours in HSV (:mod:`segmentation`);
3. table plane: RANSAC (:mod:`plane`) on the back-projected points of the *table-coloured*
   pixels, in map; the tilt gate keeps the legs and the top's edge face out;
4. target: each red blob's points -> gates (on the table plane, silhouette size) ->
   known-size cylinder fit (:mod:`target`); the most confident survivor wins;
5. cubes: per cube colour, the largest blob (plus nearby blobs of that colour) -> gates
   -> known-size cube fit (:mod:`cubes`).

``T_map_camera`` maps the camera *optical* frame (z forward, x right, y down) to map.
Each call seeds its own Generator from ``params.plane.seed``, so a frame always gives
the same answer.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Dict, List, Optional

import cv2
import numpy as np

from .cubes import (CubeDetection, CubeParams, CubeRejection, estimate_cube, merge_color_blobs,
                    silhouette_iou, touches_bottom_edge, touches_side_edge)
from .errors import InvalidInputError
from .geometry import (CameraIntrinsics, backproject_pixels, transform_points, valid_depth,
                       validate_transform)
from .plane import Plane, PlaneParams, fit_plane_ransac
from .segmentation import (CUBE_COLOR_NAMES, TABLE_COLOR, TARGET_COLOR, Blob, SegmentationParams,
                           segment)
from .target import (TargetDetection, TargetParams, TargetRejection, best_target,
                     estimate_target)


@dataclass(frozen=True)
class PipelineParams:
    segmentation: SegmentationParams = field(default_factory=SegmentationParams)
    plane: PlaneParams = field(default_factory=PlaneParams)
    target: TargetParams = field(default_factory=TargetParams)
    cube: CubeParams = field(default_factory=CubeParams)
    min_depth_m: float = 0.25  # nearer depth is ignored (m); the renderer's near plane
    max_depth_m: float = 5.0  # farther depth is ignored (m): its noise exceeds 0.4 m there
    table_max_points: int = 1500  # table pixels back-projected for the plane (random subset)
    table_height_range_m: tuple = (0.3, 1.5)  # a table plane outside this height is dropped (m)
    refine_target: bool = True  # False reports the raw centroid (comparison only)


@dataclass
class FrameResult:
    """What one frame shows.

    ``target``: the detection or None; ``target_rejections``: why other red blobs were
    not taken; ``cubes``: one detection per cube colour seen; ``cube_rejections``;
    ``table``: the table plane in map or None; ``blobs``: the segmentation (colour ->
    blobs); ``reason``: empty when the frame was processed, else why it could not be
    (the other fields are then empty); ``timings``: seconds per stage.
    """
    target: Optional[TargetDetection] = None
    target_rejections: List[TargetRejection] = field(default_factory=list)
    cubes: List[CubeDetection] = field(default_factory=list)
    cube_rejections: List[CubeRejection] = field(default_factory=list)
    table: Optional[Plane] = None
    blobs: Dict[str, List[Blob]] = field(default_factory=dict)
    reason: str = ""
    timings: Dict[str, float] = field(default_factory=dict)


def validate_inputs(rgb: np.ndarray, depth: np.ndarray, intrinsics: CameraIntrinsics,
                    T_map_camera: np.ndarray) -> np.ndarray:
    """Raise :class:`InvalidInputError` unless rgb is (H, W, 3) uint8, depth (H, W) float
    of the same size, the intrinsics match that size, and the transform is rigid; returns
    the transform as a float64 4x4."""
    if not isinstance(rgb, np.ndarray) or rgb.dtype != np.uint8 or rgb.ndim != 3 or rgb.shape[2] != 3:
        raise InvalidInputError(f"rgb must be an (H, W, 3) uint8 array, got "
                                f"{getattr(rgb, 'shape', None)} {getattr(rgb, 'dtype', type(rgb))}")
    if (not isinstance(depth, np.ndarray) or depth.ndim != 2
            or depth.dtype not in (np.float32, np.float64)):
        raise InvalidInputError(f"depth must be an (H, W) float32/float64 array in metres, got "
                                f"{getattr(depth, 'shape', None)} {getattr(depth, 'dtype', type(depth))}")
    if depth.shape != rgb.shape[:2]:
        raise InvalidInputError(f"depth size {depth.shape} differs from rgb size {rgb.shape[:2]}")
    if not isinstance(intrinsics, CameraIntrinsics):
        raise InvalidInputError("intrinsics must be a CameraIntrinsics")
    intrinsics.validate()
    if (intrinsics.height, intrinsics.width) != depth.shape:
        raise InvalidInputError(f"intrinsics are for {intrinsics.width}x{intrinsics.height}, "
                                f"images are {depth.shape[1]}x{depth.shape[0]}")
    return validate_transform(T_map_camera)


def _points_of(blobs: List[Blob], usable: np.ndarray, depth: np.ndarray, intr: CameraIntrinsics,
               T: np.ndarray, max_points: Optional[int] = None,
               rng: Optional[np.random.Generator] = None):
    """Map-frame points (N, 3) and pixels (N, 2) of the blobs' pixels with usable depth."""
    rows, cols = [], []
    for b in blobs:
        x, y, w, h = b.bbox
        r, c = np.nonzero(b.mask[y:y + h, x:x + w] & usable[y:y + h, x:x + w])
        rows.append(r + y)
        cols.append(c + x)
    rows = np.concatenate(rows) if rows else np.zeros(0, int)
    cols = np.concatenate(cols) if cols else np.zeros(0, int)
    pts, pix = backproject_pixels(depth, rows, cols, intr, max_points, rng)
    return transform_points(T, pts), pix


def fit_table(blobs: List[Blob], usable: np.ndarray, depth: np.ndarray, intr: CameraIntrinsics,
              T: np.ndarray, params: PipelineParams, rng: np.random.Generator) -> Optional[Plane]:
    """Table plane from the table-coloured blobs, or None (too few points, no
    near-horizontal plane, or height outside ``table_height_range_m``)."""
    if not blobs:
        return None
    pts, _ = _points_of(blobs, usable, depth, intr, T, params.table_max_points, rng)
    plane = fit_plane_ransac(pts, params.plane, rng)
    if plane is None:
        return None
    height = plane.height
    lo, hi = params.table_height_range_m
    return plane if lo <= height <= hi else None


def process_frame(rgb: np.ndarray, depth: np.ndarray, intrinsics: CameraIntrinsics,
                  T_map_camera: np.ndarray, params: Optional[PipelineParams] = None) -> FrameResult:
    """Detect the target, the cubes and the table plane in one RGB-D frame (see module doc).

    Raises :class:`InvalidInputError` for malformed input; returns a result with a
    non-empty ``reason`` (and nothing detected) when the depth holds no usable pixel.
    """
    params = params or PipelineParams()
    t0 = time.perf_counter()
    T = validate_inputs(rgb, depth, intrinsics, T_map_camera)
    timings: Dict[str, float] = {}
    usable = valid_depth(depth, params.min_depth_m, params.max_depth_m)
    if not usable.any():
        return FrameResult(reason="no usable depth (all NaN, inf or out of range)",
                           timings={"total": time.perf_counter() - t0})
    rng = np.random.default_rng(params.plane.seed)
    origin = T[:3, 3]
    t = time.perf_counter()
    blobs = segment(rgb, params.segmentation)
    timings["segmentation"] = time.perf_counter() - t
    result = FrameResult(blobs=blobs)

    t = time.perf_counter()
    result.table = fit_table(blobs.get(TABLE_COLOR, []), usable, depth, intrinsics, T,
                             params, rng)
    timings["plane"] = time.perf_counter() - t

    t = time.perf_counter()
    candidates = []
    for i, blob in enumerate(blobs.get(TARGET_COLOR, [])):
        pts, pix = _points_of([blob], usable, depth, intrinsics, T)
        cand = estimate_target(pts, pix, blob.pixel_count, origin, result.table,
                               intrinsics, params.target, rng,
                               refine=params.refine_target)
        cand.blob_index = i
        candidates.append(cand)
    result.target = best_target(candidates)
    result.target_rejections = [c for c in candidates if isinstance(c, TargetRejection)]
    timings["target"] = time.perf_counter() - t

    t = time.perf_counter()
    for color in CUBE_COLOR_NAMES:
        cblobs = blobs.get(color, [])
        if not cblobs:
            continue
        per_blob = [_points_of([b], usable, depth, intrinsics, T)[0] for b in cblobs]
        pts, count, used = merge_color_blobs(cblobs, per_blob, params.cube)
        margin = params.cube.edge_margin_px
        mask = np.logical_or.reduce([b.mask for b in used]) if used else None
        det = estimate_cube(color, pts, count, origin, params.cube, rng,
                            cut_by_edge=any(touches_side_edge(b, intrinsics.width, margin) for b in used),
                            cut_at_bottom=any(touches_bottom_edge(b, intrinsics.height, margin) for b in used),
                            silhouette=None if mask is None else
                            (lambda theta, m=mask: silhouette_iou(theta, m, T, intrinsics, params.cube)))
        if isinstance(det, CubeDetection):
            result.cubes.append(det)
        else:
            result.cube_rejections.append(det)
    timings["cubes"] = time.perf_counter() - t
    timings["total"] = time.perf_counter() - t0
    result.timings = timings
    return result


# drawing colours (rgb) for the debug image
_DRAW_RGB = {"red": (255, 255, 255), "blue": (0, 255, 255), "pink": (255, 255, 0),
             "orange": (0, 255, 0), "yellow": (255, 0, 255), "black": (255, 255, 255),
             "brown": (255, 255, 0)}
_FONT = cv2.FONT_HERSHEY_SIMPLEX
_FONT_SCALE = 0.35  # of the Hershey font's base height
_LABEL_OFFSET_PX = 3  # label baseline above a blob's box (px)


def annotate(rgb: np.ndarray, result: FrameResult) -> np.ndarray:
    """A copy of ``rgb`` (H, W, 3) uint8 with blob contours and labels drawn on it: the
    target's map position and confidence, each cube's colour and position, the table
    plane's height; rejected red blobs are labelled with their rejection reason."""
    img = np.ascontiguousarray(rgb.copy())
    for color, blobs in result.blobs.items():
        for blob in blobs:
            if blob.contour.size:
                cv2.drawContours(img, [blob.contour], -1, _DRAW_RGB.get(color, (255, 255, 255)), 1)

    def label(text: str, bbox, rgb_col):
        x, y = bbox[0], max(bbox[1] - _LABEL_OFFSET_PX, 8)
        cv2.putText(img, text, (x, y), _FONT, _FONT_SCALE, (0, 0, 0), 3, cv2.LINE_AA)  # outline
        cv2.putText(img, text, (x, y), _FONT, _FONT_SCALE, rgb_col, 1, cv2.LINE_AA)

    red = result.blobs.get(TARGET_COLOR, [])
    if result.target is not None and 0 <= result.target.blob_index < len(red):
        p = result.target.position
        label(f"target {p[0]:.2f},{p[1]:.2f},{p[2]:.2f} c={result.target.confidence:.2f}",
              red[result.target.blob_index].bbox, (255, 255, 255))
    for rej in result.target_rejections:
        if 0 <= rej.blob_index < len(red):
            label(f"x {rej.reason}", red[rej.blob_index].bbox, (255, 200, 200))
    for det in result.cubes:
        blobs = result.blobs.get(det.color, [])
        if blobs:
            label(f"{det.color} {det.position[0]:.2f},{det.position[1]:.2f}", blobs[0].bbox,
                  _DRAW_RGB.get(det.color, (255, 255, 255)))
    if result.table is not None:
        label(f"table z={result.table.height:.3f}", (2, img.shape[0] - 2, 0, 0),
              (255, 255, 255))
    if result.reason:
        label(result.reason, (2, 12, 0, 0), (255, 80, 80))
    return img
