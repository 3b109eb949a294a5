//! The inner loop of StereoBM (spec 2.7, 2.8): for consecutive rows of one stripe, the SAD of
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

use std::sync::atomic::{AtomicBool, Ordering::Relaxed};

/// Tests set this to run the portable row pass on an AVX2 machine and compare the two.
pub static FORCE_PORTABLE: AtomicBool = AtomicBool::new(false);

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
            row_dispatch::<u32>(ctx, &mut self.col, &mut self.tex, &mut self.win32, &mut self.cur32, update, out);
        } else {
            #[cfg(target_arch = "x86_64")]
            {
                if std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("popcnt") && !FORCE_PORTABLE.load(Relaxed) {
                    self.win16.resize(ctx.nd, 0);
                    self.cur16.resize(ctx.nd, 0);
                    // SAFETY: the CPU supports AVX2 and POPCNT (checked just above); the
                    // function checks its own bounds and returns false when it did nothing.
                    let (col, tex) = (&mut self.col, &mut self.tex);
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
            row_dispatch::<u16>(ctx, &mut self.col, &mut self.tex, &mut self.win16, &mut self.cur16, update, out);
        }
    }
}

fn prime_row_dispatch(ctx: &RowCtx, col: &mut [u16], tex: &mut [u32], row: usize) {
    #[cfg(target_arch = "x86_64")]
    {
        if std::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2 (checked just above); the body is safe Rust and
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
        if std::is_x86_feature_detected!("avx2") {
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
        *ck = ck.wrapping_add(li.abs_diff(a) as u16).wrapping_sub(lo.abs_diff(b) as u16);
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

/// The decision of spec 2.8 for one pixel with costs `cost` (k = 0 is disparity D) whose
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
        let near = (k.saturating_sub(1)..(k + 2).min(nd)).filter(|&i| cost[i] <= thr).count();
        if within > near {
            return None;
        }
    }
    Some(decide_tail(cost, k, s))
}

/// The match record for winner `k` of cost `s`.
#[inline(always)]
fn decide_tail<L: Lane>(cost: &[L], k: usize, s: i64) -> Match {
    let (p, n) = if k > 0 && k + 1 < cost.len() { (cost[k + 1].into(), cost[k - 1].into()) } else { (s, s) };
    Match { k: k as u32, cost: s as u32, p: p as u32, n: n as u32 }
}

#[cfg(target_arch = "x86_64")]
mod avx2 {
    //! The u16 row pass with AVX2 intrinsics: 16 disparities per instruction. Same arithmetic
    //! as the portable `row_pass` (modular u16 sums that end exact, unsigned minimum, first
    //! index of the minimum, the same inclusive uniqueness count), so the same numbers.
    use super::{decide_tail, Match, RowCtx};
    use std::arch::x86_64::*;

    /// Checks every bound the pointer arithmetic of `row_pass_u16` relies on. They hold by
    /// construction (RowSums::prime, stereo_bm::run); if not, the caller runs the safe pass.
    fn bounds_hold(ctx: &RowCtx, col: &[u16], tex: &[u32], update: Option<(usize, usize)>, out: &[Option<Match>]) -> bool {
        let (nd, w, h) = (ctx.nd, ctx.width, ctx.height);
        let ncols = ctx.width1 + ctx.block - 1;
        nd % 16 == 0
            && nd > 0
            && ctx.block >= 1
            && col.len() >= ncols * nd
            && tex.len() >= ncols
            && out.len() >= ctx.width1
            && ctx.left.len() >= h * w
            && ctx.right.len() >= h * w
            && ctx.lcol.len() >= ncols
            && ctx.rcol.len() >= ncols
            && update.map_or(true, |(a, b)| a < h && b < h)
            && ctx.lcol[..ncols].iter().all(|&c| (c as usize) < w)
            && ctx.rcol[..ncols].iter().all(|&c| c as usize + nd <= w)
    }

    #[target_feature(enable = "avx2")]
    #[inline]
    unsafe fn load(p: *const u16) -> __m256i {
        _mm256_loadu_si256(p as *const __m256i)
    }

    #[target_feature(enable = "avx2")]
    #[inline]
    unsafe fn store(p: *mut u16, v: __m256i) {
        _mm256_storeu_si256(p as *mut __m256i, v)
    }

    /// 16 bytes widened to u16.
    #[target_feature(enable = "avx2")]
    #[inline]
    unsafe fn load_u8(p: *const u8) -> __m256i {
        _mm256_cvtepu8_epi16(_mm_loadu_si128(p as *const __m128i))
    }

    /// Bit 16 k + l of the result is lane l of `masks[k]` (each lane all ones or all zeros);
    /// N <= 8, so 128 bits hold them all.
    #[target_feature(enable = "avx2")]
    #[inline]
    unsafe fn lane_bits<const N: usize>(masks: &[__m256i; N]) -> u128 {
        let mut words = [0u32; 4];
        let mut k = 0;
        while k < N {
            let b = if k + 1 < N { masks[k + 1] } else { _mm256_setzero_si256() };
            // packs interleaves 128-bit halves: [a0-7 b0-7 a8-15 b8-15]; the permute restores
            // [a0-15 b0-15], so byte i of the movemask is lane i of a, byte 16 + i lane i of b.
            let packed = _mm256_permute4x64_epi64::<0b11_01_10_00>(_mm256_packs_epi16(masks[k], b));
            words[k / 2] = _mm256_movemask_epi8(packed) as u32;
            k += 2;
        }
        // Up to 64 lanes in one u64 (the common nd <= 64), without 128-bit shifts.
        if N <= 4 {
            (words[0] as u64 | (words[1] as u64) << 32) as u128
        } else {
            (words[0] as u64 | (words[1] as u64) << 32) as u128 | ((words[2] as u64 | (words[3] as u64) << 32) as u128) << 64
        }
    }

    /// The row pass for nd = 16 N with the window sums and the cost vector of a pixel held in
    /// N registers (no loads or stores for them). Returns false when `bounds_hold` fails.
    #[target_feature(enable = "avx2,popcnt")]
    pub unsafe fn row_pass_fixed<const N: usize>(
        ctx: &RowCtx,
        col: &mut [u16],
        tex: &mut [u32],
        update: Option<(usize, usize)>,
        out: &mut [Option<Match>],
    ) -> bool {
        if ctx.nd != 16 * N || !bounds_hold(ctx, col, tex, update, out) {
            return false;
        }
        let (nd, bs, w) = (ctx.nd, ctx.block, ctx.width);
        // SAFETY: as in row_pass_u16 (bounds_hold).
        let colp = col.as_mut_ptr();
        let (lp, rp) = (ctx.left.as_ptr(), ctx.right.as_ptr());
        let cap = ctx.cap;
        // Column i's sums moved to the new row (when the window moves), into `$v`. A macro,
        // not a closure, so that it is always inlined and `$v` stays in registers.
        macro_rules! advance_column {
            ($i:expr, $v:ident) => {
                let i = $i;
                let c = colp.add(i * nd);
                match update {
                    Some((ri, ro)) => {
                        let (lc, rb) = (ctx.lcol[i] as usize, ctx.rcol[i] as usize);
                        let (li, lo) = (*lp.add(ri * w + lc), *lp.add(ro * w + lc));
                        let (vi, vo) = (_mm256_set1_epi16(li as i16), _mm256_set1_epi16(lo as i16));
                        let (bi, bo) = (_mm256_set1_epi8(li as i8), _mm256_set1_epi8(lo as i8));
                        let (rin, rout) = (rp.add(ri * w + rb), rp.add(ro * w + rb));
                        // 32 disparities at a time in bytes: prefiltered values are <= 126, so
                        // |l - r| <= 126 and the change |li - a| - |lo - b| fits an i8.
                        let mut k = 0;
                        while k + 1 < N {
                            let a = _mm256_loadu_si256(rin.add(16 * k) as *const __m256i);
                            let b = _mm256_loadu_si256(rout.add(16 * k) as *const __m256i);
                            let da = _mm256_or_si256(_mm256_subs_epu8(a, bi), _mm256_subs_epu8(bi, a));
                            let db = _mm256_or_si256(_mm256_subs_epu8(b, bo), _mm256_subs_epu8(bo, b));
                            let delta = _mm256_sub_epi8(da, db);
                            let d0 = _mm256_cvtepi8_epi16(_mm256_castsi256_si128(delta));
                            let d1 = _mm256_cvtepi8_epi16(_mm256_extracti128_si256::<1>(delta));
                            $v[k] = _mm256_add_epi16(load(c.add(16 * k)), d0);
                            $v[k + 1] = _mm256_add_epi16(load(c.add(16 * k + 16)), d1);
                            store(c.add(16 * k), $v[k]);
                            store(c.add(16 * k + 16), $v[k + 1]);
                            k += 2;
                        }
                        if k < N {
                            // |l - r| of values < 256 fits i16; a column sum stays below 2**15.
                            let da = _mm256_abs_epi16(_mm256_sub_epi16(load_u8(rin.add(16 * k)), vi));
                            let db = _mm256_abs_epi16(_mm256_sub_epi16(load_u8(rout.add(16 * k)), vo));
                            $v[k] = _mm256_sub_epi16(_mm256_add_epi16(load(c.add(16 * k)), da), db);
                            store(c.add(16 * k), $v[k]);
                        }
                        tex[i] = tex[i] + li.abs_diff(cap) as u32 - lo.abs_diff(cap) as u32;
                    }
                    None => {
                        for k in 0..N {
                            $v[k] = load(c.add(16 * k));
                        }
                    }
                }
            };
        }
        let mut win = [_mm256_setzero_si256(); N];
        let mut twin: u32 = 0;
        let mut c = [_mm256_setzero_si256(); N];
        for i in 0..bs - 1 {
            advance_column!(i, c);
            for k in 0..N {
                win[k] = _mm256_add_epi16(win[k], c[k]);
            }
            twin += tex[i];
        }
        let mut spill = [0u16; 128];
        for j in 0..ctx.width1 {
            let i = j + bs - 1;
            advance_column!(i, c);
            let cout = colp.add(j * nd);
            let mut cur = [_mm256_setzero_si256(); N];
            let mut vmin = _mm256_set1_epi16(-1);
            for k in 0..N {
                cur[k] = _mm256_add_epi16(win[k], c[k]);
                vmin = _mm256_min_epu16(vmin, cur[k]);
                win[k] = _mm256_sub_epi16(cur[k], load(cout.add(16 * k)));
            }
            let t = twin + tex[i];
            twin = t - tex[j];
            if (t as i64) < ctx.texture_threshold {
                out[j] = None;
                continue;
            }
            let m128 = _mm_min_epu16(_mm256_castsi256_si128(vmin), _mm256_extracti128_si256::<1>(vmin));
            let best = (_mm_cvtsi128_si32(_mm_minpos_epu16(m128)) & 0xffff) as u16;
            // Lane masks as bits (bit k = disparity index k): no loop exit at a random chunk,
            // so no branch to mispredict per pixel.
            let vbest = _mm256_set1_epi16(best as i16);
            let mut eq = [_mm256_setzero_si256(); N];
            for k in 0..N {
                eq[k] = _mm256_cmpeq_epi16(cur[k], vbest);
            }
            let kstar = lane_bits(&eq).trailing_zeros() as usize;
            let s = best as i64;
            // The uniqueness outcome is data-dependent and known late, so it is not a branch:
            // the record is always built and then kept or dropped.
            let mut ambiguous = false;
            if ctx.uniqueness_ratio > 0 {
                let thr = (s + s * ctx.uniqueness_ratio / 100).min(u16::MAX as i64) as u16;
                let vthr = _mm256_set1_epi16(thr as i16);
                let mut le = [_mm256_setzero_si256(); N];
                for k in 0..N {
                    le[k] = _mm256_cmpeq_epi16(_mm256_min_epu16(cur[k], vthr), cur[k]);
                }
                // Ambiguous if a cost within the threshold lies outside k*-1 ..= k*+1.
                let exempt = if kstar == 0 { 0b11u128 } else { 0b111u128 << (kstar - 1) };
                ambiguous = lane_bits(&le) & !exempt != 0;
            }
            for (k, ck) in cur.iter().enumerate() {
                store(spill.as_mut_ptr().add(16 * k), *ck);
            }
            let m = decide_tail(&spill[..nd], kstar, s);
            out[j] = if ambiguous { None } else { Some(m) };
        }
        true
    }

    /// Returns false (and does nothing) when `bounds_hold` fails.
    #[target_feature(enable = "avx2,popcnt")]
    #[allow(clippy::too_many_arguments)]
    pub unsafe fn row_pass_u16(
        ctx: &RowCtx,
        col: &mut [u16],
        tex: &mut [u32],
        win: &mut [u16],
        cur: &mut [u16],
        update: Option<(usize, usize)>,
        out: &mut [Option<Match>],
    ) -> bool {
        if win.len() < ctx.nd || cur.len() < ctx.nd || !bounds_hold(ctx, col, tex, update, out) {
            return false;
        }
        let (nd, bs, w) = (ctx.nd, ctx.block, ctx.width);
        let chunks = nd / 16;
        // SAFETY (all pointer reads and writes below): column index i < ncols, so
        // col[i*nd .. (i+1)*nd] is in `col`; rows r < h and the right block
        // rcol[i] .. rcol[i] + nd lies in [0, w); win and cur hold nd lanes (bounds_hold).
        let colp = col.as_mut_ptr();
        let (winp, curp) = (win.as_mut_ptr(), cur.as_mut_ptr());
        let (lp, rp) = (ctx.left.as_ptr(), ctx.right.as_ptr());
        let cap = ctx.cap;
        // Moves column i's sums to the new row and returns nothing; used for the first bs-1.
        let advance_column = |i: usize, tex: &mut [u32]| {
            if let Some((ri, ro)) = update {
                let (lc, rb) = (ctx.lcol[i] as usize, ctx.rcol[i] as usize);
                let (li, lo) = (*lp.add(ri * w + lc), *lp.add(ro * w + lc));
                let (vi, vo) = (_mm256_set1_epi16(li as i16), _mm256_set1_epi16(lo as i16));
                let (rin, rout) = (rp.add(ri * w + rb), rp.add(ro * w + rb));
                let c = colp.add(i * nd);
                for k in 0..chunks {
                    // |l - r| of values < 256 fits i16; a column sum stays below 2**15.
                    let da = _mm256_abs_epi16(_mm256_sub_epi16(load_u8(rin.add(16 * k)), vi));
                    let db = _mm256_abs_epi16(_mm256_sub_epi16(load_u8(rout.add(16 * k)), vo));
                    store(c.add(16 * k), _mm256_sub_epi16(_mm256_add_epi16(load(c.add(16 * k)), da), db));
                }
                tex[i] = tex[i] + li.abs_diff(cap) as u32 - lo.abs_diff(cap) as u32;
            }
        };
        let mut twin: u32 = 0;
        for k in 0..chunks {
            store(winp.add(16 * k), _mm256_setzero_si256());
        }
        for i in 0..bs - 1 {
            advance_column(i, tex);
            for k in 0..chunks {
                store(winp.add(16 * k), _mm256_add_epi16(load(winp.add(16 * k)), load(colp.add(i * nd + 16 * k))));
            }
            twin += tex[i];
        }
        for j in 0..ctx.width1 {
            let i = j + bs - 1;
            advance_column(i, tex);
            let (cin, cout) = (colp.add(i * nd), colp.add(j * nd));
            let mut vmin = _mm256_set1_epi16(-1);
            for k in 0..chunks {
                let c = _mm256_add_epi16(load(winp.add(16 * k)), load(cin.add(16 * k)));
                store(curp.add(16 * k), c);
                vmin = _mm256_min_epu16(vmin, c);
                store(winp.add(16 * k), _mm256_sub_epi16(c, load(cout.add(16 * k))));
            }
            let t = twin + tex[i];
            twin = t - tex[j];
            if (t as i64) < ctx.texture_threshold {
                out[j] = None;
                continue;
            }
            let m128 = _mm_min_epu16(_mm256_castsi256_si128(vmin), _mm256_extracti128_si256::<1>(vmin));
            let best = (_mm_cvtsi128_si32(_mm_minpos_epu16(m128)) & 0xffff) as u16;
            let vbest = _mm256_set1_epi16(best as i16);
            let mut kstar = 0;
            for k in 0..chunks {
                let mask = _mm256_movemask_epi8(_mm256_cmpeq_epi16(load(curp.add(16 * k)), vbest)) as u32;
                if mask != 0 {
                    kstar = 16 * k + (mask.trailing_zeros() / 2) as usize;
                    break;
                }
            }
            let s = best as i64;
            if ctx.uniqueness_ratio > 0 {
                let thr = (s + s * ctx.uniqueness_ratio / 100).min(u16::MAX as i64) as u16;
                let vthr = _mm256_set1_epi16(thr as i16);
                let mut within = 0u32;
                for k in 0..chunks {
                    let c = load(curp.add(16 * k));
                    let le = _mm256_cmpeq_epi16(_mm256_min_epu16(c, vthr), c);
                    within += (_mm256_movemask_epi8(le) as u32).count_ones();
                }
                let near = (kstar.saturating_sub(1)..(kstar + 2).min(nd)).filter(|&k| cur[k] <= thr).count();
                if (within / 2) as usize > near {
                    out[j] = None;
                    continue;
                }
            }
            out[j] = Some(decide_tail(cur, kstar, s));
        }
        true
    }
}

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
        assert_eq!(m, Match { k: 3, cost: 50, p: 52, n: 120 });
        assert_eq!(m.fine(19), 256 * 16 - 124);
        assert_eq!(decide(&RowCtx { texture_threshold: 5, ..ctx }, &c, 50, 4), None);
    }
}
