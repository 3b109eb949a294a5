//! Per-row matching cost of cv2.StereoSGBM: Birchfield-Tomasi sampling-insensitive
//! differences on two "planes" per channel (a clipped horizontal Sobel and the raw
//! intensity), summed over planes. Units: grey levels (raw planes divided by 4).
//! `cost[x*nd + d]` is the cost of left column `min_x1 + x` against right column
//! `min_x1 + x - (min_d + d)`.

use super::cost::PixelCost;
use ndarray::ArrayView3;

/// The planes of one image row, each `width` bytes, with the BT lower/upper half-sample
/// envelopes. Right-image rows are stored reversed so that increasing disparity walks
/// forward in memory (vectorisable over disparities).
#[derive(Default)]
pub struct RowPlanes {
    value: Vec<u8>,
    lo: Vec<u8>,
    hi: Vec<u8>,
}

/// Fills the `2*cn` planes of row `y`: Sobel planes first, then raw planes (cv2's order,
/// which only matters for the `>> 2` of raw planes). Columns 0 and W-1 hold `ftz` in every
/// plane (cv2 fills them from its clip table), wrapped to a byte as cv2's uint8 table does.
fn fill_planes(img: &ArrayView3<u8>, y: usize, ftz: i32, reversed: bool, out: &mut RowPlanes) {
    let (h, w, cn) = img.dim();
    let planes = 2 * cn;
    out.value.clear();
    out.value.resize(planes * w, ftz as u8);
    let yn = if y > 0 { y - 1 } else { y };
    let ys = if y + 1 < h { y + 1 } else { y };
    // The three source rows as (W*cn) slices: borrowed when the image rows are contiguous.
    let row = |yy: usize| -> std::borrow::Cow<'_, [u8]> {
        let r = img.slice(ndarray::s![yy, .., ..]);
        match r.to_slice() {
            Some(sl) => std::borrow::Cow::Borrowed(sl),
            None => std::borrow::Cow::Owned(r.iter().copied().collect()),
        }
    };
    let (rc, rn, rs) = (row(y), row(yn), row(ys));
    out.lo.resize(planes * w, 0);
    out.hi.resize(planes * w, 0);
    planes_row(&rc, &rn, &rs, cn, ftz, reversed, out);
}

crate::multiversion!(fn planes_row(rc: &[u8], rn: &[u8], rs: &[u8], cn: usize, ftz: i32, reversed: bool, out: &mut RowPlanes) => planes_row_body);

#[inline(always)]
fn planes_row_body(rc: &[u8], rn: &[u8], rs: &[u8], cn: usize, ftz: i32, reversed: bool, out: &mut RowPlanes) {
    let w = rc.len() / cn.max(1);
    if w >= 3 {
        for c in 0..cn {
            // In image order (a forward loop the compiler vectorises), reversed afterwards.
            let at = |r: &[u8], x: usize| r[x * cn + c] as i16;
            // |g| <= 1020, so a larger clip is no clip; the sum wraps to a byte like cv2's table
            let (clip, offset) = (ftz.min(1024) as i16, ftz as u8);
            let sobel = &mut out.value[c * w + 1..(c + 1) * w - 1];
            let g = |d: [i16; 6]| 2 * (d[0] - d[1]) + (d[2] - d[3]) + (d[4] - d[5]);
            let put = |g: i16| (g.clamp(-clip, clip) as u8).wrapping_add(offset);
            if cn == 1 {
                // equal-length slices: one vector loop
                let n = w - 2;
                let (c2, c0, n2, n0, s2, s0) = (
                    &rc[2..n + 2],
                    &rc[..n],
                    &rn[2..n + 2],
                    &rn[..n],
                    &rs[2..n + 2],
                    &rs[..n],
                );
                for (i, o) in sobel[..n].iter_mut().enumerate() {
                    *o = put(g([c2[i], c0[i], n2[i], n0[i], s2[i], s0[i]].map(|v| v as i16)));
                }
            } else {
                for (i, o) in sobel.iter_mut().enumerate() {
                    let x = i + 1;
                    *o = put(g([
                        at(rc, x + 1),
                        at(rc, x - 1),
                        at(rn, x + 1),
                        at(rn, x - 1),
                        at(rs, x + 1),
                        at(rs, x - 1),
                    ]));
                }
            }
            let raw = &mut out.value[(cn + c) * w..(cn + c + 1) * w];
            for x in 1..w - 1 {
                raw[x] = rc[x * cn + c];
            }
        }
        if reversed {
            out.value.chunks_mut(w).for_each(|p| p.reverse());
        }
    }
    for p in 0..2 * cn {
        let span = p * w..(p + 1) * w;
        envelopes(&out.value[span.clone()], &mut out.lo[span.clone()], &mut out.hi[span]);
    }
}

/// BT's half-sample envelopes: lo/hi = min/max(v, (v + left)/2, (v + right)/2), the
/// missing neighbour at either end replaced by v itself.
#[inline(always)]
fn envelopes(v: &[u8], lo: &mut [u8], hi: &mut [u8]) {
    let w = v.len().min(lo.len()).min(hi.len());
    if w == 0 {
        return;
    }
    let half = |a: u8, b: u8| ((a as u16 + b as u16) / 2) as u8;
    let edge = |x: usize, l: u8, r: u8| (v[x].min(l).min(r), v[x].max(l).max(r));
    (lo[0], hi[0]) = edge(0, v[0], if w > 1 { half(v[0], v[1]) } else { v[0] });
    if w == 1 {
        return;
    }
    (lo[w - 1], hi[w - 1]) = edge(w - 1, half(v[w - 1], v[w - 2]), v[w - 1]);
    let n = w - 2;
    let (a, b, c) = (&v[..n], &v[1..n + 1], &v[2..n + 2]);
    let (lo, hi) = (&mut lo[1..n + 1], &mut hi[1..n + 1]);
    for i in 0..n {
        let (l, r) = (half(b[i], a[i]), half(b[i], c[i]));
        lo[i] = b[i].min(l).min(r);
        hi[i] = b[i].max(l).max(r);
    }
}

