"""Pictures a person can read on their own: a title, a colour bar with units and the range the
colours cover, a legend, axes in metres and a scale bar for maps. Drawn with matplotlib (Agg,
no display needed) and returned as BGR uint8 arrays, so they are written like any other image
(atomically, by :func:`stereors._io.write_image`).

Colour ranges are robust: the 1st to 99th percentile of the valid values (one outlier does not
flatten the scale), stated on the colour bar; values outside it take the end colours, which
the bar's pointed ends show.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

__all__ = ["disparity_picture", "depth_picture", "edges_picture", "occupancy_picture", "ged_picture", "robust_range"]

_DPI = 100
_PERCENTILES = (1.0, 99.0)


def _pyplot() -> Any:
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    return plt


def _to_bgr(fig: Any) -> np.ndarray:
    fig.canvas.draw()
    rgba = np.asarray(fig.canvas.buffer_rgba())
    _pyplot().close(fig)
    return np.ascontiguousarray(rgba[:, :, 2::-1])


def _figure(width_px: int, height_px: int) -> tuple[Any, Any]:
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(width_px / _DPI, height_px / _DPI), dpi=_DPI, layout="constrained")
    return fig, ax


def robust_range(values: np.ndarray, lo_cap: float | None = None, hi_cap: float | None = None) -> tuple[float, float]:
    """The 1st and 99th percentiles of the finite ``values`` (clipped to the caps given)."""
    v = np.asarray(values, dtype=np.float64)
    v = v[np.isfinite(v)]
    if v.size == 0:
        return (0.0, 1.0)
    lo, hi = (float(x) for x in np.percentile(v, _PERCENTILES))
    if lo_cap is not None:
        lo = max(lo, lo_cap)
    if hi_cap is not None:
        hi = min(hi, hi_cap)
    if not hi > lo:
        hi = lo + 1e-6 if lo == hi else lo + 1.0
    return lo, hi


def _size_for(shape: tuple[int, ...], width_px: int = 720) -> tuple[int, int]:
    h, w = shape[:2]
    if _wide(shape):  # colour bar below the image
        return width_px, max(260, int((width_px - 60) * h / max(w, 1)) + 190)
    image_w = width_px - 170  # room for the colour bar and its label
    return width_px, max(260, int(image_w * h / max(w, 1)) + 90)


def _wide(shape: tuple[int, ...]) -> bool:
    return shape[1] > 1.6 * shape[0]


def _colour_bar(fig: Any, mappable: Any, ax: Any, shape: tuple[int, ...], label: str, extend: str = "neither") -> Any:
    if _wide(shape):
        bar = fig.colorbar(
            mappable, ax=ax, extend=extend, orientation="horizontal", location="bottom", shrink=0.8, aspect=40, pad=0.02
        )
    else:
        bar = fig.colorbar(mappable, ax=ax, extend=extend, shrink=0.9)
    bar.set_label(label, fontsize=9)
    bar.ax.tick_params(labelsize=8)
    return bar


def _value_picture(
    values: np.ndarray, *, title: str, label: str, cmap: str, lo: float, hi: float, invalid: str, width_px: int
) -> np.ndarray:
    plt = _pyplot()
    v = np.asarray(values, dtype=np.float64)
    valid = np.isfinite(v)
    fig, ax = _figure(*_size_for(v.shape, width_px))
    colours = plt.get_cmap(cmap).with_extremes(bad="black")
    im = ax.imshow(np.where(valid, v, np.nan), cmap=colours, vmin=lo, vmax=hi, interpolation="nearest")
    ax.set_title(title, fontsize=11)
    ax.set_xlabel("x, px", fontsize=9)
    ax.set_ylabel("y, px", fontsize=9)
    ax.tick_params(labelsize=8)
    share = 100.0 * (1.0 - valid.mean()) if v.size else 0.0
    _colour_bar(fig, im, ax, v.shape, f"{label}; black: {invalid} ({share:.0f} % of pixels)", extend="both")
    return _to_bgr(fig)


def disparity_picture(
    disparity: np.ndarray, *, title: str = "disparity", max_disparity: float | None = None, width_px: int = 720
) -> np.ndarray:
    """Disparity (pixels, NaN invalid) with a colour bar in pixels; near (large disparity) warm.

    The colours span the 1st-99th percentile of the valid disparities (no more than
    ``max_disparity``, the searched range); the bar's label states that range.
    """
    lo, hi = robust_range(disparity, 0.0, max_disparity)
    search = f", search 0-{max_disparity:g}" if max_disparity is not None else ""
    label = f"disparity, px\ncolours: 1st-99th percentile, {lo:.1f}-{hi:.1f} px{search}"
    return _value_picture(
        disparity, title=title, label=label, cmap="turbo", lo=lo, hi=hi, invalid="no match", width_px=width_px
    )


def depth_picture(
    depth: np.ndarray, *, title: str = "distance", max_depth: float | None = None, width_px: int = 720
) -> np.ndarray:
    """Depth (metres, inf/NaN invalid) with a colour bar in metres; near warm.

    The colours span the 1st-99th percentile of the valid depths, no farther than
    ``max_depth``; farther pixels take the far end's colour and the label says so.
    """
    lo, hi = robust_range(depth, 0.0, max_depth)
    label = f"distance, m\ncolours: 1st-99th percentile, {lo:.2f}-{hi:.2f} m\n(farther drawn as {hi:.2f} m)"
    return _value_picture(
        depth, title=title, label=label, cmap="turbo_r", lo=lo, hi=hi, invalid="no distance", width_px=width_px
    )


def edges_picture(edges: np.ndarray, *, title: str = "edges", width_px: int = 640) -> np.ndarray:
    """A boolean edge mask: edges white on black, with a title and a legend line."""
    e = np.asarray(edges, dtype=bool)
    w, h = _size_for(e.shape, width_px + 170)
    fig, ax = _figure(w - 170, h)
    ax.imshow(e, cmap="gray", vmin=0, vmax=1, interpolation="nearest")
    ax.set_title(f"{title} (white: edge pixel, {100 * e.mean():.1f} % of pixels)", fontsize=10)
    ax.set_xlabel("x, px", fontsize=9)
    ax.set_ylabel("y, px", fontsize=9)
    ax.tick_params(labelsize=8)
    return _to_bgr(fig)


def _scale_bar(ax: Any, extent: tuple[float, float, float, float]) -> None:
    from matplotlib.offsetbox import AnchoredOffsetbox, AuxTransformBox, TextArea, VPacker
    from matplotlib.patches import Rectangle

    span = extent[1] - extent[0]
    raw = span / 5
    step = 10 ** math.floor(math.log10(raw))
    length = max(m * step for m in (1, 2, 5) if m * step <= raw)
    box = AuxTransformBox(ax.transData)
    box.add_artist(Rectangle((0, 0), length, span / 150, color="black"))
    label = TextArea(f"{length:g} m", textprops={"fontsize": 8})
    packed = VPacker(children=[box, label], align="center", pad=0, sep=2)
    anchored = AnchoredOffsetbox(loc="lower right", child=packed, frameon=True, pad=0.3, borderpad=0.4)
    anchored.patch.set_alpha(0.85)
    ax.add_artist(anchored)


def occupancy_picture(
    grid: Any,
    *,
    title: str = "occupancy grid",
    pose: Sequence[float] | None = None,
    trajectory: np.ndarray | None = None,
    size_px: int = 640,
) -> np.ndarray:
    """An :class:`~stereors.OccupancyGrid` as map_server reads it (free white, occupied black,
    unknown grey) with axes in metres, a scale bar, a legend, the title and the robot's pose
    (``(x, y, yaw)`` metres/radians in the grid's frame; an arrow) and its ``trajectory``
    ((N, 2+) metres) when given. Small grids are drawn large enough to read.
    """
    from matplotlib.colors import ListedColormap
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    data = np.asarray(grid.data)
    cls = np.full(data.shape, 1, np.uint8)  # 0 free, 1 unknown, 2 occupied (map_server's thresholds)
    cls[(data >= 0) & (data < 19.6)] = 0
    cls[data > 65] = 2
    h, w = data.shape
    x0, y0 = grid.origin
    extent = (x0, x0 + w * grid.resolution, y0, y0 + h * grid.resolution)
    aspect = h / max(w, 1)
    fig, ax = _figure(size_px, int(max(300, min(1.6, aspect) * (size_px - 90) + 190)))
    ax.imshow(
        cls,
        cmap=ListedColormap(["#ffffff", "#a0a0a0", "#000000"]),
        vmin=0,
        vmax=2,
        origin="lower",
        extent=extent,
        interpolation="nearest",
    )
    handles: list[Any] = [
        Patch(facecolor="#ffffff", edgecolor="0.3", label="free"),
        Patch(facecolor="#a0a0a0", edgecolor="0.3", label="unknown"),
        Patch(facecolor="#000000", edgecolor="0.3", label="occupied"),
    ]
    if trajectory is not None and len(trajectory):
        t = np.asarray(trajectory, dtype=np.float64)
        ax.plot(t[:, 0], t[:, 1], color="tab:blue", lw=1.2)
        handles.append(Line2D([], [], color="tab:blue", lw=1.2, label="trajectory"))
    if pose is not None:
        px, py, yaw = (float(v) for v in pose)
        arrow = 0.06 * max(extent[1] - extent[0], extent[3] - extent[2])
        ax.annotate(
            "",
            xy=(px + arrow * math.cos(yaw), py + arrow * math.sin(yaw)),
            xytext=(px, py),
            arrowprops={"arrowstyle": "-|>", "color": "tab:red", "lw": 2},
        )
        ax.plot([px], [py], "o", color="tab:red", ms=5)
        where = "robot at the end" if trajectory is not None and len(trajectory) else "robot"
        handles.append(
            Line2D(
                [],
                [],
                color="tab:red",
                marker="o",
                lw=2,
                label=f"{where}: ({px:.2f}, {py:.2f}) m, heading {math.degrees(yaw):.0f} deg",
            )
        )
    ax.set_title(f"{title}\n{w} x {h} cells of {grid.resolution * 100:g} cm, frame '{grid.frame}'", fontsize=10)
    ax.set_xlabel("x, m", fontsize=9)
    ax.set_ylabel("y, m", fontsize=9)
    ax.tick_params(labelsize=8)
    _scale_bar(ax, extent)
    ax.legend(
        handles=handles,
        loc="upper center",
        bbox_to_anchor=(0.5, -0.1),
        fontsize=8,
        frameon=True,
        ncol=3 if len(handles) <= 4 else 3,
    )
    return _to_bgr(fig)


def ged_picture(ged: Any, *, title: str = "grid-edge-depth map", width_px: int = 760) -> np.ndarray:
    """A :class:`~stereors.GEDMap`: the reference image with the grid, each cell tinted by its
    nearest edge distance (colour bar in metres), its value written on a backing box, cells
    without an edge within ``far`` left clear ("far") and unmeasured cells (under half the
    cell has a disparity) hatched and labelled "no data"."""
    plt = _pyplot()
    from matplotlib.colors import Normalize
    from matplotlib.patches import Patch, Rectangle

    image = np.asarray(ged.image)
    h, w = image.shape[:2]
    rows, cols = ged.min_depth.shape
    ys = [i * (h // rows) + min(i, h % rows) for i in range(rows + 1)]
    xs = [j * (w // cols) + min(j, w % cols) for j in range(cols + 1)]
    fig, ax = _figure(*_size_for(image.shape, width_px))
    ax.imshow(image, cmap="gray", vmin=0, vmax=255, interpolation="nearest")
    norm = Normalize(0.0, float(ged.far))
    cmap = plt.get_cmap("autumn")
    for i in range(rows):
        for j in range(cols):
            v = float(ged.min_depth[i, j])
            x, y, cw, ch = xs[j], ys[i], xs[j + 1] - xs[j], ys[i + 1] - ys[i]
            measured = bool(ged.measured[i, j])
            if not measured:
                ax.add_patch(
                    Rectangle(
                        (x - 0.5, y - 0.5),
                        cw,
                        ch,
                        facecolor=(0.2, 0.4, 1.0, 0.25),
                        hatch="//",
                        edgecolor=(0.2, 0.4, 1.0, 0.9),
                        lw=0,
                    )
                )
                text = "no data"
            elif v < ged.far:
                ax.add_patch(Rectangle((x - 0.5, y - 0.5), cw, ch, facecolor=cmap(norm(v)), alpha=0.45, lw=0))
                text = f"{v:.2f} m"
            else:
                text = "far"
            ax.text(
                x + cw / 2,
                y + ch / 2,
                text,
                ha="center",
                va="center",
                fontsize=8,
                bbox={"boxstyle": "round,pad=0.2", "facecolor": "white", "alpha": 0.85, "lw": 0},
            )
    for x in xs:
        ax.axvline(x - 0.5, color="white", lw=0.8)
    for y in ys:
        ax.axhline(y - 0.5, color="white", lw=0.8)
    ax.set_xlim(-0.5, w - 0.5)
    ax.set_ylim(h - 0.5, -0.5)
    ax.set_title(title, fontsize=11, loc="right")
    ax.set_xlabel("x, px", fontsize=9)
    ax.set_ylabel("y, px", fontsize=9)
    ax.tick_params(labelsize=8)
    _colour_bar(
        fig,
        plt.cm.ScalarMappable(norm=norm, cmap=cmap),
        ax,
        image.shape,
        f"nearest edge in the cell, m\n(clear, 'far': none within {ged.far:g} m)",
    )
    ax.legend(
        handles=[
            Patch(
                facecolor=(0.2, 0.4, 1.0, 0.25),
                hatch="//",
                edgecolor=(0.2, 0.4, 1.0),
                label="no data (under half the cell matched)",
            )
        ],
        loc="lower left",
        bbox_to_anchor=(0.0, 1.0),
        fontsize=8,
        frameon=False,
    )
    return _to_bgr(fig)
