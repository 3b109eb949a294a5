//! Row-level drivers of the path recurrence shared by the modes: a horizontal path along
//! one row, the blocks of a wavefront sweep (`sweep`), and MODE_SGBM's last path fused
//! with its decisions.

use super::path::{reset_row, step, step4, step_into, Penalties};
use super::winner::{Decision, RightMap, RowDecider};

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

/// The horizontal path of a row in progress, carried from one block of columns to the next.
pub struct RowPath {
    prev: Vec<i16>,
    cur: Vec<i16>,
    m: i16,
}

impl RowPath {
    pub fn new(nd: usize) -> Self {
        let mut p = RowPath { prev: vec![0; nd + 2], cur: vec![0; nd + 2], m: 0 };
        p.reset();
        p
    }

    /// No predecessor: the start of a row.
    pub fn reset(&mut self) {
        reset_row(&mut self.prev);
        reset_row(&mut self.cur);
        self.m = 0;
    }
}

/// A block of columns `[xa, xe)` of one row of a forward pass.
pub struct Block<'a> {
    /// The previous row's path columns the block reads (xa-reach..xe+reach, see `sweep`)
    /// and their minima (one per direction and column).
    pub prev: &'a [i16],
    pub m_prev: &'a [i16],
    /// This row's path columns xa..xe and their minima.
    pub cur: &'a mut [i16],
    pub m_cur: &'a mut [i16],
    pub xa: usize,
    pub xe: usize,
    /// Columns are visited from xe-1 down to xa (the path along the row comes from the
    /// right); otherwise from xa up.
    pub descending: bool,
}

crate::multiversion!(pub fn forward_block(c: &[i16], s: &mut [i16], b: Block<'_>, row: &mut RowPath, fresh: bool, pen: &Penalties) => forward_block_body);

/// The four paths of a forward pass for one block of a row: along the row (`row`) and from
/// the previous row's columns x-1, x and x+1; `s[x] (+)= L0 + L1 + L2 + L3` in that order
/// (`fresh`: the sums start here).
#[inline(always)]
fn forward_block_body(c: &[i16], s: &mut [i16], b: Block<'_>, row: &mut RowPath, fresh: bool, pen: &Penalties) {
    let nd = row.prev.len() - 2;
    let (pad, col) = (nd + 2, 3 * (nd + 2));
    let Block { prev, m_prev, cur, m_cur, xa, xe, descending } = b;
    for t in 0..xe.saturating_sub(xa) {
        let x = if descending { xe - 1 - t } else { xa + t };
        let j = x - xa; // padded predecessor column of direction k: j + k
        let q = |k: usize| &prev[(j + k) * col + k * pad..(j + k) * col + (k + 1) * pad];
        let mq = [row.m, m_prev[j * 3], m_prev[(j + 1) * 3 + 1], m_prev[(j + 2) * 3 + 2]];
        let (o1, rest) = cur[j * col..(j + 1) * col].split_at_mut(pad);
        let (o2, o3) = rest.split_at_mut(pad);
        let (cx, sx) = (&c[x * nd..(x + 1) * nd], &mut s[x * nd..(x + 1) * nd]);
        let ins = [&row.prev[..], q(0), q(1), q(2)];
        let outs = [&mut row.cur[..], o1, o2, o3];
        let m = if fresh { step4::<true>(ins, mq, cx, outs, sx, pen) } else { step4::<false>(ins, mq, cx, outs, sx, pen) };
        row.m = m[0];
        m_cur[j * 3..j * 3 + 3].copy_from_slice(&m[1..]);
        std::mem::swap(&mut row.prev, &mut row.cur);
    }
}

crate::multiversion!(pub fn vertical_block(c: &[i16], s: &mut [i16], b: Block<'_>, fresh: bool, pen: &Penalties) => vertical_block_body);

/// MODE_HH4's path from the previous row of the pass (same column) for one block:
/// `s[x] (+)= L` (`fresh`: the sums start here).
#[inline(always)]
fn vertical_block_body(c: &[i16], s: &mut [i16], b: Block<'_>, fresh: bool, pen: &Penalties) {
    let Block { prev, m_prev, cur, m_cur, xa, xe, .. } = b;
    let nd = if xe > xa { cur.len() / (xe - xa) - 2 } else { return };
    let pad = nd + 2;
    for x in xa..xe {
        let j = x - xa;
        let (q, o) = (&prev[j * pad..(j + 1) * pad], &mut cur[j * pad..(j + 1) * pad]);
        let (cx, sx) = (&c[x * nd..(x + 1) * nd], &mut s[x * nd..(x + 1) * nd]);
        m_cur[j] = if fresh { step_into::<true>(q, m_prev[j], cx, o, sx, pen) } else { step_into::<false>(q, m_prev[j], cx, o, sx, pen) };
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
