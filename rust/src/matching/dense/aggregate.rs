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
//! vertical/diagonal ones, top-down and bottom-up, one row after the other with the row's
//! pixels in parallel (each depends on the previous row only). 4 paths: the horizontal two and
//! the vertical two; 8 paths: also the four diagonals. All arithmetic is integer and every
//! value is computed the same way whatever the split, so results do not depend on threads.

// The row kernels take their rows and scratch as separate slices (so the borrows stay
// disjoint) and their parameters by value; the SIMD dispatch macro repeats the signature.
#![allow(clippy::too_many_arguments)]

use rayon::prelude::*;

/// Sentinel below disparity 0 and above the last: never chosen, far from u16 overflow.
const FAR: u16 = u16::MAX / 2;
/// Pixels per parallel task in the row-sequential passes: a few tasks per row (each row
/// waits for the previous one, so every task is a synchronisation) with thousands of
/// disparity cells each to vectorise over.
const CHUNK_PX: usize = 160;

/// Largest costs the aggregation accepts, so that the sum of 8 paths fits u16:
/// 8 * (255 + MAX_P2) < FAR.
pub const MAX_P2: u16 = 3000;

/// Matching costs of every pixel and disparity index (u8, pixel-major, disparity index
/// fastest), row by row: `row(y)` is w * nd values.
pub trait CostRows: Sync {
    fn row(&self, y: usize) -> &[u8];
}

/// A cost volume held in memory.
pub struct CostVolume<'a> {
    pub costs: &'a [u8],
    pub row_len: usize,
}

