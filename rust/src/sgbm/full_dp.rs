//! MODE_SGBM (5 paths: left, top-left, top, top-right, then right) and MODE_HH (8 paths in
//! a top-down and a bottom-up pass). cv2 runs both on one core. Here each pass is a
//! wavefront (`wavefront`): rows go round-robin to the cores, and a row's four forward
//! paths (along the row and from the previous row) are computed in one sweep, block by
//! block, as soon as the previous row has finished the columns they read. The summation
//! order of cv2 is kept, so the numbers are the same on any thread count.

use super::block_sum::{BoxRules, BoxSum, HsumScratch};
use super::paths_rows::{forward_block, path_column_len, reset_path_row, right_path_and_decide, Block, RowPath};
use super::wavefront::{self, SharedRows};
use super::winner::{decide_row, RightMap};
use super::Setup;
use crate::error::Result;
use ndarray::{Array2, ArrayView3};

/// Columns per block of a forward sweep: a row waits for the previous row at most once per
/// block, and follows it two blocks behind.
const BLOCK_COLUMNS: usize = 32;

/// Mark of a row whose cost row C' is ready; `COST_READY + n`: n columns of its sweep done.
const COST_READY: usize = 1;

/// Per-thread buffers.
struct Scratch {
    hsum: HsumScratch,
    row: RowPath,
    map: RightMap,
}

/// The path rows a pass hands from row to row: two padded rows (row i writes `i % 2` while
/// row i+1 reads it) and their minima.
struct PathRows {
    paths: Vec<i16>,
    minima: Vec<i16>,
    nd: usize,
}

impl PathRows {
    fn new(width1: usize, nd: usize) -> Result<Self> {
        let len = (width1 + 2) * path_column_len(nd);
        let mut p = PathRows { paths: super::alloc_i16(2 * len, "path rows")?, minima: vec![0; 2 * (width1 + 2) * 3], nd };
        p.reset();
        Ok(p)
    }

    fn reset(&mut self) {
        reset_path_row(&mut self.paths, self.nd);
        self.minima.fill(0);
    }
}

/// Shared views of [`PathRows`] during a pass.
struct SharedPaths<'a> {
    paths: SharedRows<'a>,
    minima: SharedRows<'a>,
    col: usize,
}

impl<'a> SharedPaths<'a> {
    fn new(p: &'a mut PathRows) -> Self {
        let col = path_column_len(p.nd);
        let (lp, lm) = (p.paths.len() / 2, p.minima.len() / 2);
        SharedPaths { paths: SharedRows::new(&mut p.paths, lp), minima: SharedRows::new(&mut p.minima, lm), col }
    }

    /// The block `[xa, xe)` of pass row `i`, reading row i-1's paths (columns xa-1..=xe).
    ///
    /// # Safety
    /// Row i-1 has finished columns xa-1..=xe (those inside the image), and row i+1 has not
    /// passed column xa-2 (it waits for this row), so no other thread writes what is read
    /// or touches what is written.
    unsafe fn block(&self, i: usize, xa: usize, xe: usize, descending: bool) -> Block<'_> {
        let (r, w) = ((i + 1) % 2, i % 2);
        let col = self.col;
        // SAFETY: the caller's promise above.
        unsafe {
            Block {
                prev: self.paths.get(r, xa * col..(xe + 2) * col),
                m_prev: self.minima.get(r, xa * 3..(xe + 2) * 3),
                cur: self.paths.get_mut(w, (xa + 1) * col..(xe + 1) * col),
                m_cur: self.minima.get_mut(w, (xa + 1) * 3..(xe + 1) * 3),
                xa,
                xe,
                descending,
            }
        }
    }
}

/// Sweeps pass row `i` in blocks: waits for row i-1 to be one column past each block,
/// then computes the block's four paths into `s`.
#[allow(clippy::too_many_arguments)]
fn sweep(i: usize, c: &[i16], s: &mut [i16], paths: &SharedPaths<'_>, sync: &wavefront::Sync, width1: usize, descending: bool, fresh: bool, st: &Setup, row: &mut RowPath) {
    row.reset();
    for a in (0..width1).step_by(BLOCK_COLUMNS) {
        let e = (a + BLOCK_COLUMNS).min(width1);
        if i > 0 {
            sync.wait(i - 1, COST_READY + (e + 1).min(width1));
        }
        let (xa, xe) = if descending { (width1 - e, width1 - a) } else { (a, e) };
        // SAFETY: row i-1 has done the columns up to one past this block (just waited for),
        // and row i+1 waits for this row in the same way.
        let b = unsafe { paths.block(i, xa, xe, descending) };
        forward_block(c, s, b, row, fresh, &st.pen);
        sync.publish(i, COST_READY + e);
    }
}

