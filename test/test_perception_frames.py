"""The perception core on frames rendered by the simulator: process_frame end to end,
segmentation against the renderer's own labels, bad input, the debug image, and the
camera mounting of the simulator's URDF against the node's default parameters."""
import math

import numpy as np
import pytest

from perception.core.errors import InvalidInputError
from perception.core.geometry import (CameraIntrinsics, camera_link_to_optical, make_transform,
                                      quaternion_to_matrix)
from perception.core.mounting import fixed_chain_transform, transform_from_xyz_rpy
from perception.core.pipeline import FrameResult, PipelineParams, annotate, process_frame
from perception.core.segmentation import CUBE_COLOR_NAMES, SegmentationParams, segment


def facing_target(renderer, seed, distance=1.0):
    """Robot ``distance`` m from the target, on the table's near long side, facing it."""
    spec = renderer.build(seed)
    bearing = spec.approach.yaw  # the approach pose faces the table across its long edge
    renderer.place_facing(spec.target_xy, distance, bearing)
    return spec


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_target_centroid_within_2cm_of_truth_from_1m(renderer, seed):
    spec = facing_target(renderer, seed)
    rgb, depth, T = renderer.frame()
    # the core's own link->optical helper agrees with the test's explicit axes
    pos, quat = renderer.sim.link_pose("rgbd_camera_link")
    np.testing.assert_allclose(camera_link_to_optical(make_transform(quaternion_to_matrix(quat), pos)),
                               T, atol=1e-9)
    res = process_frame(rgb, depth, renderer.intrinsics, T)
    assert res.reason == "" and res.target is not None
    truth = np.array([*spec.target_xy, spec.target_z])
    err = np.linalg.norm(res.target.position - truth)
    assert err < 0.02, (seed, err)
    assert res.target.confidence > 0.5
    # the raw centroid (no known-size refinement) is measurably worse
    raw = process_frame(rgb, depth, renderer.intrinsics, T, PipelineParams(refine_target=False))
    assert np.linalg.norm(raw.target.position[:2] - truth[:2]) > err
    # the table plane: height within 1 cm, normal within 2 degrees of vertical
    assert res.table is not None
    assert abs(res.table.height - spec.table_height) < 0.01
    assert res.table.tilt_deg() < 2.0
    # deterministic: the same frame gives the same answer
    again = process_frame(rgb, depth, renderer.intrinsics, T)
    np.testing.assert_array_equal(again.target.position, res.target.position)


def test_cubes_in_view_have_the_right_colour_and_position(renderer):
    spec = renderer.build(1)
    seen = 0
    for cube in spec.cubes:
        renderer.place_facing((cube.pose.x, cube.pose.y), 1.5, math.atan2(cube.pose.y, cube.pose.x))
        res = process_frame(*renderer.frame()[:2], renderer.intrinsics, renderer.T_map_optical())
        det = [c for c in res.cubes if c.color == cube.color]
        if not det:
            continue
        seen += 1
        err = math.hypot(det[0].position[0] - cube.pose.x, det[0].position[1] - cube.pose.y)
        assert err < 0.05, (cube.color, err)
        for other in res.cubes:  # every reported cube is near the cube of that colour
            truth = [c for c in spec.cubes if c.color == other.color][0]
            assert math.hypot(other.position[0] - truth.pose.x, other.position[1] - truth.pose.y) < 0.3
    assert seen >= 3


def test_no_false_target_when_it_is_out_of_view(renderer):
    for seed in (0, 1, 2, 3):
        spec = renderer.build(seed)
        for turn in (math.pi, math.pi / 2, -math.pi / 2):
            renderer.place_facing(spec.target_xy, 1.0, spec.approach.yaw, yaw_offset=turn)
            rgb, depth, T = renderer.frame()
            res = process_frame(rgb, depth, renderer.intrinsics, T)
            assert res.target is None, (seed, turn, res.target)


def _good_inputs(renderer):
    facing_target(renderer, 0)
    rgb, depth, T = renderer.frame()
    return rgb, depth, renderer.intrinsics, T


def test_bad_inputs_raise_invalid_input_error(renderer):
    rgb, depth, intr, T = _good_inputs(renderer)
    bad_cases = [
        (rgb.astype(np.float32), depth, intr, T),  # rgb dtype
        (rgb[:, :, :2], depth, intr, T),  # channels
        (np.dstack([rgb, rgb[:, :, :1]]), depth, intr, T),  # rgba
        (rgb, depth[:-1], intr, T),  # size mismatch
        (rgb, np.nan_to_num(depth * 1000, posinf=0).astype(np.uint16), intr, T),  # 16UC1 mm
        (rgb, depth[:, :, None], intr, T),  # extra axis
        (rgb, depth, CameraIntrinsics(207.8, 207.8, 319.5, 239.5, 640, 480), T),  # intrinsics size
        (rgb, depth, CameraIntrinsics(-1.0, 207.8, 159.5, 119.5, 320, 240), T),  # focal length
        (rgb, depth, (207.8, 207.8, 159.5, 119.5), T),  # not a CameraIntrinsics
        (rgb, depth, intr, T[:3]),  # transform shape
        (rgb, depth, intr, T * 2.0),  # not rigid
        (None, depth, intr, T),
    ]
    for args in bad_cases:
        with pytest.raises(InvalidInputError):
            process_frame(*args)
    assert issubclass(InvalidInputError, ValueError)


