"""Accuracy of depth, the GED map and point clouds on the real pairs of the shared data folder
(Middlebury 2001-2014, ETH3D, KITTI 2015) against their ground truth.

Per scene and matcher (matchers named on the command line; names not registered are skipped,
saying so, e.g. ``dense`` before the dense matcher exists):

* depth: over the scored truth pixels (truth present, not masked occluded, and x >=
  num_disparities so the whole search stays inside the right image) the share within 1 px of
  disparity, within the depth step of one disparity pixel at that range (z^2 / (f B)), within
  1 / 2 / 5 % of depth, the median and 95th percentile relative depth error (a pixel without
  a disparity counts as an infinite error), density, and the share within 5 % per range band
  (near / middle / far thirds of the scene's true depth range);
* GED (reference left, the data sets' truth view): per 5 x 5 cell the truth is the 1st
  percentile (and, second figure, the minimum) of the true depth over the map's Sobel edge
  pixels of the cell that the search reaches (x >= num_disparities + block_size // 2); a
  cell passes within max(5 %, one disparity pixel's depth step); the worst cell; cells the
  map reports unmeasured are counted and listed (and flagged if not search-limited); as a
  diagnostic for sparse truth, "like" scores the map's cell value made only from the edge
  pixels that have truth; as one for outlines on a cell border, "bord" / "bworst" score the
  map against the truth of the cell with its borders moved by up to BORDER_PX px;
* point cloud: of the pixels with truth that the matcher reconstructs, the share whose 3-D
  point is within 2 % (of the true range) of the true point at the same pixel.

Run: .venv/bin/python bench/accuracy_real.py [--matchers sad,cv2_sgbm,...] [--scenes a,b]
     [--ged-only | --depth-only]
"""

from __future__ import annotations

import argparse
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from real_scenes import SCENE_NAMES, RealScene, data_root, load_real_scenes
from stereors import GEDMapper, reproject_image_to_3d
from stereors.kernels.gray import gray_u8 as _gray
from stereors.maps.ged_cells import cell_low_percentile, search_reach
from stereors.matching import MATCHERS

DEFAULT_MATCHERS = (
    "sad",
    "sad_integer",
    "stereors_bm",
    "cv2_bm",
    "bm",
    "stereors_sgbm",
    "stereors_sgbm_filled",
    "cv2_sgbm",
    "sgbm",
    "dense",
    "dense_fast",
)
# Each matcher's window for the depth table: the paper's 25 px for SAD, the cv2 matchers'
# customary sizes (StereoBM 15, StereoSGBM 5).
BLOCK = {"sad": 25, "sad_integer": 25, "stereors_bm": 15, "cv2_bm": 15, "bm": 15}
DEFAULT_BLOCK = 5
CELL_TOLERANCE = 0.05
TRUTH_PERCENTILE = 1.0
FAR_OFF = 0.25  # the acceptance bar on the worst measured cell
# The "border" diagnostic's tolerance: how far, in pixels, an outline may move across a cell
# border (a matcher places a depth edge within 1-2 px; a 5 x 5 grid's borders are arbitrary).
BORDER_PX = 2


def block_for(name: str) -> int:
    return BLOCK.get(name, DEFAULT_BLOCK)


def scored_mask(scene: RealScene) -> np.ndarray:
    """Truth present and the whole search range inside the right image."""
    m = np.isfinite(scene.truth)
    m[:, : scene.num_disparities] = False
    return m


