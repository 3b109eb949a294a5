"""Pictures of disparity, depth and the GED grid, as BGR uint8 images for cv2.imwrite."""

from __future__ import annotations

import cv2
import numpy as np

__all__ = ["colorize_disparity", "colorize_depth", "draw_grid", "draw_text_box", "LabelPlacer"]

_INVALID_BGR = (0, 0, 0)


def _colorize(values: np.ndarray, lo: float, hi: float, colormap: int) -> np.ndarray:
    valid = np.isfinite(values)
    span = max(hi - lo, 1e-12)
    scaled = np.zeros(values.shape, dtype=np.uint8)
    scaled[valid] = np.clip((values[valid] - lo) / span * 255.0, 0, 255).astype(np.uint8)
    out = cv2.applyColorMap(scaled, colormap)
    out[~valid] = _INVALID_BGR
    return out


def colorize_disparity(disparity: np.ndarray, *, max_disparity: float | None = None) -> np.ndarray:
    """Disparity (pixels, NaN invalid) as a colour image: near is warm, invalid is black."""
    d = np.asarray(disparity, dtype=np.float32)
    finite = d[np.isfinite(d)]
    hi = float(max_disparity) if max_disparity is not None else (float(finite.max()) if finite.size else 1.0)
    lo = 0.0
    return _colorize(d, lo, hi, cv2.COLORMAP_TURBO)


def colorize_depth(depth: np.ndarray, *, max_depth: float = 5.0) -> np.ndarray:
    """Depth (metres, inf/NaN invalid) as a colour image: near is warm, invalid is black."""
    z = np.asarray(depth, dtype=np.float32)
    z = np.where(np.isfinite(z), np.minimum(z, max_depth), np.nan)
    # Invert so that near is warm, as on the disparity picture.
    return _colorize(max_depth - z, 0.0, max_depth, cv2.COLORMAP_TURBO)


