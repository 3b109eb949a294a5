//! Semi-global cost aggregation (Hirschmüller 2008, §2.4) over 4 or 8 paths, with the
//! large-jump penalty adapted to the intensity step along each path.
//!
//! Along a path r, L_r(p, d) = C(p, d) + min(L_r(p-r, d), L_r(p-r, d±1) + P1,
//! min_k L_r(p-r, k) + P2(p, r)) - min_k L_r(p-r, k), starting with L_r = C at the first pixel
//! of the path. P2(p, r) = max(P1, P2 / (1 + |I(p) - I(p-r)| / edge_scale)) (the guide is the
//! left image): jumps are cheap across image edges, where depth edges are. The aggregated cost
//! S(p, d) = sum_r L_r(p, d) is stored as u16 for every pixel and disparity index.
//!
//! Paths: left-to-right and right-to-left (each row on its own, rows in parallel), then the
//! vertical/diagonal ones in two sweeps, top-down and bottom-up, side by side (see
//! [`aggregate_then`]). 4 paths: the horizontal two and the vertical two; 8 paths: also the
//! four diagonals. All arithmetic is integer and every value is computed the same way whatever
//! the split, so results do not depend on threads.

// The row kernels take their rows and scratch as separate slices (so the borrows stay
// disjoint) and their parameters by value; the SIMD dispatch macro repeats the signature.
#![allow(clippy::too_many_arguments)]

use rayon::prelude::*;
use std::sync::Mutex;

/// Sentinel below disparity 0 and above the last of the u16 paths: never chosen, far from
/// u16 overflow.
const FAR: u16 = u16::MAX / 2;

/// The element of the path costs L_r. Every L_r is at most max C + P2 (the step adds to C at
/// most the penalty, and the first pixel is C), so where max C + P2 < 255 the paths run in u8,
/// with twice the lanes per vector, and give the same numbers as in u16: saturating sums at
/// 255 are never the least of a step (L_r(p - r, d) itself is below 255). S is u16 either way.
pub trait PathCost:
    Copy + Ord + Send + Sync + Default + std::ops::Add<Output = Self> + std::ops::Sub<Output = Self>
{
    /// The sentinel at both ends of a path row: above every value, never chosen.
    const FAR: Self;
    fn from_u8(c: u8) -> Self;
    /// A penalty; only called with values that fit (see [`fits_u8`]).
    fn from_u16(p: u16) -> Self;
    fn saturating_add(self, o: Self) -> Self;
    fn widen(self) -> u16;
}

impl PathCost for u8 {
    const FAR: u8 = u8::MAX;
    #[inline(always)]
    fn from_u8(c: u8) -> u8 {
        c
    }
    #[inline(always)]
    fn from_u16(p: u16) -> u8 {
        p.min(u8::MAX as u16) as u8
    }
    #[inline(always)]
    fn saturating_add(self, o: u8) -> u8 {
        u8::saturating_add(self, o)
    }
    #[inline(always)]
    fn widen(self) -> u16 {
        self as u16
    }
}

impl PathCost for u16 {
    const FAR: u16 = FAR;
    #[inline(always)]
    fn from_u8(c: u8) -> u16 {
        c as u16
    }
    #[inline(always)]
    fn from_u16(p: u16) -> u16 {
        p
    }
    #[inline(always)]
    fn saturating_add(self, o: u16) -> u16 {
        u16::saturating_add(self, o)
    }
    #[inline(always)]
    fn widen(self) -> u16 {
        self
    }
}

/// Whether the paths of costs up to `max_cost` with penalty `p2` run in u8 (see [`PathCost`]).
pub fn fits_u8(max_cost: u8, p2: u16) -> bool {
    max_cost as u16 + p2 < u8::MAX as u16
}

/// Largest costs the aggregation accepts, so that the sum of 8 paths fits u16:
/// 8 * (255 + MAX_P2) < FAR.
pub const MAX_P2: u16 = 3000;

/// Where the matching costs of a row come from (u8, pixel-major, disparity index fastest:
/// w * nd values). The aggregation asks for each row once, in its first pass, and keeps it
/// in the cost buffer for the second.
pub trait CostSource: Sync {
    fn fill_row(&self, y: usize, out: &mut [u8]);
    /// A bound on every cost of the source.
    fn max_cost(&self) -> u8;
}

