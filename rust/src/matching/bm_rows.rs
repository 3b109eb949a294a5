//! The inner loop of StereoBM (docs/dropins.md §2.7, 2.8): for consecutive rows of one stripe, the SAD of
//! every searched disparity by running sums, and the per-pixel decision (first minimum, texture,
//! uniqueness, sub-pixel). Prefiltered images in, int16 disparities x16 (and their 1/256 values
//! and costs) out.
//!
//! Index k of the cost vector is disparity D - k (D = min_disparity + nd - 1), so the first
//! minimum prefers the larger disparity. For window-centre column c' the left pixel is
//! clamp(c', 0, W-1) and the right pixels are clamp(c' - D, 0, W - nd) + k: the block of nd
//! pixels is clamped as a block. Rows are clamped to the image.
//!
//! Column sums are u16 (at most 255 rows of differences <= 126). Window sums are u16 when
//! bs^2 * 2 cap fits (every default-like setting), else u32: narrower lanes double the
//! disparities per SIMD instruction. All arithmetic is exact integers, so the AVX2 build of the
//! same body gives the same numbers as the portable one.

use crate::simd;

/// What a row pass needs to know about the images and the search.
pub struct RowCtx<'a> {
    pub left: &'a [u8],
    pub right: &'a [u8],
    pub width: usize,
    pub height: usize,
    pub nd: usize,
    pub block: usize,
    pub cap: u8,
    /// Left pixel column and right block start for each window-centre column.
    pub lcol: &'a [u32],
    pub rcol: &'a [u32],
    /// Number of output columns (width1); output column j is image column lofs + j.
    pub width1: usize,
    /// D = min_disparity + nd - 1.
    pub max_disp: i64,
    pub texture_threshold: i64,
    pub uniqueness_ratio: i64,
    /// Output columns whose decision is needed; the others are reported FILTERED (None)
    /// without deciding (their sums are still kept, the window slides over them).
    pub decide_cols: std::ops::Range<usize>,
}

/// One pixel that passed the texture and uniqueness tests: the winning index k (disparity
/// D - k), its cost s and the costs p at k + 1 and n at k - 1 (both = s at the range ends, which
/// makes the sub-pixel offset 0). The division of the sub-pixel step is left to `fine`, run
/// outside the hot loop where consecutive pixels' divisions overlap.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Match {
    pub k: u32,
    pub cost: u32,
    pub p: u32,
    pub n: u32,
}

impl Match {
    /// The disparity in 1/256 px: 256 (D - k) + q, q = C-truncated 256 (p - n) / den.
    #[inline(always)]
    pub fn fine(&self, max_disp: i64) -> i64 {
        let (p, n, s) = (self.p as i64, self.n as i64, self.cost as i64);
        let den = p + n - 2 * s + (p - n).abs();
        let mut q = 0i64;
        if den != 0 {
            // C's truncating division. The quotient lies in [-128, 128] and a non-integer one is
            // at least 1 / den from an integer, far above the f64 rounding error, so truncating
            // the f64 quotient (`as` truncates) gives the same integer, and is much cheaper
            // than an integer division.
            q = ((256 * (p - n)) as f64 / den as f64) as i64;
        }
        256 * (max_disp - self.k as i64) + q
    }
}

/// Per-stripe running sums, reused between rows and calls.
#[derive(Default)]
pub struct RowSums {
    col: Vec<u16>,
    tex: Vec<u32>,
    win16: Vec<u16>,
    win32: Vec<u32>,
    cur16: Vec<u16>,
    cur32: Vec<u32>,
}

/// A window-sum lane type.
trait Lane: Copy + Default + Ord + Into<i64> + Send {
    const MAX: i64;
    fn add(self, c: u16) -> Self;
    fn sub(self, c: u16) -> Self;
    fn from_i64_sat(v: i64) -> Self;
}
impl Lane for u16 {
    const MAX: i64 = u16::MAX as i64;
    #[inline(always)]
    fn add(self, c: u16) -> Self {
        self.wrapping_add(c)
    }
    #[inline(always)]
    fn sub(self, c: u16) -> Self {
        self.wrapping_sub(c)
    }
    #[inline(always)]
    fn from_i64_sat(v: i64) -> Self {
        v.clamp(0, <Self as Lane>::MAX) as u16
    }
}
impl Lane for u32 {
    const MAX: i64 = u32::MAX as i64;
    #[inline(always)]
    fn add(self, c: u16) -> Self {
        self.wrapping_add(c as u32)
    }
    #[inline(always)]
    fn sub(self, c: u16) -> Self {
        self.wrapping_sub(c as u32)
    }
    #[inline(always)]
    fn from_i64_sat(v: i64) -> Self {
        v.clamp(0, <Self as Lane>::MAX) as u32
    }
}