def depth_metrics(scene: RealScene, disparity: np.ndarray) -> dict[str, float]:
    rig = scene.rig
    fb = rig.focal_px * rig.baseline
    m = scored_mask(scene)
    dt = scene.truth[m].astype(np.float64)
    d = disparity[m].astype(np.float64)
    zt = fb / (dt + rig.doffs)
    ok = np.isfinite(d) & (d > 0) & (d + rig.doffs > 0)
    z = np.full(d.shape, np.inf)
    z[ok] = fb / (d[ok] + rig.doffs)
    rel = np.abs(z - zt) / zt
    out = {
        "pixels": float(m.sum()),
        "density": float(ok.mean()),
        "1px": float(np.mean(ok & (np.abs(d - dt) <= 1.0))),
        "step": float(np.mean(np.abs(z - zt) <= zt * zt / fb)),
        "1%": float(np.mean(rel <= 0.01)),
        "2%": float(np.mean(rel <= 0.02)),
        "5%": float(np.mean(rel <= 0.05)),
        "median": float(np.median(rel)),
        "p95": float(np.percentile(rel, 95, method="higher")),  # a missing pixel is an infinite error
    }
    lo, hi = zt.min(), zt.max()
    edges = np.linspace(lo, hi, 4)
    for i, band in enumerate(("near", "mid", "far")):
        sel = (zt >= edges[i]) & ((zt <= edges[i + 1]) if i == 2 else (zt < edges[i + 1]))
        out[f"5%_{band}"] = float(np.mean(rel[sel] <= 0.05)) if sel.any() else float("nan")
    return out


def cloud_metric(scene: RealScene, disparity: np.ndarray) -> float:
    m = np.isfinite(scene.truth) & np.isfinite(disparity) & (disparity > 0)
    if not m.any():
        return float("nan")
    q = scene.rig.Q
    p = reproject_image_to_3d(np.where(m, disparity, 0).astype(np.float32), q)[m].astype(np.float64)
    pt = reproject_image_to_3d(np.where(m, scene.truth, 0).astype(np.float32), q)[m].astype(np.float64)
    err = np.linalg.norm(p - pt, axis=1) / np.linalg.norm(pt, axis=1)
    return float(np.mean(err <= 0.02))


@dataclass
class GEDScore:
    cells: int = 0  # measured cells with truth
    passed: int = 0
    passed_min: int = 0  # against the truth's minimum
    passed_like: int = 0  # the map's cell value over only the edge pixels that have truth
    errors: list[float] = field(default_factory=list)
    # The same error against the truth of the cell moved by up to BORDER_PX px across its
    # borders: 0 when the map's value lies between the truths of the cell grown and shrunk by
    # BORDER_PX px (border_truth), else the distance to the nearer of the two.
    border_errors: list[float] = field(default_factory=list)
    passed_border: int = 0
    unmeasured: list[tuple[int, int]] = field(default_factory=list)
    unreachable: list[tuple[int, int]] = field(default_factory=list)
    no_truth: int = 0
    # Cells off by more than FAR_OFF: (row, col, map m, truth m, truth minimum m, share of
    # the cell's reached edge pixels with truth, the map's value over those pixels alone m,
    # the truths of the cell grown and shrunk by BORDER_PX px m).
    far_off: list[tuple[int, int, float, float, float, float, float, float, float]] = field(default_factory=list)

    @property
    def share(self) -> float:
        return self.passed / self.cells if self.cells else float("nan")

    @property
    def share_like(self) -> float:
        return self.passed_like / self.cells if self.cells else float("nan")

    @property
    def share_border(self) -> float:
        return self.passed_border / self.cells if self.cells else float("nan")

    @property
    def share_min(self) -> float:
        return self.passed_min / self.cells if self.cells else float("nan")


def cell_slices(h: int, w: int, rows: int, cols: int) -> list[tuple[int, int, slice, slice]]:
    # numpy.array_split's cells, as grid_reduce splits them.
    ys = np.cumsum([0] + [len(a) for a in np.array_split(np.arange(h), rows)])
    xs = np.cumsum([0] + [len(a) for a in np.array_split(np.arange(w), cols)])
    return [(r, c, slice(ys[r], ys[r + 1]), slice(xs[c], xs[c + 1])) for r in range(rows) for c in range(cols)]