/// A cost volume already in memory (h * w * nd).
pub struct CostVolume<'a> {
    pub costs: &'a [u8],
    pub row_len: usize,
}

impl CostSource for CostVolume<'_> {
    fn fill_row(&self, y: usize, out: &mut [u8]) {
        out.copy_from_slice(&self.costs[y * self.row_len..(y + 1) * self.row_len]);
    }
    fn max_cost(&self) -> u8 {
        self.costs.iter().copied().max().unwrap_or(0)
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Penalties {
    pub p1: u16,
    pub p2: u16,
    /// Intensity step (0..255) that halves P2; 0 turns the adaptation off.
    pub edge_scale: f32,
}

/// P2 for each absolute intensity step 0..=255.
pub fn p2_table(p: Penalties) -> [u16; 256] {
    let mut t = [p.p2; 256];
    if p.edge_scale > 0.0 {
        for (i, v) in t.iter_mut().enumerate() {
            let adapted = (p.p2 as f32 / (1.0 + i as f32 / p.edge_scale)).round() as u16;
            *v = adapted.max(p.p1);
        }
    }
    t
}

/// Path rows of the two vertical sweeps, kept between calls: per sweep, the previous and
/// the current row of w pixels, each nv paths of nd + 2 values (FAR at both ends), and
/// their minima.
#[derive(Default)]
pub struct AggregateScratch {
    sweeps: [SweepRows<u16>; 2],
    sweeps_u8: [SweepRows<u8>; 2],
}

#[derive(Default)]
struct SweepRows<T> {
    prev: Vec<T>,
    cur: Vec<T>,
    prev_min: Vec<T>,
    cur_min: Vec<T>,
}

/// The sweep rows of path element T.
trait SweepScratch<T> {
    fn sweeps(&mut self) -> &mut [SweepRows<T>; 2];
}

impl SweepScratch<u16> for AggregateScratch {
    fn sweeps(&mut self) -> &mut [SweepRows<u16>; 2] {
        &mut self.sweeps
    }
}

impl SweepScratch<u8> for AggregateScratch {
    fn sweeps(&mut self) -> &mut [SweepRows<u8>; 2] {
        &mut self.sweeps_u8
    }
}

/// Bytes of scratch (beyond S and the costs) that `aggregate` keeps for an image w pixels wide.
pub fn scratch_bytes(w: usize, nd: usize, paths: usize) -> usize {
    let nv = if paths == 8 { 3 } else { 1 };
    2 * 2 * (2 * w * nv * (nd + 2) + 2 * w * nv)
}

/// Lanes of the path step: one AVX2 vector of u8, two of u16 (one, two on AVX-512).
const LANES: usize = 32;

/// One step of a path: `cur[1..=nd]` from `prev` (nd + 2 values, FAR at both ends) and the
/// pixel's costs; returns min_k cur. `prev_min` is min_k prev. Fixed-width chunks so that
/// each is whole vectors whatever nd is; the arithmetic is the same in every lane and the tail.
#[inline(always)]
fn step<T: PathCost>(prev: &[T], prev_min: T, cost: &[u8], cur: &mut [T], p1: T, p2: T) -> T {
    let nd = cost.len();
    let jump = prev_min.saturating_add(p2);
    let (lo, mid, hi) = (&prev[..nd], &prev[1..nd + 1], &prev[2..nd + 2]);
    let out = &mut cur[1..nd + 1];
    let one = |l: T, m: T, h: T, c: u8| {
        let best = m.min(l.saturating_add(p1)).min(h.saturating_add(p1)).min(jump);
        T::from_u8(c) + (best - prev_min)
    };
    let mut mv = [T::FAR; LANES];
    let full = nd / LANES * LANES;
    let mut i = 0;
    while i < full {
        let (l, m, h) = (&lo[i..i + LANES], &mid[i..i + LANES], &hi[i..i + LANES]);
        let (c, o) = (&cost[i..i + LANES], &mut out[i..i + LANES]);
        for j in 0..LANES {
            let v = one(l[j], m[j], h[j], c[j]);
            o[j] = v;
            mv[j] = mv[j].min(v);
        }
        i += LANES;
    }
    let mut min = mv.iter().copied().fold(T::FAR, T::min);
    for i in full..nd {
        let v = one(lo[i], mid[i], hi[i], cost[i]);
        out[i] = v;
        min = min.min(v);
    }
    min
}

/// A path's first pixel: L = C.
#[inline(always)]
fn start<T: PathCost>(cost: &[u8], cur: &mut [T]) -> T {
    let nd = cost.len();
    let mut m = T::FAR;
    for (o, &c) in cur[1..nd + 1].iter_mut().zip(cost) {
        *o = T::from_u8(c);
        m = m.min(*o);
    }
    m
}

fn fresh<T: PathCost>(buf: &mut Vec<T>, len: usize) {
    buf.clear();
    buf.resize(len, T::FAR);
}

/// Aggregates the costs of an `h x w` image with `nd` disparity indices into `s`
/// (h * w * nd, pixel-major); `guide` is the left image (h * w). `paths` is 4 or 8.
/// `cost_buf` (h * w * nd) receives the costs of `costs`.
pub fn aggregate<C: CostSource>(
    costs: &C,
    cost_buf: &mut [u8],
    guide: &[u8],
    (h, w, nd): (usize, usize, usize),
    paths: usize,
    pen: Penalties,
    s: &mut [u16],
    scratch: &mut AggregateScratch,
) {
    let rows = (0..h).map(|_| ()).collect();
    aggregate_then(
        costs,
        cost_buf,
        guide,
        (h, w, nd),
        paths,
        pen,
        s,
        scratch,
        rows,
        |_, _, ()| {},
    );
}

/// A row of S in the vertical sweeps: which sweeps have added to it, and what `finish`
/// takes once both have.
struct RowSlot<'a, D> {
    s: &'a mut [u16],
    out: Option<D>,
    sweeps_done: u8,
}

