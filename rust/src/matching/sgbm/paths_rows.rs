//! Row-level drivers of the path recurrence shared by the modes: a horizontal path along
//! one row, the blocks of a wavefront sweep (`sweep`), and MODE_SGBM's last path fused
//! with its decisions.

use super::path::{reset_row, step3_into, step_into, Penalties};
#[cfg(target_arch = "x86_64")]
use super::row_path_avx512::{self, RowRegs};
use super::winner::{Decision, RightMap, RowDecider};

crate::multiversion!(pub fn horizontal(c: &[i16], s: &mut [i16], nd: usize, from_left: bool, pen: &Penalties, buf: &mut Vec<i16>) => horizontal_body);

/// Adds the horizontal path from the left (`from_left`) or from the right to `s`.
#[inline(always)]
fn horizontal_body(c: &[i16], s: &mut [i16], nd: usize, from_left: bool, pen: &Penalties, buf: &mut Vec<i16>) {
    let w1 = c.len() / nd.max(1);
    #[cfg(target_arch = "x86_64")]
    if row_path_avx512::applies(nd, pen) {
        // SAFETY: `applies` found AVX-512 BW, the one requirement of `along_row_in_registers`.
        return unsafe { along_row_in_registers(c, s, nd, from_left, pen, None) };
    }
    buf.resize(2 * (nd + 2), 0);
    let (prev, cur) = buf.split_at_mut(nd + 2);
    let mut row = RowPathView { prev, cur, m: 0 };
    row.reset();
    for i in 0..w1 {
        let x = if from_left { i } else { w1 - 1 - i };
        row.step(&c[x * nd..(x + 1) * nd], &mut s[x * nd..(x + 1) * nd], false, pen);
    }
}

/// The path along a row from the left (`from_left`) or from the right, from "no
/// predecessor", in registers: `s[x] += L`, then `decide` (if any) decides column x.
/// (The decider is passed as a value rather than a closure: a closure made outside this
/// function would be compiled without its instruction set, and its intrinsics called.)
///
/// # Safety
/// The CPU has AVX-512 BW; `row_path_avx512::applies(nd, pen)`.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512bw,avx512vl,avx2")]
unsafe fn along_row_in_registers(
    c: &[i16],
    s: &mut [i16],
    nd: usize,
    from_left: bool,
    pen: &Penalties,
    decide: Option<&mut RowDecider<'_>>,
) {
    #[target_feature(enable = "avx512f,avx512bw,avx512vl,avx2")]
    unsafe fn run<const K: usize>(
        c: &[i16],
        s: &mut [i16],
        from_left: bool,
        pen: &Penalties,
        mut decide: Option<&mut RowDecider<'_>>,
    ) {
        let nd = 32 * K;
        let w1 = c.len() / nd;
        // SAFETY: the caller's promise (AVX-512 BW); register set-up only.
        let mut h = unsafe { RowRegs::<K>::start() };
        for i in 0..w1 {
            let x = if from_left { i } else { w1 - 1 - i };
            let sx = &mut s[x * nd..(x + 1) * nd];
            // SAFETY: the caller's promise; `c` and `sx` rows of nd = 32 K values.
            unsafe { h.step(&c[x * nd..(x + 1) * nd], sx, false, pen) };
            if let Some(d) = decide.as_deref_mut() {
                d.column(x, sx);
            }
        }
    }
    // SAFETY: the caller's promise; nd = 32 K.
    unsafe {
        match nd / 32 {
            1 => run::<1>(c, s, from_left, pen, decide),
            2 => run::<2>(c, s, from_left, pen, decide),
            3 => run::<3>(c, s, from_left, pen, decide),
            _ => run::<4>(c, s, from_left, pen, decide),
        }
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
        let mut p = RowPath {
            prev: vec![0; nd + 2],
            cur: vec![0; nd + 2],
            m: 0,
        };
        p.reset();
        p
    }

    /// No predecessor: the start of a row.
    pub fn reset(&mut self) {
        self.view().reset();
        self.m = 0;
    }

    fn view(&mut self) -> RowPathView<'_> {
        RowPathView {
            prev: &mut self.prev,
            cur: &mut self.cur,
            m: self.m,
        }
    }
}

