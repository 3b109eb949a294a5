//! MODE_SGBM (5 paths: left, top-left, top, top-right, then right) and MODE_HH (8 paths in
//! a top-down and a bottom-up pass). cv2 runs both on one core. Here each pass is a
//! wavefront (`wavefront`): rows go round-robin to the cores, and a row's four forward
//! paths (along the row and from the previous row) are computed in one sweep, block by
//! block, as soon as the previous row has finished the columns they read. The summation
//! order of cv2 is kept, so the numbers are the same on any thread count.

use super::block_sum::{BoxRules, BoxSum, HsumScratch};
use super::cost::PixelCost;
use super::memory::{page_start, row_stride, Workspace, PAGE_SLACK};
use super::paths_rows::{forward_block, right_path_and_decide, RowPath};
use super::setup::Setup;
use super::sweep::{sweep, CostWavefront, PathRows, COST_READY};
use super::wavefront::{self, SharedRows};
use super::winner::{decide_block, RightMap, RowDecider};
use crate::error::Result;
use ndarray::Array2;

/// Per-thread buffers.
struct Scratch<S> {
    hsum: HsumScratch<S>,
    row: RowPath,
    map: RightMap,
}

pub fn run<C: PixelCost>(cost: &C, st: &Setup, hh: bool, ws: &mut Workspace, reserve: usize) -> Result<Array2<i16>> {
    let g = st.geom;
    let (h, w, nd, w1) = (g.height, g.width, g.nd, g.width1);
    let n = w1 * nd;
    let sums = BoxSum::new(cost, (st.sw2, st.sh2), st.p2_init, BoxRules::Full, 0);
    let t = wavefront::threads(h);
    // H rows: the 2*SH2+1 a cost row reads, and one per other thread (rows on other threads
    // still read older ones; this thread's previous row is done).
    let ring_rows = 2 * st.sh2 + 1 + t;
    // C' and S rows: MODE_HH keeps the whole image (its second pass reads them again);
    // MODE_SGBM one C' and one S row per thread (row y reads C'(y-1), so at least two C').
    let sgbm_c_rows = t.max(2);
    let (c_rows, s_rows) = if hh { (h, h) } else { (sgbm_c_rows, t) };
    // MODE_SGBM's rows go in one buffer, at least `reserve` long: the speckle filter then
    // finds it idle and large enough for its labels (the part past the rows stays untouched
    // until then), as cv2's filter reuses its matcher buffer.
    // Rows `stride` apart, each buffer from a page boundary (see `row_stride`).
    let stride = row_stride(n);
    let mut work = if hh {
        Vec::new()
    } else {
        let len = (ring_rows + c_rows + s_rows) * stride + PAGE_SLACK;
        ws.take(len.max(reserve), "MODE_SGBM buffers")?
    };
    let (mut ring_buf, mut c_buf, mut s_buf) = if hh {
        (
            ws.take(ring_rows * stride + PAGE_SLACK, "horizontal sums")?,
            ws.take(c_rows * stride + PAGE_SLACK, "MODE_HH cost volume")?,
            ws.take(s_rows * stride + PAGE_SLACK, "MODE_HH path sums")?,
        )
    } else {
        (Vec::new(), Vec::new(), Vec::new())
    };
    let (ring_part, c_part, s_part) = if hh {
        (
            page_start(&mut ring_buf),
            page_start(&mut c_buf),
            page_start(&mut s_buf),
        )
    } else {
        let (ring, rest) = page_start(&mut work).split_at_mut(ring_rows * stride);
        let (c, rest) = rest.split_at_mut(c_rows * stride);
        (ring, c, &mut rest[..s_rows * stride])
    };
    let mut paths = PathRows::new(w1, nd, 3, 1)?;
    let mut out = Array2::<i16>::zeros((h, w));
    let out_rows = SharedRows::new(out.as_slice_mut().expect("fresh array is contiguous"), w);
    {
        let (ring, cbuf, sbuf) = (
            SharedRows::with_stride(ring_part, n, stride),
            SharedRows::with_stride(c_part, n, stride),
            SharedRows::with_stride(s_part, n, stride),
        );
        let init = || Scratch {
            hsum: HsumScratch::default(),
            row: RowPath::new(nd),
            map: RightMap::default(),
        };
        let (c_slot, s_slot) = (
            |y: usize| if hh { y } else { y % sgbm_c_rows },
            |y: usize| if hh { y } else { y % t },
        );
        {
            let shared = paths.share();
            let costs = CostWavefront {
                sums: &sums,
                ring: &ring,
                ring_rows,
                c_rows: &cbuf,
                c_slot,
            };
            wavefront::run(h, init, |sc, y, sync| {
                // SAFETY: ring_rows = 2*SH2 + 1 + t (see CostWavefront::row). C' slot
                // y % max(t, 2) (or y) is next written by row y+t (or y+2 on one thread) on
                // this thread, after row y is done and after row y+1 (its other reader) has
                // published its own C' row, which that write waits for. S slot y % t (or y)
                // is row y's until this thread's next row.
                let c = &*unsafe { costs.row(y, &mut sc.hsum, sync) };
                // SAFETY: S slot y % t (or y) is row y's until this thread's next row (above).
                let s = unsafe { sbuf.get_mut(s_slot(y), 0..n) };
                sc.row.reset();
                sweep(y, &shared, sync, w1, false, |b| {
                    forward_block(c, s, b, &mut sc.row, true, &st.pen)
                });
                if !hh {
                    // SAFETY: output row y is written by row y only.
                    let o = unsafe { out_rows.get_mut(y, 0..w) };
                    right_path_and_decide(c, s, &st.pen, o, &st.decision, &mut sc.map);
                }
            });
        }
        if hh {
            paths.reset();
            let shared = paths.share();
            wavefront::run(h, init, |sc, i, sync| {
                let y = h - 1 - i;
                // SAFETY: the first pass is over; row y of C', S and the output is this row's.
                let (c, s, o) = unsafe { (cbuf.get(y, 0..n), sbuf.get_mut(y, 0..n), out_rows.get_mut(y, 0..w)) };
                sync.publish(i, COST_READY);
                sc.row.reset();
                // each block's columns are complete after its sweep: decided while in cache
                let mut decide = RowDecider::new(&st.decision, &mut sc.map, o);
                sweep(i, &shared, sync, w1, true, |b| {
                    let (xa, xe) = (b.xa, b.xe);
                    forward_block(c, s, b, &mut sc.row, false, &st.pen);
                    decide_block(s, xa, xe, &mut decide);
                });
                decide.finish();
            });
        }
    }
    for b in [work, ring_buf, c_buf, s_buf] {
        if b.capacity() > 0 {
            ws.give(b);
        }
    }
    Ok(out)
}