def border_truth(
    truth_depth: np.ndarray, edges: np.ndarray, ys: slice, xs: slice, blind: int, pad: int
) -> tuple[float, float]:
    """The truth (1st percentile of the true depth over the reached edge pixels with truth)
    of the cell grown by ``pad`` px on every side and of the cell shrunk by ``pad`` px: the
    nearest and farthest value a map may read when an outline moves up to ``pad`` px across
    the cell's borders. NaN where the shrunk or grown cell holds no such pixel."""
    h, w = truth_depth.shape
    out = []
    for grow in (pad, -pad):
        y0, y1 = max(0, ys.start - grow), min(h, ys.stop + grow)
        x0, x1 = max(blind, xs.start - grow), min(w, xs.stop + grow)
        if y1 <= y0 or x1 <= x0:
            out.append(float("nan"))
            continue
        t = truth_depth[y0:y1, x0:x1][edges[y0:y1, x0:x1] & np.isfinite(truth_depth[y0:y1, x0:x1])]
        out.append(float(np.percentile(t, TRUTH_PERCENTILE)) if t.size else float("nan"))
    return out[0], out[1]


def ged_metrics(scene: RealScene, mapper: GEDMapper) -> tuple[GEDScore, object]:
    ged = mapper.compute(scene.left, scene.right)
    zt_img = scene.truth_depth
    fb = scene.rig.focal_px * scene.rig.baseline
    score = GEDScore()
    h, w = zt_img.shape
    blind = mapper.num_disparities + mapper.block_size // 2
    # Diagnostic for sparse truth (laser scans, KITTI's Velodyne): the same cell value made
    # only from the edge pixels that have truth, so both sides see the same surfaces.
    like = cell_low_percentile(
        np.where(np.isfinite(zt_img), ged.edge_depth, mapper.far).astype(np.float32),
        mapper.rows,
        mapper.cols,
        percentile=mapper.cell_percentile,
        min_pixels=mapper.min_edge_pixels,
        far=mapper.far,
    )
    reach = search_reach(
        w, mapper.cols, num_disparities=mapper.num_disparities, block_size=mapper.block_size, reference=mapper.reference
    )
    for r, c, ys, xs in cell_slices(h, w, mapper.rows, mapper.cols):
        # Out of the search's reach: most of the cell lies in the strip of the left view with
        # no right-image partner for the whole search.
        if not reach[c]:
            score.unreachable.append((r, c))
        if not ged.measured[r, c]:
            score.unmeasured.append((r, c))
            continue
        # Truth over the cell's edge pixels that the search reaches (the columns of the left
        # view's blind strip have no depth for any matcher with this range).
        seen = np.arange(xs.start, xs.stop) >= blind
        reached = ged.edges[ys, xs] & seen[None, :]
        truth = zt_img[ys, xs][reached & np.isfinite(zt_img[ys, xs])]
        if truth.size == 0:
            score.no_truth += 1
            continue
        t1, t0 = np.percentile(truth, TRUTH_PERCENTILE), truth.min()
        got = ged.min_depth[r, c]
        tol1 = max(CELL_TOLERANCE, t1 / fb)
        tol0 = max(CELL_TOLERANCE, t0 / fb)
        err = abs(got - t1) / t1
        score.cells += 1
        score.passed += err <= tol1
        score.passed_min += abs(got - t0) / t0 <= tol0
        score.passed_like += abs(like[r, c] - t1) / t1 <= tol1
        score.errors.append(err)
        lo, hi = border_truth(zt_img, ged.edges, ys, xs, blind, BORDER_PX)
        lo, hi = (t1 if np.isnan(lo) else min(lo, t1)), (t1 if np.isnan(hi) else max(hi, t1))
        if lo <= got <= hi:
            berr, bpass = 0.0, True
        else:
            ref = lo if got < lo else hi
            berr = abs(got - ref) / ref
            bpass = berr <= max(CELL_TOLERANCE, ref / fb)
        score.border_errors.append(berr)
        score.passed_border += bpass
        if err > FAR_OFF:
            cover = truth.size / max(1, int(reached.sum()))
            score.far_off.append((r, c, float(got), float(t1), float(t0), cover, float(like[r, c]), lo, hi))
    return score, ged