/// [`aggregate`], then `finish(y, S row y, outs[y])` for each row as soon as its S is final
/// (on whichever thread completes the row; rows in any order).
///
/// First the rows in parallel: each row's costs and its two horizontal paths (S = L). Then
/// two sweeps at the same time, top-down and bottom-up, each with the vertical (and for 8
/// paths the two diagonal) paths of its direction, row after row: a sweep adds its paths of
/// a row into S under the row's lock, and the second sweep to finish a row calls `finish`.
/// The sweeps never wait for each other (only, briefly, for a row the other is adding to),
/// so a loaded machine that runs one thread late costs no synchronisation at every row.
/// All arithmetic is integer and S is a sum of the paths (no saturation: each stays below
/// FAR / 8), so neither the order of the additions nor the threads change any value.
pub fn aggregate_then<C, D, F>(
    costs: &C,
    cost_buf: &mut [u8],
    guide: &[u8],
    (h, w, nd): (usize, usize, usize),
    paths: usize,
    pen: Penalties,
    s: &mut [u16],
    scratch: &mut AggregateScratch,
    outs: Vec<D>,
    finish: F,
) where
    C: CostSource,
    D: Send,
    F: Fn(usize, &[u16], D) + Sync,
{
    debug_assert!(s.len() == h * w * nd && cost_buf.len() == s.len() && guide.len() == h * w && nd > 0);
    debug_assert!(outs.len() == h);
    if h == 0 || w == 0 {
        return;
    }
    let dims = (h, w, nd);
    if fits_u8(costs.max_cost(), pen.p2) {
        aggregate_typed::<u8, C, D, F>(costs, cost_buf, guide, dims, paths, pen, s, scratch, outs, finish)
    } else {
        aggregate_typed::<u16, C, D, F>(costs, cost_buf, guide, dims, paths, pen, s, scratch, outs, finish)
    }
}

