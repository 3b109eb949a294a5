//! MODE_SGBM_3WAY: paths from the left, the top and the right, total
//! sat(sat(L_right + L_left) + L_top), run as cv2's 4 fixed row stripes whose vertical path
//! and box sums start afresh at each stripe's first (overlapping) row (docs/dropins.md §3.5). The
//! stripes are independent, so they run in parallel with identical results.

use super::block_sum::{BoxRules, BoxSum, CostRows};
use super::cost::PixelCost;
use super::memory::{alloc_i16, page_start, row_stride, Workspace, PAGE_SLACK};
use super::path::{reset_row, step, step2, Penalties};
#[cfg(target_arch = "x86_64")]
use super::row_path_avx2::{regs_entries, regs_level, PathRegs, RegsLevel};
use super::saturate::{sat_add, wrap16};
use super::setup::Setup;
use super::winner::{Decision, RightMap, RowDecider};
use crate::cancel;
use crate::error::Result;
use ndarray::Array2;
use rayon::prelude::*;
use std::sync::Mutex;

const STRIPES: usize = 4;

/// cv2's stripe size and overlap (the overlap uses the raw blockSize).
pub fn stripes(height: usize, block_size: i32) -> Result<(usize, usize)> {
    let ss = height.div_ceil(STRIPES);
    let ov = (block_size / 2 + 1) as i64 + (0.1 * ss as f64).ceil() as i64;
    if ov < 0 {
        // cv2 would index its stripe buffers with a negative row.
        return Err(crate::error::StereoError::InvalidParameter {
            name: "blockSize",
            value: block_size.to_string(),
            expected: "large enough that MODE_SGBM_3WAY's stripe overlap blockSize/2 + 1 + ceil(0.1 * ceil(rows/4)) is not negative",
        });
    }
    Ok((ss, ov as usize))
}

pub fn run<C: PixelCost>(cost: &C, st: &Setup, ws: &mut Workspace, reserve: usize) -> Result<Array2<i16>> {
    let g = st.geom;
    let (h, w) = (g.height, g.width);
    let (ss, ov) = stripes(h, st.block_size)?;
    let sums = |start: usize| BoxSum::new(cost, (st.sw2, st.sh2), st.p2_init, BoxRules::ThreeWay, start);
    let layout = StripeBuffers::new(&sums(0), g.nd);
    // One buffer per stripe running at once, at least `reserve` long (the speckle filter
    // then finds one idle and large enough for its labels; the part past a stripe's own
    // stays untouched until then).
    let len = (layout.total + PAGE_SLACK).max(reserve);
    let pool = Mutex::new(Vec::new());
    for _ in 0..rayon::current_num_threads().min(STRIPES) {
        lock(&pool).push(ws.take(len, "MODE_SGBM_3WAY stripe buffers")?);
    }
    let mut out = Array2::<i16>::zeros((h, w));
    // Each stripe writes its own output rows (stripes past the image's last row have none).
    let rows = out.as_slice_mut().expect("fresh array is contiguous");
    let stop = cancel::token();
    let done = rows
        .par_chunks_mut(ss * w)
        .enumerate()
        .map(|(i, own)| {
            let taken = lock(&pool).pop();
            let mut buf = match taken {
                Some(b) => b,
                None => alloc_i16(len, "MODE_SGBM_3WAY stripe buffers")?,
            };
            let r = stripe(sums, st, (i, ss, ov), own, &layout, &mut buf, &stop);
            lock(&pool).push(buf);
            r
        })
        .collect::<Result<Vec<()>>>();
    for b in pool.into_inner().unwrap_or_else(|e| e.into_inner()) {
        ws.give(b);
    }
    done?;
    Ok(out)
}

/// The buffer pool (held only to push or pop, so a poisoned lock still holds whole buffers).
fn lock(pool: &Mutex<Vec<Vec<i16>>>) -> std::sync::MutexGuard<'_, Vec<Vec<i16>>> {
    pool.lock().unwrap_or_else(|e| e.into_inner())
}

/// The sizes of a stripe's buffers, in this order in its one buffer: cost rows (H rows and
/// the C' row), S, the left paths, the two rows of top paths.
struct StripeBuffers {
    cost_rows: usize,
    n: usize,
    /// Values of S with its padding.
    s: usize,
    /// Values of all parts, from a page boundary.
    total: usize,
}

impl StripeBuffers {
    fn new<C: PixelCost>(sums: &BoxSum<'_, C>, nd: usize) -> Self {
        let (n, w1) = (sums.row_len(), sums.row_len() / nd.max(1));
        let cost_rows = CostRows::buffer_len(sums);
        // the left paths have a column 0 of no predecessor; the top paths two rows
        let paths = (w1 + 1) * (nd + 2) + 2 * w1 * (nd + 2);
        // (S one row stride long, so that the paths also start a whole stride later)
        let s = row_stride(n);
        StripeBuffers {
            cost_rows,
            n,
            s,
            total: cost_rows + s + paths,
        }
    }
}

