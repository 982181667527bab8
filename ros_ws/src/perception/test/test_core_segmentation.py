"""HSV segmentation on synthetic images with known regions (rendered frames: test/test_perception_frames.py)."""
import cv2
import numpy as np

from perception.core.segmentation import HsvRange, SegmentationParams, color_mask, segment

# Shaded HSV (OpenCV units) measured on rendered frames: (H, S, V) of the darkest and
# brightest faces of each object, and the robot's own orange arm (must not be a cube).
MEASURED = {
    "red": [(0, 242, 137), (0, 242, 227)],
    "pink": [(162, 153, 153), (163, 154, 239)],
    "orange": [(16, 255, 153), (17, 255, 239)],
    "yellow": [(27, 255, 153), (27, 255, 239)],
    "blue": [(114, 255, 153), (114, 255, 239)],
    "black": [(0, 0, 7), (0, 0, 11)],
    "brown": [(13, 161, 84), (13, 165, 131)],
}
ROBOT_ORANGE_HSV = (15, 228, 215)
ROOM_HSV = [(30, 6, 114), (30, 18, 179)]


def hsv_to_rgb(hsv):
    px = np.uint8([[hsv]])
    return tuple(int(v) for v in cv2.cvtColor(px, cv2.COLOR_HSV2RGB)[0, 0])


def synthetic_image():
    """Grey room background with one 20x30 patch per colour and shading variant."""
    img = np.zeros((240, 320, 3), np.uint8)
    img[:] = hsv_to_rgb(ROOM_HSV[1])
    img[200:, :] = hsv_to_rgb(ROOM_HSV[0])
    regions = {}
    for i, (name, shades) in enumerate(MEASURED.items()):
        for j, hsv in enumerate(shades):
            y, x = 10 + 70 * j, 10 + 40 * i
            img[y:y + 30, x:x + 20] = hsv_to_rgb(hsv)
            regions.setdefault(name, []).append((x, y, 20, 30))
    img[170:190, 10:40] = hsv_to_rgb(ROBOT_ORANGE_HSV)  # the robot's arm colour
    return img, regions


def test_each_measured_colour_gives_exactly_its_patches():
    img, regions = synthetic_image()
    blobs = segment(img, SegmentationParams())
    for name, boxes in regions.items():
        found = sorted(b.bbox for b in blobs[name])
        assert found == sorted(boxes), (name, found)
        for b in blobs[name]:
            assert b.pixel_count == 600
            assert b.mask.sum() == 600 and b.contour.shape[0] >= 4


def test_red_pink_orange_brown_are_not_confused():
    params = SegmentationParams()
    hsv_img = np.array([[MEASURED[n][k] for n in ("red", "pink", "orange", "brown") for k in (0, 1)]
                        + [ROBOT_ORANGE_HSV]], np.uint8)
    hits = {c.name: color_mask(hsv_img, c.hsv)[0] > 0 for c in params.classes}
    expect = {"red": [1, 1, 0, 0, 0, 0, 0, 0, 0], "pink": [0, 0, 1, 1, 0, 0, 0, 0, 0],
              "orange": [0, 0, 0, 0, 1, 1, 0, 0, 0], "brown": [0, 0, 0, 0, 0, 0, 1, 1, 0]}
    for name, row in expect.items():
        assert hits[name].tolist() == [bool(v) for v in row], name


def test_wrapping_hue_range_and_speckle_removal():
    img = np.zeros((60, 80, 3), np.uint8)
    img[:] = (128, 128, 128)
    img[10:30, 10:30] = hsv_to_rgb((178, 240, 200))  # red just below 180
    img[10:30, 40:60] = hsv_to_rgb((2, 240, 200))  # red just above 0
    img[50:52, 70:72] = hsv_to_rgb((0, 240, 200))  # 2x2 speckle: removed by the opening
    blobs = segment(img, SegmentationParams(), names=("red",))["red"]
    assert sorted(b.bbox for b in blobs) == [(10, 10, 20, 20), (40, 10, 20, 20)]
    only = HsvRange(170, 6, 200, 255, 50, 255)
    assert color_mask(cv2.cvtColor(img, cv2.COLOR_RGB2HSV), only)[51, 71] == 255