impl CostRows for CostVolume<'_> {
    fn row(&self, y: usize) -> &[u8] {
        &self.costs[y * self.row_len..(y + 1) * self.row_len]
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

/// Row scratch of the aggregation, kept between calls.
#[derive(Default)]
pub struct AggregateScratch {
    prev: Vec<u16>,
    cur: Vec<u16>,
    prev_min: Vec<u16>,
    cur_min: Vec<u16>,
    rows: Vec<HorizontalScratch>,
}

#[derive(Default)]
struct HorizontalScratch {
    a: Vec<u16>,
    b: Vec<u16>,
}

/// Bytes of scratch (beyond S) that `aggregate` allocates for an image w pixels wide.
pub fn scratch_bytes(w: usize, nd: usize, paths: usize) -> usize {
    let nv = if paths == 8 { 3 } else { 1 };
    2 * (2 * w * nv * (nd + 2) + 2 * w * nv) + 2 * 64 * 2 * (nd + 2)
}

/// One step of a path: `cur[1..=nd]` from `prev` (nd + 2 values, FAR at both ends) and the
/// pixel's costs; returns min_k cur. `prev_min` is min_k prev.
#[inline(always)]
fn step(prev: &[u16], prev_min: u16, cost: &[u8], cur: &mut [u16], p1: u16, p2: u16) -> u16 {
    let nd = cost.len();
    let jump = prev_min + p2;
    let (lo, mid, hi) = (&prev[..nd], &prev[1..nd + 1], &prev[2..nd + 2]);
    let out = &mut cur[1..nd + 1];
    let mut m = u16::MAX;
    for i in 0..nd {
        let best = mid[i]
            .min(lo[i].saturating_add(p1))
            .min(hi[i].saturating_add(p1))
            .min(jump);
        let v = cost[i] as u16 + (best - prev_min);
        out[i] = v;
        m = m.min(v);
    }
    m
}

/// A path's first pixel: L = C.
#[inline(always)]
fn start(cost: &[u8], cur: &mut [u16]) -> u16 {
    let nd = cost.len();
    let mut m = u16::MAX;
    for (o, &c) in cur[1..nd + 1].iter_mut().zip(cost) {
        *o = c as u16;
        m = m.min(c as u16);
    }
    m
}

fn fresh(buf: &mut Vec<u16>, len: usize) {
    buf.clear();
    buf.resize(len, FAR);
}

/// Aggregates the costs of an `h x w` image with `nd` disparity indices into `s`
/// (h * w * nd, pixel-major); `guide` is the left image (h * w). `paths` is 4 or 8.
#[allow(clippy::too_many_arguments)]
pub fn aggregate<C: CostRows>(
    costs: &C,
    guide: &[u8],
    h: usize,
    w: usize,
    nd: usize,
    paths: usize,
    pen: Penalties,
    s: &mut [u16],
    scratch: &mut AggregateScratch,
) {
    debug_assert!(s.len() == h * w * nd && guide.len() == h * w && nd > 0);
    let table = p2_table(pen);
    let row_len = w * nd;
    // Horizontal paths: rows are independent. 64-row stripes: a handful per thread.
    let stripe = 64usize;
    let n_stripes = h.div_ceil(stripe);
    scratch.rows.resize_with(n_stripes, HorizontalScratch::default);
    s.par_chunks_mut(stripe * row_len)
        .zip(scratch.rows.par_iter_mut())
        .enumerate()
        .for_each(|(i, (rows, hs))| {
            fresh(&mut hs.a, nd + 2);
            fresh(&mut hs.b, nd + 2);
            for (k, srow) in rows.chunks_exact_mut(row_len).enumerate() {
                let y = i * stripe + k;
                horizontal_row(
                    costs.row(y),
                    &guide[y * w..(y + 1) * w],
                    nd,
                    pen.p1,
                    &table,
                    srow,
                    &mut hs.a,
                    &mut hs.b,
                );
            }
        });
    // Vertical and diagonal paths, top-down then bottom-up.
    let nv = if paths == 8 { 3 } else { 1 };
    let block = nv * (nd + 2);
    let stop = crate::cancel::token();
    for down in [true, false] {
        fresh(&mut scratch.prev, w * block);
        fresh(&mut scratch.cur, w * block);
        scratch.prev_min.clear();
        scratch.prev_min.resize(w * nv, 0);
        scratch.cur_min.clear();
        scratch.cur_min.resize(w * nv, 0);
        for k in 0..h {
            stop.check();
            let y = if down { k } else { h - 1 - k };
            let yp = if down { y.wrapping_sub(1) } else { y + 1 };
            let first = k == 0;
            let g = &guide[y * w..(y + 1) * w];
            let gp = if first { g } else { &guide[yp * w..(yp + 1) * w] };
            let (prev, prev_min) = (&scratch.prev, &scratch.prev_min);
            let srow = &mut s[y * row_len..(y + 1) * row_len];
            srow.par_chunks_mut(CHUNK_PX * nd)
                .zip(scratch.cur.par_chunks_mut(CHUNK_PX * block))
                .zip(scratch.cur_min.par_chunks_mut(CHUNK_PX * nv))
                .enumerate()
                .for_each(|(c, ((sc, cur), cmin))| {
                    let x0 = c * CHUNK_PX;
                    let cost = &costs.row(y)[x0 * nd..(x0 * nd + sc.len())];
                    let rows = VerticalRows {
                        g,
                        gp,
                        prev,
                        prev_min,
                        first,
                    };
                    vertical_chunk(&rows, x0, nd, nv, pen.p1, &table, cost, cur, cmin, sc);
                });
            std::mem::swap(&mut scratch.prev, &mut scratch.cur);
            std::mem::swap(&mut scratch.prev_min, &mut scratch.cur_min);
        }
    }
}

#[allow(clippy::too_many_arguments)]
fn horizontal_row(
    cost: &[u8],
    g: &[u8],
    nd: usize,
    p1: u16,
    table: &[u16; 256],
    s: &mut [u16],
    a: &mut Vec<u16>,
    b: &mut Vec<u16>,
) {
    horizontal_row_simd(cost, g, nd, p1, table, s, a, b)
}

crate::multiversion!(fn horizontal_row_simd(cost: &[u8], g: &[u8], nd: usize, p1: u16, table: &[u16; 256], s: &mut [u16], a: &mut Vec<u16>, b: &mut Vec<u16>) => horizontal_row_body);

#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn horizontal_row_body(
    cost: &[u8],
    g: &[u8],
    nd: usize,
    p1: u16,
    table: &[u16; 256],
    s: &mut [u16],
    a: &mut Vec<u16>,
    b: &mut Vec<u16>,
) {
    let w = g.len();
    // Left to right: S = L.
    let mut m = 0;
    for x in 0..w {
        let c = &cost[x * nd..(x + 1) * nd];
        m = if x == 0 {
            start(c, b)
        } else {
            step(a, m, c, b, p1, table[g[x].abs_diff(g[x - 1]) as usize])
        };
        s[x * nd..(x + 1) * nd].copy_from_slice(&b[1..nd + 1]);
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
            *sv += l;
        }
        std::mem::swap(a, b);
    }
}

/// The row being aggregated and the previous one of the pass.
struct VerticalRows<'a> {
    g: &'a [u8],
    gp: &'a [u8],
    prev: &'a [u16],
    prev_min: &'a [u16],
    first: bool,
}

#[allow(clippy::too_many_arguments)]
fn vertical_chunk(
    r: &VerticalRows,
    x0: usize,
    nd: usize,
    nv: usize,
    p1: u16,
    table: &[u16; 256],
    cost: &[u8],
    cur: &mut [u16],
    cmin: &mut [u16],
    s: &mut [u16],
) {
    vertical_chunk_simd(r, x0, nd, nv, p1, table, cost, cur, cmin, s)
}

crate::multiversion!(fn vertical_chunk_simd(r: &VerticalRows, x0: usize, nd: usize, nv: usize, p1: u16, table: &[u16; 256], cost: &[u8], cur: &mut [u16], cmin: &mut [u16], s: &mut [u16]) => vertical_chunk_body);

#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn vertical_chunk_body(
    r: &VerticalRows,
    x0: usize,
    nd: usize,
    nv: usize,
    p1: u16,
    table: &[u16; 256],
    cost: &[u8],
    cur: &mut [u16],
    cmin: &mut [u16],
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
                sv[d] += a[d] + b[d] + c[d];
            }
        } else {
            for (a, &l) in sv.iter_mut().zip(&px[1..nd + 1]) {
                *a += l;
            }
        }
    }
}