/// A horizontal path in memory: the previous column's padded path row and minimum, and a
/// row to write the next one into.
struct RowPathView<'a> {
    prev: &'a mut [i16],
    cur: &'a mut [i16],
    m: i16,
}

impl RowPathView<'_> {
    fn reset(&mut self) {
        reset_row(self.prev);
        reset_row(self.cur);
        self.m = 0;
    }

    /// One column: `s = L` (`fresh`) or `s += L`.
    #[inline(always)]
    fn step(&mut self, c: &[i16], s: &mut [i16], fresh: bool, pen: &Penalties) {
        self.m = if fresh {
            step_into::<true>(self.prev, self.m, c, self.cur, s, pen)
        } else {
            step_into::<false>(self.prev, self.m, c, self.cur, s, pen)
        };
        std::mem::swap(&mut self.prev, &mut self.cur);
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
    #[cfg(target_arch = "x86_64")]
    if row_path_avx512::applies(nd, pen) {
        // SAFETY: `applies` found AVX-512 BW, the one requirement of `forward_in_registers`.
        return unsafe { forward_in_registers(c, s, b, row, fresh, pen) };
    }
    let columns = b.xe.saturating_sub(b.xa);
    let mut h = row.view();
    forward_columns(c, s, b, nd, pen, |cx, sx| h.step(cx, sx, fresh, pen));
    row.m = h.m;
    // the view swaps its rows after each column
    if columns % 2 == 1 {
        std::mem::swap(&mut row.prev, &mut row.cur);
    }
}

/// `forward_block` with the path along the row in registers.
///
/// # Safety
/// The CPU has AVX-512 BW; `row_path_avx512::applies(nd, pen)`.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512bw,avx512vl,avx2")]
unsafe fn forward_in_registers(
    c: &[i16],
    s: &mut [i16],
    b: Block<'_>,
    row: &mut RowPath,
    fresh: bool,
    pen: &Penalties,
) {
    #[target_feature(enable = "avx512f,avx512bw,avx512vl,avx2")]
    unsafe fn run<const K: usize>(
        c: &[i16],
        s: &mut [i16],
        b: Block<'_>,
        row: &mut RowPath,
        fresh: bool,
        pen: &Penalties,
    ) {
        // SAFETY: the caller's promise (AVX-512 BW); path rows of 32 K + 2 values.
        let mut h = unsafe { RowRegs::<K>::load(&row.prev, row.m) };
        // SAFETY: as above; `cx` and `sx` hold 32 K values.
        forward_columns(c, s, b, 32 * K, pen, |cx, sx| unsafe { h.step(cx, sx, fresh, pen) });
        // SAFETY: as above.
        row.m = unsafe { h.store(&mut row.prev) };
    }
    // SAFETY: the caller's promise; nd = 32 K.
    unsafe {
        match (row.prev.len() - 2) / 32 {
            1 => run::<1>(c, s, b, row, fresh, pen),
            2 => run::<2>(c, s, b, row, fresh, pen),
            3 => run::<3>(c, s, b, row, fresh, pen),
            _ => run::<4>(c, s, b, row, fresh, pen),
        }
    }
}