@pytest.mark.parametrize("fill", [np.nan, np.inf, 0.0])
def test_unusable_depth_returns_an_empty_result_with_a_reason(renderer, fill):
    rgb, depth, intr, T = _good_inputs(renderer)
    res = process_frame(rgb, np.full_like(depth, fill), intr, T)
    assert isinstance(res, FrameResult)
    assert res.reason and res.target is None and res.cubes == [] and res.table is None


def test_partly_nan_depth_still_works(renderer):
    rgb, depth, intr, T = _good_inputs(renderer)
    holed = depth.copy()
    holed[::2] = np.nan  # every other row lost
    res = process_frame(rgb, holed, intr, T)
    assert res.target is not None


def test_annotated_debug_image(renderer):
    rgb, depth, intr, T = _good_inputs(renderer)
    original = rgb.copy()
    res = process_frame(rgb, depth, intr, T)
    img = annotate(rgb, res)
    assert img.shape == rgb.shape and img.dtype == np.uint8
    assert np.array_equal(rgb, original)  # input untouched
    red = res.blobs["red"][res.target.blob_index]
    x, y, w, h = red.bbox
    assert np.any(img[y:y + h, x:x + w] != rgb[y:y + h, x:x + w])  # contour drawn
    assert np.any(img[max(y - 12, 0):y, :] != rgb[max(y - 12, 0):y, :])  # label above it
    empty = annotate(rgb, FrameResult(reason="no usable depth"))
    assert empty.shape == rgb.shape


def test_pipeline_params_reach_the_stages(renderer):
    rgb, depth, intr, T = _good_inputs(renderer)
    from dataclasses import replace
    from perception.core.target import TargetParams
    strict = PipelineParams(target=replace(TargetParams(), min_pixels=10 ** 6))
    res = process_frame(rgb, depth, intr, T, strict)
    assert res.target is None and any("pixels" in r.reason for r in res.target_rejections)


@pytest.mark.parametrize("seed", [0, 3])
def test_real_frame_matches_renderer_ground_truth(renderer, seed):
    """Target, table and every cube in view: blob masks agree with the renderer's own
    segmentation (IoU), and no blob covers pixels of a different body."""
    spec = renderer.build(seed)
    params = SegmentationParams()
    checked = set()
    views = [(spec.target_xy, 1.2, spec.approach.yaw)]
    views += [((c.pose.x, c.pose.y), 1.5, math.atan2(c.pose.y, c.pose.x)) for c in spec.cubes]
    for xy, dist, bearing in views:
        renderer.place_facing(xy, dist, bearing)
        rgb, _, _ = renderer.frame()
        labels = renderer.truth_labels()
        blobs = segment(rgb, params)
        for bid, name in renderer.body_colors().items():
            truth = labels == bid
            if truth.sum() < 200:  # too little in view to judge
                continue
            mask = np.logical_or.reduce([b.mask for b in blobs[name]]) if blobs[name] else truth & False
            assert _iou(mask, truth) > 0.9, (seed, name, _iou(mask, truth))
            checked.add(name)
        for name, bl in blobs.items():
            owner = [bid for bid, n in renderer.body_colors().items() if n == name]
            for b in bl:
                # closing may bridge a pixel or two of background between table legs
                own = np.isin(labels[b.mask], owner).mean()
                assert own > 0.98, (seed, name, own)
    assert "red" in checked and "brown" in checked
    assert len(checked & set(CUBE_COLOR_NAMES)) >= 3, checked


def _iou(a, b):
    return np.logical_and(a, b).sum() / max(np.logical_or(a, b).sum(), 1)


def test_robot_urdf_matches_the_default_parameters():
    """The node's default camera_mount_xyz/rpy describe the sim bridge's URDF."""
    from perception.parameters import PARAMS
    from sim_bridge.core.robot_model import CAMERA_OPTICAL_FRAME, build_urdf
    p = PARAMS.defaults()
    T_urdf = fixed_chain_transform(build_urdf(), "base_link", CAMERA_OPTICAL_FRAME)
    T_par = transform_from_xyz_rpy(p["camera_mount_xyz"], p["camera_mount_rpy"])
    np.testing.assert_allclose(T_par, T_urdf, atol=1e-5)
    # optical z (viewing direction) points forward and 0.2 rad down
    # (the URDF writes angles with 6 decimals: 1e-5)
    np.testing.assert_allclose(T_urdf[:3, 2], [math.cos(0.2), 0.0, -math.sin(0.2)], atol=1e-5)