/// [`aggregate_then`] with path costs of type T.
fn aggregate_typed<T, C, D, F>(
    costs: &C,
    cost_buf: &mut [u8],
    guide: &[u8],
    (h, w, nd): (usize, usize, usize),
    paths: usize,
    pen: Penalties,
    s: &mut [u16],
    scratch: &mut AggregateScratch,
    outs: Vec<D>,
    finish: F,
) where
    T: PathCost,
    AggregateScratch: SweepScratch<T>,
    C: CostSource,
    D: Send,
    F: Fn(usize, &[u16], D) + Sync,
{
    let table: [T; 256] = p2_table(pen).map(T::from_u16);
    let p1 = T::from_u16(pen.p1);
    let row_len = w * nd;
    // taken here, on the entry thread: the closures below run on pool threads
    let stop = crate::cancel::token();
    s.par_chunks_mut(row_len)
        .zip(cost_buf.par_chunks_mut(row_len))
        .enumerate()
        .for_each_init(
            || (vec![T::FAR; nd + 2], vec![T::FAR; nd + 2]),
            |(a, b), (y, (srow, crow))| {
                stop.check();
                costs.fill_row(y, crow);
                horizontal_row(crow, &guide[y * w..(y + 1) * w], nd, p1, &table, srow, a, b);
            },
        );
    let cost_buf = &*cost_buf;
    let slots: Vec<Mutex<RowSlot<D>>> = s
        .chunks_exact_mut(row_len)
        .zip(outs)
        .map(|(s, out)| {
            Mutex::new(RowSlot {
                s,
                out: Some(out),
                sweeps_done: 0,
            })
        })
        .collect();
    let nv = if paths == 8 { 3 } else { 1 };
    let sweep = |down: bool, rows: &mut SweepRows<T>| {
        let block = nv * (nd + 2);
        fresh(&mut rows.prev, w * block);
        fresh(&mut rows.cur, w * block);
        rows.prev_min.clear();
        rows.prev_min.resize(w * nv, T::default());
        rows.cur_min.clear();
        rows.cur_min.resize(w * nv, T::default());
        for k in 0..h {
            stop.check();
            let y = if down { k } else { h - 1 - k };
            let g = &guide[y * w..(y + 1) * w];
            let gp = match (k, down) {
                (0, _) => g,
                (_, true) => &guide[(y - 1) * w..y * w],
                (_, false) => &guide[(y + 1) * w..(y + 2) * w],
            };
            let vr = VerticalRows {
                g,
                gp,
                prev: &rows.prev,
                prev_min: &rows.prev_min,
                first: k == 0,
            };
            let crow = &cost_buf[y * row_len..(y + 1) * row_len];
            // A poisoned lock means the other sweep panicked; the panic reaches the caller
            // through rayon::join, and this sweep's sums are as good as ever.
            let mut slot = slots[y].lock().unwrap_or_else(|e| e.into_inner());
            vertical_chunk(
                &vr,
                0,
                nd,
                nv,
                p1,
                &table,
                crow,
                &mut rows.cur,
                &mut rows.cur_min,
                &mut *slot.s,
            );
            slot.sweeps_done += 1;
            if slot.sweeps_done == 2 {
                if let Some(out) = slot.out.take() {
                    finish(y, &*slot.s, out);
                }
            }
            drop(slot);
            std::mem::swap(&mut rows.prev, &mut rows.cur);
            std::mem::swap(&mut rows.prev_min, &mut rows.cur_min);
        }
    };
    let [down_rows, up_rows] = scratch.sweeps();
    rayon::join(|| sweep(true, down_rows), || sweep(false, up_rows));
}

#[allow(clippy::too_many_arguments)]
fn horizontal_row<T: PathCost>(
    cost: &[u8],
    g: &[u8],
    nd: usize,
    p1: T,
    table: &[T; 256],
    s: &mut [u16],
    a: &mut Vec<T>,
    b: &mut Vec<T>,
) {
    horizontal_row_simd(cost, g, nd, p1, table, s, a, b)
}

crate::multiversion!(fn horizontal_row_simd<T: PathCost>(cost: &[u8], g: &[u8], nd: usize, p1: T, table: &[T; 256], s: &mut [u16], a: &mut Vec<T>, b: &mut Vec<T>) => horizontal_row_body);

