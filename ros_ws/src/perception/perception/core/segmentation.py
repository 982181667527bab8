"""Colour segmentation: HSV masks, morphology and connected-blob filtering (OpenCV).

Hue is OpenCV's 0..179 (2 degrees a unit), saturation and value 0..255. The default
ranges were measured on frames rendered by the sim bridge (pybullet TinyRenderer with
its lighting) over several seeded worlds and viewpoints; see the package README and
``test_core_segmentation.py``, which checks them on real rendered frames.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Dict, List, Optional, Tuple

import cv2
import numpy as np

TARGET_COLOR = "red"
TABLE_COLOR = "brown"
CUBE_COLOR_NAMES = ("blue", "pink", "orange", "yellow", "black")


@dataclass(frozen=True)
class HsvRange:
    """Inclusive HSV box. ``h_min > h_max`` means the hue range wraps through 0 (reds)."""
    h_min: int  # OpenCV hue units (2 deg), 0..179
    h_max: int
    s_min: int  # 0..255
    s_max: int
    v_min: int  # 0..255
    v_max: int


@dataclass(frozen=True)
class ColorClass:
    """One colour to segment and how big its blobs may be."""
    name: str
    hsv: HsvRange
    min_area_px: int = 12  # blobs with fewer pixels are dropped (px)
    max_area_px: int = 320 * 240  # blobs with more pixels are dropped (px)


def _default_classes() -> Tuple[ColorClass, ...]:
    # Measured on rendered frames (see module docstring); HSV of the shaded surfaces.
    return (
        ColorClass(TARGET_COLOR, HsvRange(170, 6, 200, 255, 50, 255), min_area_px=6),
        ColorClass("pink", HsvRange(150, 170, 100, 210, 50, 255)),
        ColorClass("orange", HsvRange(14, 20, 245, 255, 50, 255)),
        ColorClass("yellow", HsvRange(22, 34, 200, 255, 50, 255)),
        ColorClass("blue", HsvRange(105, 125, 200, 255, 50, 255)),
        ColorClass("black", HsvRange(0, 179, 0, 255, 0, 20)),
        ColorClass(TABLE_COLOR, HsvRange(10, 15, 130, 210, 40, 200), min_area_px=30),
    )


@dataclass(frozen=True)
class SegmentationParams:
    classes: Tuple[ColorClass, ...] = field(default_factory=_default_classes)
    open_kernel_px: int = 3  # square opening kernel side (px); 1 disables
    close_kernel_px: int = 3  # square closing kernel side (px); 1 disables
    connectivity: int = 8  # pixel connectivity of blobs (4 or 8)

    def by_name(self, name: str) -> Optional[ColorClass]:
        for c in self.classes:
            if c.name == name:
                return c
        return None


@dataclass
class Blob:
    """One connected region of a colour.

    ``mask``: bool (H, W), True on the blob's pixels; ``contour``: (K, 1, 2) int32 outer
    contour in (x=col, y=row) pixels; ``pixel_count``: number of mask pixels;
    ``bbox``: (x, y, w, h) px; ``centroid_px``: (col, row) of the mask's mean pixel.
    """
    color: str
    mask: np.ndarray
    contour: np.ndarray
    pixel_count: int
    bbox: Tuple[int, int, int, int]
    centroid_px: Tuple[float, float]


def to_hsv(rgb: np.ndarray) -> np.ndarray:
    """(H, W, 3) uint8 rgb -> OpenCV HSV uint8."""
    return cv2.cvtColor(rgb, cv2.COLOR_RGB2HSV)


def color_mask(hsv: np.ndarray, rng_: HsvRange) -> np.ndarray:
    """uint8 mask (255 inside) of the pixels within the HSV box (hue may wrap)."""
    if rng_.h_min <= rng_.h_max:
        return cv2.inRange(hsv, (rng_.h_min, rng_.s_min, rng_.v_min),
                           (rng_.h_max, rng_.s_max, rng_.v_max))
    low = cv2.inRange(hsv, (0, rng_.s_min, rng_.v_min), (rng_.h_max, rng_.s_max, rng_.v_max))
    high = cv2.inRange(hsv, (rng_.h_min, rng_.s_min, rng_.v_min), (179, rng_.s_max, rng_.v_max))
    return cv2.bitwise_or(low, high)


def _kernel(side: int) -> Optional[np.ndarray]:
    return cv2.getStructuringElement(cv2.MORPH_RECT, (side, side)) if side > 1 else None


def clean_mask(mask: np.ndarray, params: SegmentationParams) -> np.ndarray:
    """Morphological opening (removes speckle) then closing (fills pinholes)."""
    k_open, k_close = _kernel(params.open_kernel_px), _kernel(params.close_kernel_px)
    if k_open is not None:
        mask = cv2.morphologyEx(mask, cv2.MORPH_OPEN, k_open)
    if k_close is not None:
        mask = cv2.morphologyEx(mask, cv2.MORPH_CLOSE, k_close)
    return mask


def blobs_of_mask(mask: np.ndarray, color: ColorClass, params: SegmentationParams,
                  roi: Optional[Tuple[int, int, int, int]] = None) -> List[Blob]:
    """Connected regions of a cleaned uint8 mask within the class's area limits, largest
    first. ``roi`` (x, y, w, h) px limits the search to a window known to hold every
    non-zero pixel (a speed-up only)."""
    x0, y0 = (roi[0], roi[1]) if roi is not None else (0, 0)
    sub = mask[y0:y0 + roi[3], x0:x0 + roi[2]] if roi is not None else mask
    n, labels, stats, centroids = cv2.connectedComponentsWithStats(
        sub, connectivity=params.connectivity)
    blobs: List[Blob] = []
    for i in range(1, n):
        area = int(stats[i, cv2.CC_STAT_AREA])
        if area < color.min_area_px or area > color.max_area_px:
            continue
        x, y, w, h = (int(stats[i, k]) for k in (cv2.CC_STAT_LEFT, cv2.CC_STAT_TOP,
                                                 cv2.CC_STAT_WIDTH, cv2.CC_STAT_HEIGHT))
        local = labels[y:y + h, x:x + w] == i
        blob_mask = np.zeros(mask.shape, dtype=bool)
        blob_mask[y0 + y:y0 + y + h, x0 + x:x0 + x + w] = local
        contours, _ = cv2.findContours(local.astype(np.uint8), cv2.RETR_EXTERNAL,
                                       cv2.CHAIN_APPROX_SIMPLE, offset=(x0 + x, y0 + y))
        contour = max(contours, key=cv2.contourArea) if contours else np.zeros((0, 1, 2), np.int32)
        blobs.append(Blob(color.name, blob_mask, contour, area, (x0 + x, y0 + y, w, h),
                          (float(centroids[i, 0]) + x0, float(centroids[i, 1]) + y0)))
    blobs.sort(key=lambda b: b.pixel_count, reverse=True)
    return blobs


def _padded_bbox(mask: np.ndarray, pad: int) -> Tuple[int, int, int, int]:
    """Bounding box (x, y, w, h) px of the non-zero pixels, grown by ``pad`` px and
    clipped to the image."""
    x, y, w, h = cv2.boundingRect(mask)
    x0, y0 = max(x - pad, 0), max(y - pad, 0)
    x1, y1 = min(x + w + pad, mask.shape[1]), min(y + h + pad, mask.shape[0])
    return x0, y0, x1 - x0, y1 - y0


def segment(rgb: np.ndarray, params: SegmentationParams,
            names: Optional[Tuple[str, ...]] = None) -> Dict[str, List[Blob]]:
    """Blobs per colour name for every class in ``params`` (or only those in ``names``).

    Returns a dict colour name -> list of :class:`Blob`, largest first; a colour with no
    blob maps to an empty list.
    """
    hsv = to_hsv(rgb)
    out: Dict[str, List[Blob]] = {}
    for cls in params.classes:
        if names is not None and cls.name not in names:
            continue
        raw = color_mask(hsv, cls.hsv)
        if cv2.countNonZero(raw) < cls.min_area_px:
            out[cls.name] = []
            continue
        # morphology and labelling only inside the colour's bounding box (plus the kernels)
        x, y, w, h = _padded_bbox(raw, params.open_kernel_px + params.close_kernel_px)
        mask = np.zeros_like(raw)
        mask[y:y + h, x:x + w] = clean_mask(raw[y:y + h, x:x + w], params)
        out[cls.name] = blobs_of_mask(mask, cls, params, roi=(x, y, w, h))
    return out
