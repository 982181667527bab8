"""The node's image converters on sensor_msgs/Image messages built in memory (no ROS graph)."""
import numpy as np
import pytest
from sensor_msgs.msg import Image

from perception.convert import depth_of, rgb_of
from perception.core.errors import InvalidInputError


def _image(arr: np.ndarray, encoding: str, pad: int = 0, bigendian: bool = False) -> Image:
    h, w = arr.shape[:2]
    rows = arr.reshape(h, -1).view(np.uint8).reshape(h, -1)
    if pad:
        rows = np.hstack([rows, np.full((h, pad), 7, np.uint8)])
    return Image(height=h, width=w, encoding=encoding, is_bigendian=int(bigendian), step=rows.shape[1],
                 data=rows.tobytes())


def test_rgb8_and_bgr8_with_row_padding():
    rgb = np.arange(4 * 5 * 3, dtype=np.uint8).reshape(4, 5, 3)
    np.testing.assert_array_equal(rgb_of(_image(rgb, "rgb8", pad=3)), rgb)
    np.testing.assert_array_equal(rgb_of(_image(rgb[:, :, ::-1].copy(), "bgr8")), rgb)


def test_depth_32fc1_both_byte_orders_and_16uc1_millimetres():
    depth = np.array([[0.5, 1.25], [np.inf, 3.0]], dtype="<f4")
    np.testing.assert_array_equal(depth_of(_image(depth, "32FC1")), depth)
    np.testing.assert_array_equal(depth_of(_image(depth.astype(">f4"), "32FC1", bigendian=True)), depth)
    mm = np.array([[500, 0], [1250, 3000]], dtype="<u2")
    out = depth_of(_image(mm, "16UC1", pad=2))
    assert out.dtype == np.float32
    np.testing.assert_allclose(out, [[0.5, np.nan], [1.25, 3.0]])


@pytest.mark.parametrize("make, words", [
    (lambda: _image(np.zeros((2, 2, 3), np.uint8), "mono8"), "encoding 'mono8'"),
    (lambda: Image(height=0, width=4, encoding="rgb8", step=12), "size 4x0"),
    (lambda: Image(height=2, width=4, encoding="rgb8", step=6, data=bytes(24)), "step 6"),
    (lambda: Image(height=2, width=4, encoding="rgb8", step=12, data=bytes(20)), "20 bytes"),
])
def test_bad_colour_images_raise_with_the_reason(make, words):
    with pytest.raises(InvalidInputError, match=words):
        rgb_of(make())


def test_bad_depth_encoding_raises():
    with pytest.raises(InvalidInputError, match="need 32FC1 or 16UC1"):
        depth_of(_image(np.zeros((2, 2), np.uint8), "mono8"))