impl RowSums {
    /// Fills the column sums for the window around row `y` from scratch.
    pub fn prime(&mut self, ctx: &RowCtx, y: usize) {
        let ncols = ctx.width1 + ctx.block - 1;
        self.col.clear();
        self.col.resize(ncols * ctx.nd, 0);
        self.tex.clear();
        self.tex.resize(ncols, 0);
        let r = (ctx.block / 2) as i64;
        for i in -r..=r {
            let row = (y as i64 + i).clamp(0, ctx.height as i64 - 1) as usize;
            prime_row_dispatch(ctx, &mut self.col, &mut self.tex, row);
        }
    }

    /// Moves the window from row `y - 1` to row `y` (when `advance`) and decides every output
    /// column of row `y` into `out` (length width1).
    pub fn row(&mut self, ctx: &RowCtx, y: usize, advance: bool, out: &mut [Option<Match>]) {
        let r = (ctx.block / 2) as i64;
        let clamp = |v: i64| v.clamp(0, ctx.height as i64 - 1) as usize;
        let (r_in, r_out) = (clamp(y as i64 + r), clamp(y as i64 - r - 1));
        let update = (advance && r_in != r_out).then_some((r_in, r_out));
        let wide = (ctx.block * ctx.block) as i64 * 2 * ctx.cap as i64 > u16::MAX as i64;
        if wide {
            row_dispatch::<u32>(
                ctx,
                &mut self.col,
                &mut self.tex,
                &mut self.win32,
                &mut self.cur32,
                update,
                out,
            );
        } else {
            #[cfg(target_arch = "x86_64")]
            {
                if simd::level() >= simd::AVX2 {
                    self.win16.resize(ctx.nd, 0);
                    self.cur16.resize(ctx.nd, 0);
                    let (col, tex) = (&mut self.col, &mut self.tex);
                    // SAFETY: the CPU supports AVX2 and POPCNT (simd's AVX2 level); the
                    // function checks its own bounds and returns false when it did nothing.
                    let done = unsafe {
                        match ctx.nd / 16 {
                            1 => avx2::row_pass_fixed::<1>(ctx, col, tex, update, out),
                            2 => avx2::row_pass_fixed::<2>(ctx, col, tex, update, out),
                            3 => avx2::row_pass_fixed::<3>(ctx, col, tex, update, out),
                            4 => avx2::row_pass_fixed::<4>(ctx, col, tex, update, out),
                            5 => avx2::row_pass_fixed::<5>(ctx, col, tex, update, out),
                            6 => avx2::row_pass_fixed::<6>(ctx, col, tex, update, out),
                            7 => avx2::row_pass_fixed::<7>(ctx, col, tex, update, out),
                            8 => avx2::row_pass_fixed::<8>(ctx, col, tex, update, out),
                            _ => avx2::row_pass_u16(ctx, col, tex, &mut self.win16, &mut self.cur16, update, out),
                        }
                    };
                    if done {
                        return;
                    }
                }
            }
            row_dispatch::<u16>(
                ctx,
                &mut self.col,
                &mut self.tex,
                &mut self.win16,
                &mut self.cur16,
                update,
                out,
            );
        }
    }
}