pub fn run(left: ArrayView3<u8>, right: ArrayView3<u8>, st: &Setup, hh: bool) -> Result<Array2<i16>> {
    let g = st.geom;
    let (h, w, nd, w1) = (g.height, g.width, g.nd, g.width1);
    let n = w1 * nd;
    let sums = BoxSum::new(left, right, g, st.ftz, (st.sw2, st.sh2), st.p2_init, BoxRules::Full, 0);
    let t = wavefront::threads(h);
    // H rows: a row's own new one, the 2*SH2+1 its cost row reads, and one per other thread
    // (rows still reading older ones).
    let ring_rows = 2 * st.sh2 + 2 + t;
    // C' and S rows: MODE_HH keeps the whole image (its second pass reads them again);
    // MODE_SGBM a ring of C' rows (row y reads C'(y-1)) and one S row per thread.
    let (c_rows, s_rows) = if hh { (h, h) } else { (t + 1, t) };
    let mut ring = super::alloc_i16(ring_rows * n, "horizontal sums")?;
    let mut cbuf = super::alloc_i16(c_rows * n, if hh { "MODE_HH cost volume" } else { "cost rows" })?;
    let mut sbuf = super::alloc_i16(s_rows * n, if hh { "MODE_HH path sums" } else { "path sums" })?;
    let mut paths = PathRows::new(w1, nd)?;
    let mut out = Array2::<i16>::zeros((h, w));
    let out_rows = SharedRows::new(out.as_slice_mut().expect("fresh array is contiguous"), w);
    let (ring, cbuf, sbuf) = (SharedRows::new(&mut ring, n), SharedRows::new(&mut cbuf, n), SharedRows::new(&mut sbuf, n));
    let init = || Scratch { hsum: HsumScratch::default(), row: RowPath::new(nd), map: RightMap::default() };
    let (c_slot, s_slot) = (|y: usize| if hh { y } else { y % (t + 1) }, |y: usize| if hh { y } else { y % t });
    {
        let shared = SharedPaths::new(&mut paths);
        wavefront::run(h, init, |sc, y, sync| {
            // SAFETY (all the accesses below): H row k lives in slot k % ring_rows; it is
            // written by the one row that first needs it, and its slot is reused only after
            // every row reading it has its cost row (t rows back, ordered by the COST_READY
            // marks). C' slot and S slot of row y belong to row y until rows t later, which
            // are on this thread or wait for this row's cost mark.
            for k in sums.new_hsum_rows(y) {
                sums.hsum_row(k, &mut sc.hsum, unsafe { ring.get_mut(k % ring_rows, 0..n) });
            }
            if y > 0 {
                sync.wait(y - 1, COST_READY);
            }
            let prev: &[i16] = if y > 0 { unsafe { cbuf.get(c_slot(y - 1), 0..n) } } else { &[] };
            let c = unsafe { cbuf.get_mut(c_slot(y), 0..n) };
            sums.cost_row(y, prev, |k| unsafe { ring.get(k % ring_rows, 0..n) }, c);
            sync.publish(y, COST_READY);
            let c = &*c;
            let s = unsafe { sbuf.get_mut(s_slot(y), 0..n) };
            sweep(y, c, s, &shared, sync, w1, false, true, st, &mut sc.row);
            if !hh {
                let o = unsafe { out_rows.get_mut(y, 0..w) };
                right_path_and_decide(c, s, &st.pen, o, &st.decision, &mut sc.map);
            }
        });
    }
    if hh {
        paths.reset();
        let shared = SharedPaths::new(&mut paths);
        wavefront::run(h, init, |sc, i, sync| {
            let y = h - 1 - i;
            // SAFETY: the first pass is over; row y of C', S and the output is this row's.
            let (c, s, o) = unsafe { (cbuf.get(y, 0..n), sbuf.get_mut(y, 0..n), out_rows.get_mut(y, 0..w)) };
            sync.publish(i, COST_READY);
            sweep(i, c, s, &shared, sync, w1, true, false, st, &mut sc.row);
            decide_row(s, o, &st.decision, &mut sc.map);
        });
    }
    Ok(out)
}
