//! MODE_HH4: four paths (top, bottom, left, right, summed in that order) over a full-image
//! cost volume. cv2 builds the volume in 8 column ranges that each start their sums afresh
//! (its multi-threaded split; this matters only once sums saturate) and never accumulates
//! the bottom SH2 rows (docs/dropins.md §3.4); both are reproduced. Both vertical passes are wavefronts
//! over the rows (`wavefront`, `sweep`); the horizontal paths and decisions of a row follow
//! its bottom-up sweep while the row is in cache, each column decided as its last path (from
//! the right) completes its sum.

use super::block_sum::{BoxRules, BoxSum, HsumScratch};
use super::cost::PixelCost;
use super::memory::{page_start, row_stride, Workspace, PAGE_SLACK};
use super::paths_rows::{horizontal, right_path_and_decide, vertical_block};
use super::setup::Setup;
use super::sweep::{sweep, CostWavefront, PathRows, COST_READY};
use super::wavefront::{self, SharedRows};
use super::winner::RightMap;
use crate::error::Result;
use ndarray::Array2;

/// cv2's `parallel_for_(..., nstripes = 8)` over the computed columns.
const COLUMN_RANGES: usize = 8;

/// cv2's stripe boundaries: stripe i starts at floor((i * len + nstripes/2) / nstripes).
pub fn column_ranges(width1: usize) -> Vec<(usize, usize)> {
    let b = |i: usize| (i * width1 + COLUMN_RANGES / 2) / COLUMN_RANGES;
    (0..COLUMN_RANGES).map(|i| (b(i), b(i + 1))).collect()
}

pub fn run<C: PixelCost>(cost: &C, st: &Setup, ws: &mut Workspace) -> Result<Array2<i16>> {
    let g = st.geom;
    let (nd, w1, n, h, w) = (g.nd, g.width1, g.width1 * g.nd, g.height, g.width);
    let rules = BoxRules::Hh4 {
        ranges: column_ranges(w1),
    };
    let sums = BoxSum::new(cost, (st.sw2, st.sh2), st.p2_init, rules, 0);
    let t = wavefront::threads(h);
    // H rows: the 2*SH2+1 a cost row reads, and one per other thread.
    let ring_rows = 2 * st.sh2 + 1 + t;
    // Rows `stride` apart, each buffer from a page boundary (see `row_stride`).
    let stride = row_stride(n);
    let mut ring_buf = ws.take(ring_rows * stride + PAGE_SLACK, "horizontal sums")?;
    let mut c_buf = ws.take(h * stride + PAGE_SLACK, "MODE_HH4 cost volume")?;
    let mut s_buf = ws.take(h * stride + PAGE_SLACK, "MODE_HH4 path sums")?;
    let mut paths = PathRows::new(w1, nd, 1, 0)?;
    let mut out = Array2::<i16>::zeros((h, w));
    let out_rows = SharedRows::new(out.as_slice_mut().expect("fresh array is contiguous"), w);
    {
        let (ring, cbuf, sbuf) = (
            SharedRows::with_stride(page_start(&mut ring_buf), n, stride),
            SharedRows::with_stride(page_start(&mut c_buf), n, stride),
            SharedRows::with_stride(page_start(&mut s_buf), n, stride),
        );
        let pen = &st.pen;
        {
            // Top-down: cost rows and the path from the top.
            let shared = paths.share();
            let costs = CostWavefront {
                sums: &sums,
                ring: &ring,
                ring_rows,
                c_rows: &cbuf,
                c_slot: |y| y,
            };
            wavefront::run(h, HsumScratch::default, |sc, y, sync| {
                // SAFETY: ring_rows = 2*SH2 + 1 + t (see CostWavefront::row); C' and S rows y are
                // row y's alone.
                let c = &*unsafe { costs.row(y, sc, sync) };
                // SAFETY: S row y is row y's alone.
                let s = unsafe { sbuf.get_mut(y, 0..n) };
                sweep(y, &shared, sync, w1, false, |b| vertical_block(c, s, b, true, pen));
            });
        }
        paths.reset();
        let shared = paths.share();
        // Bottom-up: the path from the bottom, then each row's horizontal paths and decisions.
        wavefront::run(
            h,
            || (Vec::new(), RightMap::default()),
            |(buf, map), i, sync| {
                let y = h - 1 - i;
                // SAFETY: the first pass is over; row y of C', S and the output is this row's.
                let (c, s, o) = unsafe { (cbuf.get(y, 0..n), sbuf.get_mut(y, 0..n), out_rows.get_mut(y, 0..w)) };
                sync.publish(i, COST_READY);
                sweep(i, &shared, sync, w1, false, |b| vertical_block(c, s, b, false, pen));
                horizontal(c, s, nd, true, pen, buf);
                // the last path, from the right, with each column decided as its sum completes
                right_path_and_decide(c, s, pen, o, &st.decision, map);
            },
        );
    }
    for b in [ring_buf, c_buf, s_buf] {
        ws.give(b);
    }
    Ok(out)
}