def mapper_for(scene: RealScene, matcher: str | None, options: dict) -> GEDMapper:
    # "Nothing found" well beyond the scene, so a cell left empty counts as a miss.
    far = 10.0 * float(np.nanmax(scene.truth_depth))
    kw = dict(num_disparities=scene.num_disparities, reference="left", far=far)
    if matcher is not None:
        kw["matcher"] = matcher
        kw["block_size"] = block_for(matcher)
    opts = dict(options)
    published = opts.pop("preset", None) == "published"
    kw.update(opts)
    return GEDMapper.as_published(scene.rig, **kw) if published else GEDMapper(scene.rig, **kw)


def parse_options(text: str) -> dict:
    out: dict = {}
    for item in filter(None, text.split(",")):
        k, _, v = item.partition("=")
        out[k] = (
            None
            if v == "None"
            else (
                v == "True"
                if v in ("True", "False")
                else (float(v) if "." in v else (int(v) if v.lstrip("-").isdigit() else v))
            )
        )
    return out


def fmt(v: float) -> str:
    return f"{100 * v:5.1f}" if np.isfinite(v) else "  n/a"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--matchers", default=",".join(DEFAULT_MATCHERS))
    parser.add_argument("--scenes", default=",".join(SCENE_NAMES))
    parser.add_argument("--ged-only", action="store_true")
    parser.add_argument("--depth-only", action="store_true")
    parser.add_argument(
        "--ged-options",
        default="",
        help="GEDMapper keyword options, e.g. lr_check=None,min_edge_pixels=1; preset=published for seed 000's settings",
    )
    parser.add_argument(
        "--ged-matchers", default=None, help="matchers for the GED table (default: GEDMapper's own, then --matchers)"
    )
    args = parser.parse_args()
    scenes = load_real_scenes(names=tuple(filter(None, args.scenes.split(","))))
    if not scenes:
        sys.exit(
            f"no real scenes with ground truth found under {data_root()} (set STEREORS_TEST_DATA to the data folder)"
        )
    print(
        f"{len(scenes)} real scenes: "
        + ", ".join(
            f"{s.name} ({s.left.shape[1]}x{s.left.shape[0]}, search {s.num_disparities}, "
            f"{'calib' if s.calibrated else 'nominal rig'})"
            for s in scenes
        )
    )
    names = []
    for n in filter(None, args.matchers.split(",")):
        if n in MATCHERS:
            names.append(n)
        else:
            print(f"skipped matcher {n!r}: not registered (stereors.matching.MATCHERS)")
    if not args.ged_only:
        depth_table(scenes, names)
    if not args.depth_only:
        ged_names: list[str | None] = [None]
        if args.ged_matchers is not None:
            ged_names = [
                None if n == "default" else n
                for n in filter(None, args.ged_matchers.split(","))
                if n == "default" or n in MATCHERS
            ]
        ged_table(scenes, ged_names, parse_options(args.ged_options))


def depth_table(scenes: list[RealScene], names: list[str]) -> None:
    print(
        "\nDEPTH (% of scored truth pixels; median / p95 relative depth error in %; cloud = % of reconstructed points within 2 %)"
    )
    print(
        f"{'matcher':14s} {'scene':13s} {'dens':>5s} {'1px':>5s} {'step':>5s} {'1%':>5s} {'2%':>5s} {'5%':>5s} "
        f"{'med':>5s} {'p95':>6s} {'near':>5s} {'mid':>5s} {'far':>5s} {'cloud':>5s} {'s':>5s}"
    )
    for name in names:
        pooled = {"pixels": 0.0, "1px": 0.0, "5%": 0.0, "step": 0.0}
        worst_1px = 1.0
        for s in scenes:
            fn = MATCHERS[name]
            t0 = time.perf_counter()
            d = fn(s.num_disparities, block_for(name))(_gray(s.left, "left"), _gray(s.right, "right"))
            dt = time.perf_counter() - t0
            d = np.where(np.isfinite(d) & (d > 0), d, np.nan).astype(np.float32)
            m = depth_metrics(s, d)
            cl = cloud_metric(s, d)
            for k in ("1px", "5%", "step"):
                pooled[k] += m[k] * m["pixels"]
            pooled["pixels"] += m["pixels"]
            worst_1px = min(worst_1px, m["1px"])
            med = 100 * m["median"]
            p95 = 100 * m["p95"]
            print(
                f"{name:14s} {s.name:13s} {fmt(m['density'])} {fmt(m['1px'])} {fmt(m['step'])} {fmt(m['1%'])} {fmt(m['2%'])} "
                f"{fmt(m['5%'])} {med:5.1f} {p95:6.1f} {fmt(m['5%_near'])} {fmt(m['5%_mid'])} {fmt(m['5%_far'])} {fmt(cl)} {dt:5.2f}"
            )
        n = pooled["pixels"]
        print(
            f"{name:14s} {'POOLED':13s} {'':5s} {fmt(pooled['1px'] / n)} {fmt(pooled['step'] / n)} {'':5s} {'':5s} {fmt(pooled['5%'] / n)}"
            f"   worst scene 1px {fmt(worst_1px)}"
        )