/// Reusable buffers for one thread computing cost rows.
#[derive(Default)]
pub struct PixelCostScratch {
    left: RowPlanes,
    right: RowPlanes,
}

/// Geometry shared by the cost kernels.
#[derive(Clone, Copy, Debug)]
pub struct Geometry {
    pub height: usize,
    pub width: usize,
    pub channels: usize,
    pub min_d: i32,
    pub nd: usize,
    /// First computed column, `max(min_d + nd, 0)`.
    pub min_x1: usize,
    /// Number of computed columns.
    pub width1: usize,
}

/// cv2.StereoSGBM's cost: BT differences of the prefiltered (Sobel, capped at `ftz`) and raw
/// planes of (H, W, channels) uint8 images.
#[derive(Clone, Copy)]
pub struct BirchfieldTomasi<'a> {
    left: ArrayView3<'a, u8>,
    right: ArrayView3<'a, u8>,
    geom: Geometry,
    ftz: i32,
}

impl<'a> BirchfieldTomasi<'a> {
    /// `left`/`right` have the shape `geom` describes (checked by the caller's setup).
    pub fn new(left: ArrayView3<'a, u8>, right: ArrayView3<'a, u8>, geom: Geometry, ftz: i32) -> Self {
        BirchfieldTomasi { left, right, geom, ftz }
    }
}

impl PixelCost for BirchfieldTomasi<'_> {
    type Scratch = PixelCostScratch;

    fn geometry(&self) -> &Geometry {
        &self.geom
    }

    #[inline]
    fn cost_row(&self, y: usize, scratch: &mut PixelCostScratch, cost: &mut [i16]) {
        let geom = &self.geom;
        let (w, nd, cn) = (geom.width, geom.nd, geom.channels);
        fill_planes(&self.left, y, self.ftz, false, &mut scratch.left);
        fill_planes(&self.right, y, self.ftz, true, &mut scratch.right);
        // At most 2*cn planes of 255 each: the sums fit int16, so they go straight into `cost`.
        let cost = &mut cost[..geom.width1 * nd];
        all_planes(&scratch.left, &scratch.right, w, cn, geom.min_x1, geom.min_d, nd, cost);
    }
}

crate::multiversion!(fn all_planes(left: &RowPlanes, right: &RowPlanes, w: usize, cn: usize, min_x1: usize, min_d: i32, nd: usize, cost: &mut [i16]) => all_planes_body);

/// Every computed column's BT costs summed over the planes (raw planes `>> 2`), written
/// once per column in fixed chunks of disparities.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn all_planes_body(
    left: &RowPlanes,
    right: &RowPlanes,
    w: usize,
    cn: usize,
    min_x1: usize,
    min_d: i32,
    nd: usize,
    cost: &mut [i16],
) {
    for (x, out) in cost.chunks_exact_mut(nd).enumerate() {
        let xi = min_x1 + x;
        // Reversed right column of disparity min_d: w-1-(xi-min_d); in range because
        // min_x1 >= min_d + nd and xi < w + min(min_d, 0).
        let j0 = (w as i64 - 1 - xi as i64 + min_d as i64) as usize;
        let mut d = 0;
        // (64 byte lanes fill an AVX-512 register; the int16 sums take two)
        while d + 64 <= nd {
            bt_chunk::<64>(left, right, w, cn, xi, j0 + d, &mut out[d..d + 64]);
            d += 64;
        }
        while d + 32 <= nd {
            bt_chunk::<32>(left, right, w, cn, xi, j0 + d, &mut out[d..d + 32]);
            d += 32;
        }
        while d + 8 <= nd {
            bt_chunk::<8>(left, right, w, cn, xi, j0 + d, &mut out[d..d + 8]);
            d += 8;
        }
        while d < nd {
            bt_chunk::<1>(left, right, w, cn, xi, j0 + d, &mut out[d..d + 1]);
            d += 1;
        }
    }
}

/// L consecutive disparities of one column: sum over planes of BT's
/// min(max(u - v_hi, v_lo - u), max(v - u_hi, u_lo - v)), saturating at 0 (u8).
#[inline(always)]
fn bt_chunk<const L: usize>(
    left: &RowPlanes,
    right: &RowPlanes,
    w: usize,
    cn: usize,
    xi: usize,
    j: usize,
    out: &mut [i16],
) {
    let mut acc = [0i16; L];
    for p in 0..2 * cn {
        let shift = if p < cn { 0 } else { 2 };
        let i = p * w + xi;
        let (u, u0, u1) = (left.value[i], left.lo[i], left.hi[i]);
        let r = p * w + j..p * w + j + L;
        let v: &[u8; L] = right.value[r.clone()].try_into().expect("chunk in row");
        let v0: &[u8; L] = right.lo[r.clone()].try_into().expect("chunk in row");
        let v1: &[u8; L] = right.hi[r].try_into().expect("chunk in row");
        for k in 0..L {
            let c0 = u.saturating_sub(v1[k]).max(v0[k].saturating_sub(u));
            let c1 = v[k].saturating_sub(u1).max(u0.saturating_sub(v[k]));
            acc[k] += (c0.min(c1) >> shift) as i16;
        }
    }
    out.copy_from_slice(&acc);
}
