//! Row-level drivers of the path recurrence shared by the modes: a horizontal path along
//! one row (sequential in x), and the three paths from the previous row (from x-1, x and
//! x+1), which are independent across x and run in parallel.

use super::path::{reset_row, step, step3, Penalties};
use super::winner::{Decision, RightMap, RowDecider};
use rayon::prelude::*;

/// Columns per parallel task of the vertical step: enough work per task (a few hundred
/// disparity vectors) that scheduling costs stay small.
const COLUMNS_PER_TASK: usize = 32;

crate::multiversion!(pub fn horizontal(c: &[i16], s: &mut [i16], nd: usize, from_left: bool, pen: &Penalties, buf: &mut Vec<i16>) => horizontal_body);

/// Adds the horizontal path from the left (`from_left`) or from the right to `s`.
#[inline(always)]
fn horizontal_body(c: &[i16], s: &mut [i16], nd: usize, from_left: bool, pen: &Penalties, buf: &mut Vec<i16>) {
    buf.resize(2 * (nd + 2), 0);
    let (mut prev, mut cur) = buf.split_at_mut(nd + 2);
    reset_row(prev);
    reset_row(cur);
    let mut m = 0i16;
    let w1 = c.len() / nd.max(1);
    for i in 0..w1 {
        let x = if from_left { i } else { w1 - 1 - i };
        m = step(
            prev,
            m,
            &c[x * nd..(x + 1) * nd],
            cur,
            Some(&mut s[x * nd..(x + 1) * nd]),
            pen,
        );
        std::mem::swap(&mut prev, &mut cur);
    }
}

/// Path rows of the three vertical-ish directions: `(width1 + 2)` columns (one zero column
/// each side for predecessors outside the image) x 3 directions x `(nd + 2)` padded values.
pub struct VerticalRows {
    nd: usize,
    width1: usize,
    prev: Vec<i16>,
    cur: Vec<i16>,
    m_prev: Vec<i16>,
    m_cur: Vec<i16>,
}

impl VerticalRows {
    pub fn new(width1: usize, nd: usize) -> crate::Result<Self> {
        let n = (width1 + 2) * 3 * (nd + 2);
        let mut v = VerticalRows {
            nd,
            width1,
            prev: super::alloc_i16(n, "path rows")?,
            cur: super::alloc_i16(n, "path rows")?,
            m_prev: vec![0; (width1 + 2) * 3],
            m_cur: vec![0; (width1 + 2) * 3],
        };
        v.reset();
        Ok(v)
    }

    /// No predecessor row (the start of a pass).
    pub fn reset(&mut self) {
        for buf in [&mut self.prev, &mut self.cur] {
            buf.chunks_mut(self.nd + 2).for_each(reset_row);
        }
        self.m_prev.fill(0);
        self.m_cur.fill(0);
    }

    /// One row: `s[x] += L1, L2, L3` in that order (predecessors at x-1, x, x+1 of the
    /// previous row of the pass), then this row becomes the previous one.
    pub fn advance(&mut self, c: &[i16], s: &mut [i16], pen: &Penalties) {
        let (nd, w1) = (self.nd, self.width1);
        let col = 3 * (nd + 2);
        let prev = &self.prev[..];
        let m_prev = &self.m_prev[..];
        let cur = &mut self.cur[col..(w1 + 1) * col];
        let m_cur = &mut self.m_cur[3..(w1 + 1) * 3];
        cur.par_chunks_mut(col * COLUMNS_PER_TASK)
            .zip(m_cur.par_chunks_mut(3 * COLUMNS_PER_TASK))
            .zip(c.par_chunks(nd * COLUMNS_PER_TASK))
            .zip(s.par_chunks_mut(nd * COLUMNS_PER_TASK))
            .enumerate()
            .for_each(|(t, (((cur, m_cur), c), s))| vertical_chunk(prev, m_prev, c, s, cur, m_cur, t * COLUMNS_PER_TASK, nd, pen));
        std::mem::swap(&mut self.prev, &mut self.cur);
        std::mem::swap(&mut self.m_prev, &mut self.m_cur);
    }
}

crate::multiversion!(fn vertical_chunk(prev: &[i16], m_prev: &[i16], c: &[i16], s: &mut [i16], cur: &mut [i16], m_cur: &mut [i16], x0: usize, nd: usize, pen: &Penalties) => vertical_chunk_body);

/// The three vertical-ish paths for the columns `x0..` of one task.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn vertical_chunk_body(prev: &[i16], m_prev: &[i16], c: &[i16], s: &mut [i16], cur: &mut [i16], m_cur: &mut [i16], x0: usize, nd: usize, pen: &Penalties) {
    let col = 3 * (nd + 2);
    let pad = nd + 2;
    for (j, ((cx, sx), (cur, m_cur))) in c.chunks_exact(nd).zip(s.chunks_exact_mut(nd)).zip(cur.chunks_exact_mut(col).zip(m_cur.chunks_exact_mut(3))).enumerate() {
        let x = x0 + j; // padded predecessor column of direction k: x + k
        let q = |k: usize| &prev[(x + k) * col + k * pad..(x + k) * col + (k + 1) * pad];
        let (o1, rest) = cur.split_at_mut(pad);
        let (o2, o3) = rest.split_at_mut(pad);
        let m = step3([q(0), q(1), q(2)], [m_prev[x * 3], m_prev[(x + 1) * 3 + 1], m_prev[(x + 2) * 3 + 2]], cx, [o1, o2, o3], sx, pen);
        m_cur.copy_from_slice(&m);
    }
}

crate::multiversion!(pub fn right_path_and_decide(c: &[i16], s: &mut [i16], pen: &Penalties, out: &mut [i16], dec: &Decision, map: &mut RightMap) => right_path_and_decide_body);

/// MODE_SGBM's last path (from the right) fused with the decisions, as cv2 does: each
/// column is decided as soon as its sum is complete.
#[inline(always)]
fn right_path_and_decide_body(c: &[i16], s: &mut [i16], pen: &Penalties, out: &mut [i16], dec: &Decision, map: &mut RightMap) {
    let nd = dec.nd;
    let mut prev = vec![0i16; nd + 2];
    let mut cur = vec![0i16; nd + 2];
    reset_row(&mut prev);
    reset_row(&mut cur);
    let mut row = RowDecider::new(dec, map, out);
    let mut m = 0i16;
    for x in (0..c.len() / nd).rev() {
        let sx = &mut s[x * nd..(x + 1) * nd];
        m = step(&prev, m, &c[x * nd..(x + 1) * nd], &mut cur, Some(&mut *sx), pen);
        row.column(x, sx);
        std::mem::swap(&mut prev, &mut cur);
    }
    row.finish();
}