#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn horizontal_row_body<T: PathCost>(
    cost: &[u8],
    g: &[u8],
    nd: usize,
    p1: T,
    table: &[T; 256],
    s: &mut [u16],
    a: &mut Vec<T>,
    b: &mut Vec<T>,
) {
    let w = g.len();
    // Left to right: S = L.
    let mut m = T::default();
    for x in 0..w {
        let c = &cost[x * nd..(x + 1) * nd];
        m = if x == 0 {
            start(c, b)
        } else {
            step(a, m, c, b, p1, table[g[x].abs_diff(g[x - 1]) as usize])
        };
        for (sv, &l) in s[x * nd..(x + 1) * nd].iter_mut().zip(&b[1..nd + 1]) {
            *sv = l.widen();
        }
        std::mem::swap(a, b);
    }
    // Right to left: S += L.
    for x in (0..w).rev() {
        let c = &cost[x * nd..(x + 1) * nd];
        m = if x == w - 1 {
            start(c, b)
        } else {
            step(a, m, c, b, p1, table[g[x].abs_diff(g[x + 1]) as usize])
        };
        for (sv, &l) in s[x * nd..(x + 1) * nd].iter_mut().zip(&b[1..nd + 1]) {
            *sv += l.widen();
        }
        std::mem::swap(a, b);
    }
}

/// The row being aggregated and the previous one of the pass.
struct VerticalRows<'a, T> {
    g: &'a [u8],
    gp: &'a [u8],
    prev: &'a [T],
    prev_min: &'a [T],
    first: bool,
}

#[allow(clippy::too_many_arguments)]
fn vertical_chunk<T: PathCost>(
    r: &VerticalRows<T>,
    x0: usize,
    nd: usize,
    nv: usize,
    p1: T,
    table: &[T; 256],
    cost: &[u8],
    cur: &mut [T],
    cmin: &mut [T],
    s: &mut [u16],
) {
    vertical_chunk_simd(r, x0, nd, nv, p1, table, cost, cur, cmin, s)
}

crate::multiversion!(fn vertical_chunk_simd<T: PathCost>(r: &VerticalRows<T>, x0: usize, nd: usize, nv: usize, p1: T, table: &[T; 256], cost: &[u8], cur: &mut [T], cmin: &mut [T], s: &mut [u16]) => vertical_chunk_body);

#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn vertical_chunk_body<T: PathCost>(
    r: &VerticalRows<T>,
    x0: usize,
    nd: usize,
    nv: usize,
    p1: T,
    table: &[T; 256],
    cost: &[u8],
    cur: &mut [T],
    cmin: &mut [T],
    s: &mut [u16],
) {
    let w = r.g.len();
    let block = nv * (nd + 2);
    let n = s.len() / nd;
    for i in 0..n {
        let x = x0 + i;
        let c = &cost[i * nd..(i + 1) * nd];
        let sv = &mut s[i * nd..(i + 1) * nd];
        for k in 0..nv {
            // Path k comes from column x + dx of the previous row.
            let dx: isize = if nv == 1 { 0 } else { k as isize - 1 };
            let xs = x as isize + dx;
            let out = &mut cur[i * block + k * (nd + 2)..i * block + (k + 1) * (nd + 2)];
            let m = if r.first || xs < 0 || xs >= w as isize {
                start(c, out)
            } else {
                let xs = xs as usize;
                let p = &r.prev[xs * block + k * (nd + 2)..xs * block + (k + 1) * (nd + 2)];
                step(
                    p,
                    r.prev_min[xs * nv + k],
                    c,
                    out,
                    p1,
                    table[r.g[x].abs_diff(r.gp[xs]) as usize],
                )
            };
            cmin[i * nv + k] = m;
        }
        // One pass over S for all the pixel's paths.
        let px = &cur[i * block..(i + 1) * block];
        if nv == 3 {
            let (a, b, c) = (&px[1..nd + 1], &px[nd + 3..2 * nd + 3], &px[2 * nd + 5..3 * nd + 5]);
            for d in 0..nd {
                sv[d] += a[d].widen() + b[d].widen() + c[d].widen();
            }
        } else {
            for (a, &l) in sv.iter_mut().zip(&px[1..nd + 1]) {
                *a += l.widen();
            }
        }
    }
}