/// The columns of a forward block: `along_row(c[x], s[x])` adds the path along the row
/// (first, as cv2 sums), then the three paths from the previous row are added.
#[inline(always)]
fn forward_columns(
    c: &[i16],
    s: &mut [i16],
    b: Block<'_>,
    nd: usize,
    pen: &Penalties,
    mut along_row: impl FnMut(&[i16], &mut [i16]),
) {
    let (pad, col) = (nd + 2, 3 * (nd + 2));
    let Block {
        prev,
        m_prev,
        cur,
        m_cur,
        xa,
        xe,
        descending,
    } = b;
    for t in 0..xe.saturating_sub(xa) {
        let x = if descending { xe - 1 - t } else { xa + t };
        let j = x - xa; // padded predecessor column of direction k: j + k
        let q = |k: usize| &prev[(j + k) * col + k * pad..(j + k) * col + (k + 1) * pad];
        let mq = [m_prev[j * 3], m_prev[(j + 1) * 3 + 1], m_prev[(j + 2) * 3 + 2]];
        let (o1, rest) = cur[j * col..(j + 1) * col].split_at_mut(pad);
        let (o2, o3) = rest.split_at_mut(pad);
        let (cx, sx) = (&c[x * nd..(x + 1) * nd], &mut s[x * nd..(x + 1) * nd]);
        along_row(cx, sx);
        let m = step3_into([q(0), q(1), q(2)], mq, cx, [o1, o2, o3], sx, pen);
        m_cur[j * 3..j * 3 + 3].copy_from_slice(&m);
    }
}

crate::multiversion!(pub fn vertical_block(c: &[i16], s: &mut [i16], b: Block<'_>, fresh: bool, pen: &Penalties) => vertical_block_body);

/// MODE_HH4's path from the previous row of the pass (same column) for one block:
/// `s[x] (+)= L` (`fresh`: the sums start here).
#[inline(always)]
fn vertical_block_body(c: &[i16], s: &mut [i16], b: Block<'_>, fresh: bool, pen: &Penalties) {
    let Block {
        prev,
        m_prev,
        cur,
        m_cur,
        xa,
        xe,
        ..
    } = b;
    let nd = if xe > xa { cur.len() / (xe - xa) - 2 } else { return };
    let pad = nd + 2;
    for x in xa..xe {
        let j = x - xa;
        let (q, o) = (&prev[j * pad..(j + 1) * pad], &mut cur[j * pad..(j + 1) * pad]);
        let (cx, sx) = (&c[x * nd..(x + 1) * nd], &mut s[x * nd..(x + 1) * nd]);
        m_cur[j] = if fresh {
            step_into::<true>(q, m_prev[j], cx, o, sx, pen)
        } else {
            step_into::<false>(q, m_prev[j], cx, o, sx, pen)
        };
    }
}

crate::multiversion!(pub fn right_path_and_decide(c: &[i16], s: &mut [i16], pen: &Penalties, out: &mut [i16], dec: &Decision, map: &mut RightMap) => right_path_and_decide_body);

/// MODE_SGBM's last path (from the right) fused with the decisions, as cv2 does: each
/// column is decided as soon as its sum is complete.
#[inline(always)]
fn right_path_and_decide_body(
    c: &[i16],
    s: &mut [i16],
    pen: &Penalties,
    out: &mut [i16],
    dec: &Decision,
    map: &mut RightMap,
) {
    let nd = dec.nd;
    let w1 = c.len() / nd;
    let mut row = RowDecider::new(dec, map, out);
    #[cfg(target_arch = "x86_64")]
    if row_path_avx512::applies(nd, pen) {
        // SAFETY: `applies` found AVX-512 BW, the one requirement of `along_row_in_registers`.
        unsafe { along_row_in_registers(c, s, nd, false, pen, Some(&mut row)) };
        return row.finish();
    }
    let mut buf = vec![0i16; 2 * (nd + 2)];
    let (prev, cur) = buf.split_at_mut(nd + 2);
    let mut h = RowPathView { prev, cur, m: 0 };
    h.reset();
    for x in (0..w1).rev() {
        let sx = &mut s[x * nd..(x + 1) * nd];
        h.step(&c[x * nd..(x + 1) * nd], sx, false, pen);
        row.column(x, sx);
    }
    row.finish();
}