def draw_grid(image: np.ndarray, cell_values: np.ndarray, *, far: float, unit: str = "m") -> np.ndarray:
    """The image with the rows x cols grid drawn over it and each cell's value written in it.

    Cells nearer than ``far`` are tinted red in proportion to how near they are.
    """
    base = image if image.ndim == 3 else cv2.cvtColor(image, cv2.COLOR_GRAY2BGR)
    h, w = base.shape[:2]
    rows, cols = cell_values.shape
    scale = max(1, 640 // max(w, 1))
    canvas = cv2.resize(base, (w * scale, h * scale), interpolation=cv2.INTER_NEAREST)
    ys = [i * (h // rows) + min(i, h % rows) for i in range(rows + 1)]
    xs = [j * (w // cols) + min(j, w % cols) for j in range(cols + 1)]
    overlay = canvas.copy()
    for i in range(rows):
        for j in range(cols):
            v = float(cell_values[i, j])
            if np.isfinite(v) and v < far:
                strength = 1.0 - v / far
                p0, p1 = (xs[j] * scale, ys[i] * scale), (xs[j + 1] * scale - 1, ys[i + 1] * scale - 1)
                cv2.rectangle(overlay, p0, p1, (0, 0, int(255 * strength)), -1)
    canvas = cv2.addWeighted(overlay, 0.45, canvas, 0.55, 0)
    for x in xs:
        cv2.line(
            canvas,
            (min(x * scale, w * scale - 1), 0),
            (min(x * scale, w * scale - 1), h * scale - 1),
            (255, 255, 255),
            1,
        )
    for y in ys:
        cv2.line(
            canvas,
            (0, min(y * scale, h * scale - 1)),
            (w * scale - 1, min(y * scale, h * scale - 1)),
            (255, 255, 255),
            1,
        )
    font = cv2.FONT_HERSHEY_SIMPLEX
    for i in range(rows):
        for j in range(cols):
            v = float(cell_values[i, j])
            text = f"{v:.2f}{unit}" if np.isfinite(v) and v < far else "far"
            (tw, th), _ = cv2.getTextSize(text, font, 0.45, 1)
            cx = (xs[j] + xs[j + 1]) * scale // 2 - tw // 2
            cy = (ys[i] + ys[i + 1]) * scale // 2 + th // 2
            cv2.putText(canvas, text, (cx, cy), font, 0.45, (0, 0, 0), 3, cv2.LINE_AA)
            cv2.putText(canvas, text, (cx, cy), font, 0.45, (255, 255, 255), 1, cv2.LINE_AA)
    return canvas


_FONT = cv2.FONT_HERSHEY_SIMPLEX


def _text_block(lines: list[str], scale: float) -> tuple[int, int, int]:
    sizes = [cv2.getTextSize(t, _FONT, scale, 1) for t in lines]
    line_h = max(s[0][1] + s[1] for s in sizes) + 4
    return max(s[0][0] for s in sizes) + 8, line_h * len(lines) + 4, line_h


def draw_text_box(
    image: np.ndarray,
    lines: list[str],
    org: tuple[int, int],
    *,
    scale: float = 0.45,
    colour: tuple[int, int, int] = (0, 0, 0),
    background: tuple[int, int, int] = (255, 255, 255),
) -> tuple[int, int, int, int]:
    """Draw ``lines`` of text on a filled backing box whose top-left corner is ``org`` (in
    place); returns the box (x, y, w, h) in pixels."""
    w, h, line_h = _text_block(lines, scale)
    x, y = org
    cv2.rectangle(image, (x, y), (x + w, y + h), background, -1)
    cv2.rectangle(image, (x, y), (x + w, y + h), (90, 90, 90), 1)
    for k, text in enumerate(lines):
        cv2.putText(image, text, (x + 4, y + (k + 1) * line_h - 3), _FONT, scale, colour, 1, cv2.LINE_AA)
    return (x, y, w, h)


class LabelPlacer:
    """Places text boxes on a picture so that they never overlap each other or leave it: each
    label tries above, below, right of and left of its target box and is dropped (``place``
    returns False) when none of those is free."""

    def __init__(self, image: np.ndarray, *, scale: float | None = None) -> None:
        self.image = image
        # Text grows with pictures wider than 640 px, so it reads the same when shown shrunk.
        self.scale = scale if scale is not None else 0.45 * max(1.0, image.shape[1] / 640)
        self._taken: list[tuple[int, int, int, int]] = []

    def reserve(self, box: tuple[int, int, int, int]) -> None:
        """Keep labels out of ``box`` (x, y, w, h)."""
        self._taken.append(box)

    def _free(self, box: tuple[int, int, int, int]) -> bool:
        x, y, w, h = box
        H, W = self.image.shape[:2]
        if x < 0 or y < 0 or x + w >= W or y + h >= H:
            return False
        return all(x + w < a or a + c < x or y + h < b or b + d < y for a, b, c, d in self._taken)

    def place(
        self, lines: list[str], target: tuple[int, int, int, int], *, colour: tuple[int, int, int] = (0, 0, 0)
    ) -> bool:
        w, h, _ = _text_block(lines, self.scale)
        x, y, tw, th = target
        for cx, cy in ((x, y - h - 3), (x, y + th + 3), (x + tw + 3, y), (x - w - 3, y)):
            if self._free((cx, cy, w, h)):
                self._taken.append(draw_text_box(self.image, lines, (cx, cy), scale=self.scale, colour=colour))
                return True
        return False

    def legend(self, lines: list[str], *, top: int = 0, colour: tuple[int, int, int] = (0, 0, 0)) -> int:
        """Draw ``lines`` at the top left (below ``top``); returns the bottom row of the box."""
        fitted = [t if len(t) <= 90 else t[:87] + "..." for t in lines]
        x, y, w, h = draw_text_box(self.image, fitted, (4, top + 4), scale=self.scale, colour=colour)
        self._taken.append((x, y, w, h))
        return y + h
