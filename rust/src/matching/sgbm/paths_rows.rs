//! Row-level drivers of the path recurrence shared by the modes: a horizontal path along
//! one row, the blocks of a wavefront sweep (`sweep`), and MODE_SGBM's last path fused
//! with its decisions.

use super::path::{reset_row, step3_into, step_into, Penalties};
#[cfg(target_arch = "x86_64")]
use super::row_path_avx2::{regs_entries, regs_level, PathRegs, RegsLevel};
use super::winner::{Decision, RightMap, RowDecider};

crate::multiversion!(pub fn horizontal(c: &[i16], s: &mut [i16], nd: usize, from_left: bool, pen: &Penalties, buf: &mut Vec<i16>) => horizontal_body);

/// Adds the horizontal path from the left (`from_left`) or from the right to `s`.
#[inline(always)]
fn horizontal_body(c: &[i16], s: &mut [i16], nd: usize, from_left: bool, pen: &Penalties, buf: &mut Vec<i16>) {
    let w1 = c.len() / nd.max(1);
    #[cfg(target_arch = "x86_64")]
    if let Some(level) = regs_level(nd, pen) {
        // SAFETY: `regs_level` found the instruction set and nd the entry point needs.
        return unsafe { along_row_in_registers(level, c, s, nd, from_left, pen, None) };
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
/// `regs_level(nd, pen) == Some(level)`.
#[cfg(target_arch = "x86_64")]
unsafe fn along_row_in_registers(
    level: RegsLevel,
    c: &[i16],
    s: &mut [i16],
    nd: usize,
    from_left: bool,
    pen: &Penalties,
    decide: Option<&mut RowDecider<'_>>,
) {
    // SAFETY: the caller's promise.
    unsafe {
        match level {
            RegsLevel::Avx512 => along_row_avx512(c, s, nd, from_left, pen, decide),
            RegsLevel::Avx2 => along_row_avx2(c, s, nd, from_left, pen, decide),
        }
    }
}

#[cfg(target_arch = "x86_64")]
regs_entries!(along_row_avx512, along_row_avx2, along_row_regs, nd, (
    c: &[i16], s: &mut [i16], nd: usize, from_left: bool, pen: &Penalties, decide: Option<&mut RowDecider<'_>>,
));

/// The body of `along_row_in_registers` for the register type `R` of nd disparities.
///
/// # Safety
/// The CPU has R's instruction set; nd is R's.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
unsafe fn along_row_regs<R: PathRegs>(
    c: &[i16],
    s: &mut [i16],
    nd: usize,
    from_left: bool,
    pen: &Penalties,
    mut decide: Option<&mut RowDecider<'_>>,
) {
    let w1 = c.len() / nd;
    // SAFETY: the caller's promise; register set-up only.
    let mut h = unsafe { R::start() };
    for i in 0..w1 {
        let x = if from_left { i } else { w1 - 1 - i };
        let sx = &mut s[x * nd..(x + 1) * nd];
        // SAFETY: the caller's promise; `c` and `sx` rows of nd values.
        unsafe { h.step(&c[x * nd..(x + 1) * nd], sx, false, pen) };
        if let Some(d) = decide.as_deref_mut() {
            d.column(x, sx);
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
    if let Some(level) = regs_level(nd, pen) {
        // SAFETY: `regs_level` found the instruction set and nd the entry points need.
        return unsafe {
            match level {
                RegsLevel::Avx512 => forward_avx512(c, s, b, row, fresh, pen),
                RegsLevel::Avx2 => forward_avx2(c, s, b, row, fresh, pen),
            }
        };
    }
    let columns = b.xe.saturating_sub(b.xa);
    let mut h = row.view();
    forward_columns(c, s, b, nd, pen, ViewStep { h: &mut h, fresh, pen });
    row.m = h.m;
    // the view swaps its rows after each column
    if columns % 2 == 1 {
        std::mem::swap(&mut row.prev, &mut row.cur);
    }
}

#[cfg(target_arch = "x86_64")]
regs_entries!(forward_avx512, forward_avx2, forward_regs, row.prev.len() - 2, (
    c: &[i16], s: &mut [i16], b: Block<'_>, row: &mut RowPath, fresh: bool, pen: &Penalties,
));

/// `forward_block` with the path along the row in registers of type `R`.
///
/// # Safety
/// The CPU has R's instruction set; nd (`row`'s) is R's.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
unsafe fn forward_regs<R: PathRegs>(
    c: &[i16],
    s: &mut [i16],
    b: Block<'_>,
    row: &mut RowPath,
    fresh: bool,
    pen: &Penalties,
) {
    let nd = row.prev.len() - 2;
    // SAFETY: the caller's promise; path rows of nd + 2 values.
    let mut h = unsafe { R::load(&row.prev, row.m) };
    forward_columns(c, s, b, nd, pen, RegsStep { h: &mut h, fresh, pen });
    // SAFETY: as above.
    row.m = unsafe { h.store(&mut row.prev) };
}

/// One column's step of the path along a row: `s += L` from the cost `c`.
///
/// (A trait with inlined methods rather than a closure: a closure made outside the
/// instruction-set copy of its caller is compiled for the baseline and called out of line,
/// which halved the speed of this path.)
trait AlongRow {
    fn step(&mut self, c: &[i16], s: &mut [i16]);
}

/// The path along the row in memory.
struct ViewStep<'a, 'b> {
    h: &'a mut RowPathView<'b>,
    fresh: bool,
    pen: &'a Penalties,
}

impl AlongRow for ViewStep<'_, '_> {
    #[inline(always)]
    fn step(&mut self, c: &[i16], s: &mut [i16]) {
        self.h.step(c, s, self.fresh, self.pen);
    }
}

/// The path along the row in registers. Made only by `forward_regs`, whose caller
/// promises the instruction set and nd of `R`, and used only with nd values per column.
#[cfg(target_arch = "x86_64")]
struct RegsStep<'a, R> {
    h: &'a mut R,
    fresh: bool,
    pen: &'a Penalties,
}

#[cfg(target_arch = "x86_64")]
impl<R: PathRegs> AlongRow for RegsStep<'_, R> {
    #[inline(always)]
    fn step(&mut self, c: &[i16], s: &mut [i16]) {
        // SAFETY: the promise of `forward_regs`, the only maker of a RegsStep.
        unsafe { self.h.step(c, s, self.fresh, self.pen) }
    }
}

/// The columns of a forward block: `along_row.step(c[x], s[x])` adds the path along the
/// row (first, as cv2 sums), then the three paths from the previous row are added.
#[inline(always)]
fn forward_columns(c: &[i16], s: &mut [i16], b: Block<'_>, nd: usize, pen: &Penalties, mut along_row: impl AlongRow) {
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
        along_row.step(cx, sx);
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
    if let Some(level) = regs_level(nd, pen) {
        // SAFETY: `regs_level` found the instruction set and nd the entry point needs.
        unsafe { along_row_in_registers(level, c, s, nd, false, pen, Some(&mut row)) };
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
