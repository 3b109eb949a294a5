//! MODE_HH4: four paths (top, bottom, left, right, summed in that order) over a full-image
//! cost volume. cv2 builds the volume in 8 column ranges that each start their sums afresh
//! (its multi-threaded split; this matters only once sums saturate) and never accumulates
//! the bottom SH2 rows (spec 3.4); both are reproduced.

use super::block_sum::{BoxRules, BoxSum, CostRows};
use super::path::{reset_row, step, Penalties};
use super::paths_rows::horizontal;
use super::winner::{decide_row, RightMap};
use super::Setup;
use crate::error::Result;
use ndarray::{Array2, ArrayView3};
use rayon::prelude::*;

const BATCH_ROWS: usize = 4;
/// cv2's `parallel_for_(..., nstripes = 8)` over the computed columns.
const COLUMN_RANGES: usize = 8;
/// Columns per task of the vertical passes (each column's paths are independent).
const COLUMNS_PER_TASK: usize = 16;

/// cv2's stripe boundaries: stripe i starts at floor((i * len + nstripes/2) / nstripes).
pub fn column_ranges(width1: usize) -> Vec<(usize, usize)> {
    let b = |i: usize| (i * width1 + COLUMN_RANGES / 2) / COLUMN_RANGES;
    (0..COLUMN_RANGES).map(|i| (b(i), b(i + 1))).collect()
}

pub fn run(left: ArrayView3<u8>, right: ArrayView3<u8>, st: &Setup) -> Result<Array2<i16>> {
    let g = st.geom;
    let (nd, n, h, w) = (g.nd, g.width1 * g.nd, g.height, g.width);
    let rules = BoxRules::Hh4 {
        ranges: column_ranges(g.width1),
    };
    let mut rows = CostRows::new(BoxSum::new(left, right, g, st.ftz, (st.sw2, st.sh2), st.p2_init, rules, 0), BATCH_ROWS, true)?;
    let mut c = super::alloc_i16(h * n, "MODE_HH4 cost volume")?;
    let mut s = super::alloc_i16(h * n, "MODE_HH4 path sums")?;
    for chunk in c.chunks_mut(BATCH_ROWS * n) {
        rows.fill(chunk);
    }
    let pen = &st.pen;
    // Vertical passes, column blocks in parallel; each task owns its columns of every row.
    let blocks = g.width1.div_ceil(COLUMNS_PER_TASK);
    let mut parts: Vec<Vec<&mut [i16]>> = (0..blocks).map(|_| Vec::with_capacity(h)).collect();
    for row in s.chunks_mut(n) {
        for (b, part) in row.chunks_mut(COLUMNS_PER_TASK * nd).enumerate() {
            parts[b].push(part);
        }
    }
    parts.into_par_iter().enumerate().for_each(|(b, mut acc)| vertical_block(&c, &mut acc, b * COLUMNS_PER_TASK, n, nd, pen));
    let mut out = Array2::<i16>::zeros((h, w));
    let out_rows = out.as_slice_mut().expect("fresh array is contiguous");
    s.par_chunks_mut(n)
        .zip(c.par_chunks(n))
        .zip(out_rows.par_chunks_mut(w))
        .for_each(|((s, c), o)| {
            let mut buf = Vec::new();
            horizontal(c, s, nd, true, pen, &mut buf);
            horizontal(c, s, nd, false, pen, &mut buf);
            decide_row(s, o, &st.decision, &mut RightMap::default());
        });
    Ok(out)
}

crate::multiversion!(fn vertical_block(c: &[i16], acc: &mut [&mut [i16]], x0: usize, n: usize, nd: usize, pen: &Penalties) => vertical_block_body);

/// The top and bottom paths of one block of columns; `acc[y]` is the block's part of row y
/// of the path sums.
#[inline(always)]
fn vertical_block_body(c: &[i16], acc: &mut [&mut [i16]], x0: usize, n: usize, nd: usize, pen: &Penalties) {
    let h = acc.len();
    let cols = acc.first().map_or(0, |p| p.len() / nd);
    let mut prev = vec![0i16; cols * (nd + 2)];
    let mut cur = prev.clone();
    let mut m = vec![0i16; cols];
    for top_down in [true, false] {
        prev.chunks_mut(nd + 2).for_each(reset_row);
        cur.chunks_mut(nd + 2).for_each(reset_row);
        m.fill(0);
        for i in 0..h {
            let y = if top_down { i } else { h - 1 - i };
            for j in 0..cols {
                let cx = &c[y * n + (x0 + j) * nd..y * n + (x0 + j + 1) * nd];
                let sx = &mut acc[y][j * nd..(j + 1) * nd];
                let pr = &prev[j * (nd + 2)..(j + 1) * (nd + 2)];
                m[j] = step(pr, m[j], cx, &mut cur[j * (nd + 2)..(j + 1) * (nd + 2)], Some(sx), pen);
            }
            std::mem::swap(&mut prev, &mut cur);
        }
    }
}