/// Stripe `i`: rows `start..end` (the overlap first), written into `own`, the output rows
/// `i * ss..` of this stripe. cv2 keeps a stripe's rows in a buffer of `ss + ov` rows at
/// row `dst_offset + (y - start)`, and takes output row `i * ss + k` from buffer row
/// `ov + k`; rows that land outside `own` (the overlap) are computed and dropped.
#[allow(clippy::too_many_arguments)]
fn stripe<'c, C: PixelCost + 'c>(
    sums: impl Fn(usize) -> BoxSum<'c, C>,
    st: &Setup,
    (i, ss, ov): (usize, usize, usize),
    own: &mut [i16],
    layout: &StripeBuffers,
    buf: &mut [i16],
    stop: &cancel::Token,
) -> Result<()> {
    let g = st.geom;
    let (h, w, nd, w1) = (g.height, g.width, g.nd, g.width1);
    let n = w1 * nd;
    let start = ((i * ss) as i64 - ov as i64).clamp(0, h as i64) as usize;
    let end = ((i + 1) * ss).min(h);
    let dst_offset = if i == 0 { ov } else { 0 };
    let own_rows = own.len() / w;
    own.fill(wrap16(st.decision.invalid()));
    if start >= end {
        return Ok(());
    }
    let pad = nd + 2;
    // (every part is written before it is read: the cost rows and sums row by row, the
    // path rows reset here)
    // (rows from a page boundary, see `row_stride`)
    let (cost_buf, rest) = page_start(buf)[..layout.total].split_at_mut(layout.cost_rows);
    let (s, rest) = rest.split_at_mut(layout.s);
    let s = &mut s[..layout.n];
    let (hor, rest) = rest.split_at_mut((w1 + 1) * pad); // column 0: no predecessor
                                                         // The top path's previous and current rows, swapped after each row.
    let (mut top_prev, mut top) = rest.split_at_mut(w1 * pad);
    let mut rows = CostRows::new(sums(start), cost_buf);
    let pen = &st.pen;
    let mut top_min = vec![0i16; w1];
    let (mut rprev, mut rcur) = (vec![0i16; pad], vec![0i16; pad]);
    let mut map = RightMap::default();
    hor.chunks_mut(pad).for_each(reset_row);
    top.chunks_mut(pad).for_each(reset_row);
    top_prev.chunks_mut(pad).for_each(reset_row);
    debug_assert_eq!(n, layout.n);
    for y in start..end {
        stop.check();
        let c = rows.next_row();
        let bufs = RowBuffers {
            hor,
            top_prev,
            top,
            top_min: &mut top_min,
            rprev: &mut rprev,
            rcur: &mut rcur,
        };
        let r = dst_offset + (y - start);
        match r.checked_sub(ov) {
            Some(k) if k < own_rows => {
                let dst = &mut own[k * w..(k + 1) * w];
                row_paths(c, bufs, s, nd, pen, dst, &st.decision, &mut map);
            }
            // A row of the overlap: its output is dropped, so only its top path (which
            // the rows below read) is computed.
            _ => top_path(c, bufs.top_prev, bufs.top, bufs.top_min, nd, pen),
        }
        std::mem::swap(&mut top, &mut top_prev);
    }
    Ok(())
}

crate::multiversion!(fn top_path(c: &[i16], top_prev: &[i16], top: &mut [i16], top_min: &mut [i16], nd: usize, pen: &Penalties) => top_path_body);

/// The path from the top of one row (into `top` and `top_min`), as `row_paths` computes it.
#[inline(always)]
fn top_path_body(c: &[i16], top_prev: &[i16], top: &mut [i16], top_min: &mut [i16], nd: usize, pen: &Penalties) {
    let pad = nd + 2;
    for (x, m) in top_min.iter_mut().enumerate() {
        *m = step(
            &top_prev[x * pad..(x + 1) * pad],
            *m,
            &c[x * nd..(x + 1) * nd],
            &mut top[x * pad..(x + 1) * pad],
            None,
            pen,
        );
    }
}

/// The per-row path buffers of a stripe.
struct RowBuffers<'a> {
    hor: &'a mut [i16],
    top_prev: &'a [i16],
    top: &'a mut [i16],
    top_min: &'a mut [i16],
    rprev: &'a mut [i16],
    rcur: &'a mut [i16],
}