def ged_table(scenes: list[RealScene], names: list[str | None], options: dict) -> None:
    print(
        f"\nGED (reference left; truth = {TRUTH_PERCENTILE:g}st percentile / minimum of the true edge depth per cell; "
        f"pass = within max(5 %, one disparity pixel's depth step)); options {options or 'GEDMapper defaults'}"
    )
    print(
        f"{'matcher':14s} {'scene':13s} {'cells':>5s} {'pass%':>6s} {'min%':>6s} {'like%':>6s} {'median%':>7s} {'worst%':>7s} {'bord%':>6s} {'bworst':>6s} {'unmeas':>6s} {'notruth':>7s}  unmeasured cells"
    )
    for name in names:
        total = passed = passed_min = passed_like = passed_border = 0
        worst_all, worst_scene, worst_border = 0.0, 1.0, 0.0
        label = "default" if name is None else name
        for s in scenes:
            mapper = mapper_for(s, name, options)
            score, _ = ged_metrics(s, mapper)
            total += score.cells
            passed += score.passed
            passed_min += score.passed_min
            passed_like += score.passed_like
            passed_border += score.passed_border
            worst = max(score.errors) if score.errors else float("nan")
            bworst = max(score.border_errors) if score.border_errors else float("nan")
            worst_border = max(worst_border, bworst)
            worst_all = max(worst_all, worst)
            worst_scene = min(worst_scene, score.share)
            extra = sorted(set(score.unmeasured) - set(score.unreachable))
            note = f" NOT search-limited: {extra}" if extra else ""
            print(
                f"{label:14s} {s.name:13s} {score.cells:5d} {fmt(score.share):>6s} {fmt(score.share_min):>6s} {fmt(score.share_like):>6s} "
                f"{100 * float(np.median(score.errors)):7.1f} {100 * worst:7.1f} {fmt(score.share_border):>6s} {100 * bworst:6.1f} {len(score.unmeasured):6d} {score.no_truth:7d}  "
                f"{score.unmeasured}{note}"
            )
            for r, c, got, t1, t0, cover, lk, lo, hi in score.far_off:
                print(
                    f"{'':14s}   cell ({r}, {c}) off by > {100 * FAR_OFF:.0f} %: map {got:.3g} m, truth {t1:.3g} m "
                    f"(minimum {t0:.3g} m), truth on {100 * cover:.0f} % of its edge pixels, map over those {lk:.3g} m, "
                    f"truth with the borders moved by {BORDER_PX} px {lo:.3g}-{hi:.3g} m"
                )
        print(
            f"{label:14s} {'POOLED':13s} {total:5d} {fmt(passed / total):>6s} {fmt(passed_min / total):>6s} {fmt(passed_like / total):>6s} {'':7s} {100 * worst_all:7.1f} {fmt(passed_border / total):>6s} {100 * worst_border:6.1f}"
            f"   worst scene {fmt(worst_scene)}"
        )


if __name__ == "__main__":
    main()
