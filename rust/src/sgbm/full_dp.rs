//! MODE_SGBM (5 paths: left, top-left, top, top-right, then right) and MODE_HH (8 paths in
//! a top-down and a bottom-up pass). cv2 runs both on one core; here the rows' horizontal
//! paths, winners and horizontal sums run in parallel over rows, and the three paths from
//! the previous row run in parallel over columns. The summation order of cv2 is kept, so
//! the numbers are the same on any thread count.

use super::block_sum::{BoxRules, CostRows};
use super::paths_rows::{horizontal, right_path_and_decide, VerticalRows};
use super::winner::{decide_row, RightMap};
use super::Setup;
use crate::error::Result;
use ndarray::{Array2, ArrayView3};
use rayon::prelude::*;

/// Rows whose costs MODE_SGBM keeps at once: one per core of a 2-core robot computer for
/// the row-parallel phases, few enough that its memory stays at cv2's (a few cost rows).
const SGBM_BLOCK_ROWS: usize = 2;

/// Rows per batch of horizontal sums (computed in parallel) when MODE_HH fills its
/// full-image cost volume; the batch's ring of sums is the only memory beyond cv2's volumes.
const HH_BATCH_ROWS: usize = 4;

pub fn run(
    left: ArrayView3<u8>,
    right: ArrayView3<u8>,
    st: &Setup,
    hh: bool,
) -> Result<Array2<i16>> {
    let g = st.geom;
    let n = g.width1 * g.nd;
    let (h, w) = (g.height, g.width);
    let mut out = Array2::<i16>::zeros((h, w));
    let out_rows = out.as_slice_mut().expect("fresh array is contiguous");
    let batch = if hh { HH_BATCH_ROWS } else { SGBM_BLOCK_ROWS };
    let mut rows = CostRows::new(
        left,
        right,
        g,
        st.ftz,
        (st.sw2, st.sh2),
        st.p2_init,
        BoxRules::Full,
        0,
        batch,
        true,
    )?;
    let mut vert = VerticalRows::new(g.width1, g.nd)?;
    let pen = &st.pen;
    let nd = g.nd;
    let finish = |s: &mut [i16], c: &[i16], o: &mut [i16], with_right: bool| {
        let mut map = RightMap::default();
        if with_right {
            right_path_and_decide(c, s, pen, o, &st.decision, &mut map);
        } else {
            decide_row(s, o, &st.decision, &mut map);
        }
    };
    if !hh {
        let mut c = super::alloc_i16(batch * n, "cost rows")?;
        let mut s = super::alloc_i16(batch * n, "path sums")?;
        for y0 in (0..h).step_by(batch) {
            let r = batch.min(h - y0);
            let (c, s) = (&mut c[..r * n], &mut s[..r * n]);
            rows.fill(c);
            s.par_chunks_mut(n).zip(c.par_chunks(n)).for_each(|(s, c)| {
                s.fill(0);
                horizontal(c, s, nd, true, pen, &mut Vec::new());
            });
            for (s, c) in s.chunks_mut(n).zip(c.chunks(n)) {
                vert.advance(c, s, pen);
            }
            s.par_chunks_mut(n)
                .zip(c.par_chunks(n))
                .zip(out_rows[y0 * w..(y0 + r) * w].par_chunks_mut(w))
                .for_each(|((s, c), o)| finish(s, c, o, true));
        }
    } else {
        let mut c = super::alloc_i16(h * n, "MODE_HH cost volume")?;
        let mut s = super::alloc_i16(h * n, "MODE_HH path sums")?;
        for chunk in c.chunks_mut(batch * n) {
            rows.fill(chunk);
        }
        s.par_chunks_mut(n).zip(c.par_chunks(n)).for_each(|(s, c)| {
            s.fill(0);
            horizontal(c, s, nd, true, pen, &mut Vec::new());
        });
        for (s, c) in s.chunks_mut(n).zip(c.chunks(n)) {
            vert.advance(c, s, pen);
        }
        s.par_chunks_mut(n)
            .zip(c.par_chunks(n))
            .for_each(|(s, c)| horizontal(c, s, nd, false, pen, &mut Vec::new()));
        vert.reset();
        for (s, c) in s.chunks_mut(n).zip(c.chunks(n)).rev() {
            vert.advance(c, s, pen);
        }
        s.par_chunks_mut(n)
            .zip(c.par_chunks(n))
            .zip(out_rows.par_chunks_mut(w))
            .for_each(|((s, c), o)| finish(s, c, o, false));
    }
    Ok(out)
}
