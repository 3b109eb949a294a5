"""The one gray rule (stereors.gray_u8) against cv2.cvtColor, and colour input accepted where
images come in."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

import stereors
from stereors import gray_u8, synthetic


def test_gray_u8_is_cvtcolor():
    rng = np.random.default_rng(3)
    bgr = rng.integers(0, 256, (17, 23, 3), dtype=np.uint8)
    bgra = rng.integers(0, 256, (17, 23, 4), dtype=np.uint8)
    np.testing.assert_array_equal(gray_u8(bgr), cv2.cvtColor(bgr, cv2.COLOR_BGR2GRAY))
    np.testing.assert_array_equal(gray_u8(bgra), cv2.cvtColor(bgra, cv2.COLOR_BGRA2GRAY))
    np.testing.assert_array_equal(
        gray_u8(bgr[:, ::2]), cv2.cvtColor(np.ascontiguousarray(bgr[:, ::2]), cv2.COLOR_BGR2GRAY)
    )
    gray = bgr[:, :, 0]
    assert gray_u8(gray) is gray
    np.testing.assert_array_equal(gray_u8(bgr[:, :, :1]), gray)


@pytest.mark.parametrize(
    "value, exc, words",
    [
        (np.zeros((4, 4), np.float32), TypeError, "left must have dtype uint8"),
        (np.zeros((4, 4, 2), np.uint8), TypeError, "left must be a gray"),
        (np.zeros((4,), np.uint8), TypeError, "left must be a gray"),
        ([[1, 2]], TypeError, "left must be a numpy.ndarray"),
        (np.zeros((0, 4), np.uint8), ValueError, "left must not be empty"),
    ],
)
def test_gray_u8_refuses(value, exc, words):
    with pytest.raises(exc, match=words):
        gray_u8(value, "left")


def test_colour_input_gives_the_gray_results():
    v = synthetic.room_with_obstacles()
    gray_d = stereors.sad_disparity(v.left, v.right, num_disparities=48, block_size=25)
    bgr_d = stereors.sad_disparity(v.left_bgr, v.right_bgr, num_disparities=48, block_size=25)
    # The scenes' gray images are cv2.cvtColor of their BGR ones.
    np.testing.assert_array_equal(v.left, cv2.cvtColor(v.left_bgr, cv2.COLOR_BGR2GRAY))
    np.testing.assert_array_equal(bgr_d, gray_d)
    np.testing.assert_array_equal(stereors.sobel_edges(v.left_bgr), stereors.sobel_edges(gray_u8(v.left_bgr)))
    bgra = cv2.cvtColor(v.left_bgr, cv2.COLOR_BGR2BGRA)
    np.testing.assert_array_equal(stereors.sobel_edges(bgra), stereors.sobel_edges(v.left_bgr))