fn prime_row_dispatch(ctx: &RowCtx, col: &mut [u16], tex: &mut [u32], row: usize) {
    #[cfg(target_arch = "x86_64")]
    {
        if simd::level() >= simd::AVX2 {
            // SAFETY: the CPU supports AVX2 (simd::level checked just above); the body is safe Rust and
            // only the instructions the compiler may choose differ.
            unsafe { prime_row_avx2(ctx, col, tex, row) };
            return;
        }
    }
    prime_row(ctx, col, tex, row);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn prime_row_avx2(ctx: &RowCtx, col: &mut [u16], tex: &mut [u32], row: usize) {
    prime_row(ctx, col, tex, row)
}

#[inline(always)]
fn prime_row(ctx: &RowCtx, col: &mut [u16], tex: &mut [u32], row: usize) {
    let (w, nd) = (ctx.width, ctx.nd);
    let lrow = &ctx.left[row * w..(row + 1) * w];
    let rrow = &ctx.right[row * w..(row + 1) * w];
    for (i, c) in col.chunks_exact_mut(nd).enumerate() {
        let lv = lrow[ctx.lcol[i] as usize];
        let rb = ctx.rcol[i] as usize;
        for (ck, &rv) in c.iter_mut().zip(&rrow[rb..rb + nd]) {
            *ck = ck.wrapping_add(lv.abs_diff(rv) as u16);
        }
        tex[i] += lv.abs_diff(ctx.cap) as u32;
    }
}

/// Runs the row pass with the AVX2 build when the CPU has it, else the portable build.
#[allow(clippy::too_many_arguments)]
fn row_dispatch<L: Lane>(
    ctx: &RowCtx,
    col: &mut [u16],
    tex: &mut [u32],
    win: &mut Vec<L>,
    cur: &mut Vec<L>,
    update: Option<(usize, usize)>,
    out: &mut [Option<Match>],
) {
    win.clear();
    win.resize(ctx.nd, L::default());
    cur.clear();
    cur.resize(ctx.nd, L::default());
    #[cfg(target_arch = "x86_64")]
    {
        if simd::level() >= simd::AVX2 {
            // SAFETY: as in prime_row_dispatch.
            unsafe { row_pass_avx2(ctx, col, tex, win, cur, update, out) };
            return;
        }
    }
    row_pass(ctx, col, tex, win, cur, update, out);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[allow(clippy::too_many_arguments)]
unsafe fn row_pass_avx2<L: Lane>(
    ctx: &RowCtx,
    col: &mut [u16],
    tex: &mut [u32],
    win: &mut [L],
    cur: &mut [L],
    update: Option<(usize, usize)>,
    out: &mut [Option<Match>],
) {
    row_pass(ctx, col, tex, win, cur, update, out)
}

/// Adds row `r_in`'s and removes row `r_out`'s absolute differences at window-centre column i.
#[inline(always)]
fn update_column(ctx: &RowCtx, col: &mut [u16], tex: &mut [u32], i: usize, (r_in, r_out): (usize, usize)) {
    let (w, nd) = (ctx.width, ctx.nd);
    let lc = ctx.lcol[i] as usize;
    let rb = ctx.rcol[i] as usize;
    let (li, lo) = (ctx.left[r_in * w + lc], ctx.left[r_out * w + lc]);
    let rin = &ctx.right[r_in * w + rb..r_in * w + rb + nd];
    let rout = &ctx.right[r_out * w + rb..r_out * w + rb + nd];
    let c = &mut col[i * nd..(i + 1) * nd];
    for ((ck, &a), &b) in c.iter_mut().zip(rin).zip(rout) {
        *ck = ck
            .wrapping_add(li.abs_diff(a) as u16)
            .wrapping_sub(lo.abs_diff(b) as u16);
    }
    tex[i] = tex[i] + li.abs_diff(ctx.cap) as u32 - lo.abs_diff(ctx.cap) as u32;
}

/// Lanes per block when looking for the first minimum: one vector compare and a reduction per
/// block, then a scalar scan inside one block only.
const BLOCK: usize = 16;

#[inline(always)]
fn row_pass<L: Lane>(
    ctx: &RowCtx,
    col: &mut [u16],
    tex: &mut [u32],
    win: &mut [L],
    cur: &mut [L],
    update: Option<(usize, usize)>,
    out: &mut [Option<Match>],
) {
    let (nd, bs) = (ctx.nd, ctx.block);
    let mut twin: u32 = 0;
    win.iter_mut().for_each(|v| *v = L::default());
    for i in 0..bs - 1 {
        if let Some(u) = update {
            update_column(ctx, col, tex, i, u);
        }
        for (wk, &ck) in win.iter_mut().zip(&col[i * nd..(i + 1) * nd]) {
            *wk = wk.add(ck);
        }
        twin += tex[i];
    }
    for j in 0..ctx.width1 {
        let i = j + bs - 1;
        if let Some(u) = update {
            update_column(ctx, col, tex, i, u);
        }
        let c_in = &col[i * nd..(i + 1) * nd];
        let mut best = L::from_i64_sat(<L as Lane>::MAX);
        for ((ck, &wk), &a) in cur.iter_mut().zip(win.iter()).zip(c_in) {
            *ck = wk.add(a);
            best = best.min(*ck);
        }
        let t = twin + tex[i];
        out[j] = decide(ctx, cur, best, t as i64);
        let c_out = &col[j * nd..(j + 1) * nd];
        for ((wk, &ck), &b) in win.iter_mut().zip(cur.iter()).zip(c_out) {
            *wk = ck.sub(b);
        }
        twin = t - tex[j];
    }
}

/// The decision of docs/dropins.md §2.8 for one pixel with costs `cost` (k = 0 is disparity D) whose
/// minimum is `best` and texture sum `texture`.
#[inline(always)]
fn decide<L: Lane>(ctx: &RowCtx, cost: &[L], best: L, texture: i64) -> Option<Match> {
    let nd = cost.len();
    if texture < ctx.texture_threshold {
        return None;
    }
    let mut k = 0;
    for (b, block) in cost.chunks(BLOCK).enumerate() {
        if block.iter().fold(false, |acc, &c| acc | (c == best)) {
            k = b * BLOCK + block.iter().position(|&c| c == best).unwrap_or(0);
            break;
        }
    }
    let s: i64 = best.into();
    if ctx.uniqueness_ratio > 0 {
        let thr = L::from_i64_sat(s + s * ctx.uniqueness_ratio / 100);
        // Count every cost within the threshold, then take back the exempt k-1, k, k+1.
        let within = cost.iter().fold(0usize, |acc, &c| acc + (c <= thr) as usize);
        let near = (k.saturating_sub(1)..(k + 2).min(nd))
            .filter(|&i| cost[i] <= thr)
            .count();
        if within > near {
            return None;
        }
    }
    Some(decide_tail(cost, k, s))
}

/// The match record for winner `k` of cost `s`.
#[inline(always)]
fn decide_tail<L: Lane>(cost: &[L], k: usize, s: i64) -> Match {
    let (p, n) = if k > 0 && k + 1 < cost.len() {
        (cost[k + 1].into(), cost[k - 1].into())
    } else {
        (s, s)
    };
    Match {
        k: k as u32,
        cost: s as u32,
        p: p as u32,
        n: n as u32,
    }
}

#[cfg(target_arch = "x86_64")]
mod avx2;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_minimum_goes_to_the_larger_disparity_and_uniqueness_spares_neighbours() {
        let ctx = RowCtx {
            left: &[],
            right: &[],
            width: 0,
            height: 0,
            nd: 20,
            block: 5,
            cap: 31,
            lcol: &[],
            rcol: &[],
            width1: 0,
            max_disp: 19,
            texture_threshold: 0,
            uniqueness_ratio: 10,
            decide_cols: 0..usize::MAX,
        };
        let mut c: Vec<u16> = (0..20).map(|i| 100 + 10 * i).collect();
        c[3] = 50;
        c[17] = 50;
        c[4] = 52; // a neighbour within the threshold is exempt
        let m = decide(&ctx, &c, 50, 0);
        assert_eq!(m, None, "a far cost within 10 % makes the pixel ambiguous");
        c[17] = 60;
        let m = decide(&ctx, &c, 50, 0).unwrap();
        // k = 3 -> d = 16; p = c[4] = 52, n = c[2] = 120: den = 52 + 120 - 100 + 68 = 140,
        // q = 256 * (52 - 120) / 140 = -124 (truncated).
        assert_eq!(
            m,
            Match {
                k: 3,
                cost: 50,
                p: 52,
                n: 120
            }
        );
        assert_eq!(m.fine(19), 256 * 16 - 124);
        assert_eq!(
            decide(
                &RowCtx {
                    texture_threshold: 5,
                    ..ctx
                },
                &c,
                50,
                4
            ),
            None
        );
    }
}
