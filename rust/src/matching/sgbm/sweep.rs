//! The path rows a wavefront pass hands from row to row, and the block-by-block sweep of
//! one row. A row's paths from the previous row read that row's columns x - reach ..=
//! x + reach (reach 1 for the diagonal directions of MODE_SGBM/HH, 0 for MODE_HH4's
//! vertical path), so a block waits until the previous row is `reach` columns past it.

use super::block_sum::{BoxSum, HsumScratch};
use super::cost::PixelCost;
use super::path::reset_row;
use super::paths_rows::Block;
use super::wavefront::{self, SharedRows};
use crate::error::Result;

/// Mark of a row whose cost row C' is ready; `COST_READY + n`: n columns of its sweep done.
pub const COST_READY: usize = 1;

/// Columns per block of a sweep: a row waits for the previous row at most once per block,
/// and follows it about a block behind.
const BLOCK_COLUMNS: usize = 32;

/// Two padded path rows (pass row i writes `i % 2` while row i+1 reads it) of
/// `width1 + 2 * reach` columns (columns of "no predecessor" at each side), each column
/// `dirs` paths of `nd + 2` values with the MAX guards, and their minima.
pub struct PathRows {
    paths: Vec<i16>,
    minima: Vec<i16>,
    nd: usize,
    dirs: usize,
    reach: usize,
}

impl PathRows {
    pub fn new(width1: usize, nd: usize, dirs: usize, reach: usize) -> Result<Self> {
        let cols = width1 + 2 * reach;
        let mut p = PathRows {
            paths: super::memory::alloc_i16(2 * cols * dirs * (nd + 2), "path rows")?,
            minima: vec![0; 2 * cols * dirs],
            nd,
            dirs,
            reach,
        };
        p.reset();
        Ok(p)
    }

    /// No predecessor anywhere: the state before a pass's first row.
    pub fn reset(&mut self) {
        self.paths.chunks_mut(self.nd + 2).for_each(reset_row);
        self.minima.fill(0);
    }

    /// The rows shared by the threads of one pass.
    pub fn share(&mut self) -> SharedPaths<'_> {
        let col = self.dirs * (self.nd + 2);
        let (lp, lm) = (self.paths.len() / 2, self.minima.len() / 2);
        SharedPaths {
            paths: SharedRows::new(&mut self.paths, lp),
            minima: SharedRows::new(&mut self.minima, lm),
            col,
            dirs: self.dirs,
            reach: self.reach,
        }
    }
}

/// Shared views of [`PathRows`] during a pass.
pub struct SharedPaths<'a> {
    paths: SharedRows<'a>,
    minima: SharedRows<'a>,
    col: usize,
    dirs: usize,
    reach: usize,
}

impl SharedPaths<'_> {
    /// The block `[xa, xe)` of pass row `i`, reading row i-1's padded columns
    /// `xa..xe + 2 * reach`.
    ///
    /// # Safety
    /// Row i-1 has finished the columns read (those inside the image), and row i+1 has not
    /// reached this block (it waits for this row), so no other thread writes what is read
    /// or touches what is written.
    unsafe fn block(&self, i: usize, xa: usize, xe: usize, descending: bool) -> Block<'_> {
        let (r, w, col, k, reach) = ((i + 1) % 2, i % 2, self.col, self.dirs, self.reach);
        // SAFETY: the caller's promise above.
        unsafe {
            Block {
                prev: self.paths.get(r, xa * col..(xe + 2 * reach) * col),
                m_prev: self.minima.get(r, xa * k..(xe + 2 * reach) * k),
                cur: self.paths.get_mut(w, (xa + reach) * col..(xe + reach) * col),
                m_cur: self.minima.get_mut(w, (xa + reach) * k..(xe + reach) * k),
                xa,
                xe,
                descending,
            }
        }
    }
}

/// Sweeps pass row `i` of a row `width1` columns wide in blocks (from the right with
/// `descending`): each block waits until row i-1 is `reach` columns past it, then
/// `kernel` computes it; the row's progress is published after each block.
pub fn sweep(
    i: usize,
    paths: &SharedPaths<'_>,
    sync: &wavefront::Progress,
    width1: usize,
    descending: bool,
    mut kernel: impl FnMut(Block<'_>),
) {
    for a in (0..width1).step_by(BLOCK_COLUMNS) {
        let e = (a + BLOCK_COLUMNS).min(width1);
        if i > 0 {
            sync.wait(i - 1, COST_READY + (e + paths.reach).min(width1));
        }
        let (xa, xe) = if descending { (width1 - e, width1 - a) } else { (a, e) };
        // SAFETY: row i-1 is done up to `reach` columns past this block (just waited for),
        // and row i+1 waits for this row in the same way.
        kernel(unsafe { paths.block(i, xa, xe, descending) });
        sync.publish(i, COST_READY + e);
    }
}

/// The cost rows of a top-down wavefront: H rows in a ring of `ring_rows` slots (row k in
/// slot k % ring_rows), C' rows in `c_rows`, row y in slot `c_slot(y)`.
pub struct CostWavefront<'r, 'b, 'c, C: PixelCost, F: Fn(usize) -> usize> {
    pub sums: &'r BoxSum<'c, C>,
    pub ring: &'r SharedRows<'b>,
    pub ring_rows: usize,
    pub c_rows: &'r SharedRows<'b>,
    pub c_slot: F,
}

impl<C: PixelCost, F: Fn(usize) -> usize> CostWavefront<'_, '_, '_, C, F> {
    /// C'(y): the H rows only row y needs, then (after row y-1's COST_READY mark) its C' row
    /// from C'(y-1); publishes row y's COST_READY.
    ///
    /// # Safety
    /// `ring_rows >= 2 * SH2 + 1 + T` (T threads of the pass, row y on thread y % T), and
    /// C' slot `c_slot(y)` is reused only by rows on this thread or by rows waiting for row
    /// y's mark. An H row k is last read by row k + SH2 + 1; its slot is next written by
    /// row Y = k + ring_rows - SH2 before Y waits for anything, when this thread has done row
    /// Y - T and so (through the marks) every row up to Y - T >= k + SH2 + 1 has its C'
    /// row. Nothing else touches row y's C' slot while it is written.
    #[allow(clippy::mut_from_ref)]
    pub unsafe fn row(
        &self,
        y: usize,
        scratch: &mut HsumScratch<C::Scratch>,
        sync: &wavefront::Progress,
    ) -> &mut [i16] {
        let n = self.sums.row_len();
        let (ring, ring_rows) = (self.ring, self.ring_rows);
        for k in self.sums.new_hsum_rows(y) {
            // SAFETY: the caller's promise above (H slot k % ring_rows is free).
            let hk = unsafe { ring.get_mut(k % ring_rows, 0..n) };
            self.sums.hsum_row(k, scratch, hk);
        }
        if y > 0 {
            sync.wait(y - 1, COST_READY);
        }
        let prev: &[i16] = if y > 0 {
            // SAFETY: the caller's promise above (C'(y-1) is published and not rewritten).
            unsafe { self.c_rows.get((self.c_slot)(y - 1), 0..n) }
        } else {
            &[]
        };
        let prev = Some(prev);
        // SAFETY: the caller's promise above (row y's C' slot is its own while written).
        let c = unsafe { self.c_rows.get_mut((self.c_slot)(y), 0..n) };
        // SAFETY: the caller's promise above (the H rows read are not rewritten yet).
        let hsum = |k: usize| unsafe { ring.get(k % ring_rows, 0..n) };
        self.sums.cost_row(y, prev, hsum, c);
        sync.publish(y, COST_READY);
        c
    }
}