crate::multiversion!(fn row_paths(c: &[i16], b: RowBuffers<'_>, s: &mut [i16], nd: usize, pen: &Penalties, out: &mut [i16], dec: &Decision, map: &mut RightMap) => row_paths_body);

/// Left and top paths of one row, then the right path, the sums (cv2's order) and each
/// column's decisions while its sums are in cache.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn row_paths_body(
    c: &[i16],
    b: RowBuffers<'_>,
    s: &mut [i16],
    nd: usize,
    pen: &Penalties,
    out: &mut [i16],
    dec: &Decision,
    map: &mut RightMap,
) {
    let mut row = RowDecider::new(dec, map, out);
    #[cfg(target_arch = "x86_64")]
    if let Some(level) = regs_level(nd, pen) {
        // SAFETY: `regs_level` found the instruction set and nd the entry points need.
        unsafe {
            match level {
                RegsLevel::Avx512 => row_paths_avx512(c, b, s, nd, pen, &mut row),
                RegsLevel::Avx2 => row_paths_avx2(c, b, s, nd, pen, &mut row),
            }
        }
        return row.finish();
    }
    let RowBuffers {
        hor,
        top_prev,
        top,
        top_min,
        rprev,
        rcur,
    } = b;
    let pad = nd + 2;
    let w1 = c.len() / nd;
    let mut m = 0i16;
    for x in 0..w1 {
        // the left and the top path together (independent recurrences)
        let (done, rest) = hor.split_at_mut((x + 1) * pad);
        let (tp, t) = (&top_prev[x * pad..(x + 1) * pad], &mut top[x * pad..(x + 1) * pad]);
        [m, top_min[x]] = step2(
            [&done[x * pad..(x + 1) * pad], tp],
            [m, top_min[x]],
            &c[x * nd..(x + 1) * nd],
            [&mut rest[..pad], t],
            pen,
        );
    }
    reset_row(rprev);
    reset_row(rcur);
    let (mut rprev, mut rcur) = (rprev, rcur);
    let mut m = 0i16;
    for x in (0..w1).rev() {
        m = step(rprev, m, &c[x * nd..(x + 1) * nd], rcur, None, pen);
        let (l, t) = left_and_top(hor, top, x, nd);
        let sx = &mut s[x * nd..(x + 1) * nd];
        sum3(sx, &rcur[1..nd + 1], l, t);
        row.column(x, sx);
        std::mem::swap(&mut rprev, &mut rcur);
    }
    row.finish();
}

#[cfg(target_arch = "x86_64")]
regs_entries!(row_paths_avx512, row_paths_avx2, row_paths_in_registers, nd, (
    c: &[i16], b: RowBuffers<'_>, s: &mut [i16], nd: usize, pen: &Penalties, row: &mut RowDecider<'_>,
));

/// `row_paths` with the paths along the row in registers of type `R` (nd disparities).
///
/// # Safety
/// The CPU has R's instruction set; nd is R's.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
unsafe fn row_paths_in_registers<R: PathRegs>(
    c: &[i16],
    b: RowBuffers<'_>,
    s: &mut [i16],
    nd: usize,
    pen: &Penalties,
    row: &mut RowDecider<'_>,
) {
    let RowBuffers {
        hor,
        top_prev,
        top,
        top_min,
        ..
    } = b;
    let pad = nd + 2;
    let w1 = c.len() / nd;
    // SAFETY: the caller's promise; register set-up only.
    let mut left = unsafe { R::start() };
    for x in 0..w1 {
        let cx = &c[x * nd..(x + 1) * nd];
        // SAFETY: the caller's promise; slices of nd values.
        unsafe { left.step_to(cx, &mut hor[(x + 1) * pad + 1..(x + 2) * pad - 1], pen) };
        top_min[x] = step(
            &top_prev[x * pad..(x + 1) * pad],
            top_min[x],
            cx,
            &mut top[x * pad..(x + 1) * pad],
            None,
            pen,
        );
    }
    // SAFETY: as for `left`.
    let mut right = unsafe { R::start() };
    let mut r = [0i16; 128];
    for x in (0..w1).rev() {
        // SAFETY: the caller's promise; slices of nd <= 128 values.
        unsafe { right.step_to(&c[x * nd..(x + 1) * nd], &mut r[..nd], pen) };
        let (l, t) = left_and_top(hor, top, x, nd);
        let sx = &mut s[x * nd..(x + 1) * nd];
        sum3(sx, &r[..nd], l, t);
        row.column(x, sx);
    }
}

/// Column x of the left paths (padded, after the column of no predecessor) and of the top
/// paths (padded).
#[inline(always)]
fn left_and_top<'a>(hor: &'a [i16], top: &'a [i16], x: usize, nd: usize) -> (&'a [i16], &'a [i16]) {
    let pad = nd + 2;
    (
        &hor[(x + 1) * pad + 1..(x + 2) * pad - 1],
        &top[x * pad + 1..(x + 1) * pad - 1],
    )
}

/// `out = sat(sat(a + b) + c)`, written with equal-length slices so it vectorises.
#[inline(always)]
fn sum3(out: &mut [i16], a: &[i16], b: &[i16], c: &[i16]) {
    let n = out.len().min(a.len()).min(b.len()).min(c.len());
    let (out, a, b, c) = (&mut out[..n], &a[..n], &b[..n], &c[..n]);
    for i in 0..n {
        out[i] = sat_add(sat_add(a[i], b[i]), c[i]);
    }
}
