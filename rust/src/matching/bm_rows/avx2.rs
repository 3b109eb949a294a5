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
        && update.is_none_or(|(a, b)| a < h && b < h)
        && ctx.lcol[..ncols].iter().all(|&c| (c as usize) < w)
        && ctx.rcol[..ncols].iter().all(|&c| c as usize + nd <= w)
}

#[target_feature(enable = "avx2")]
#[inline]
unsafe fn load(p: *const u16) -> __m256i {
    // SAFETY: the caller passes a pointer to 16 readable u16s; the CPU has AVX2 (target feature).
    unsafe { _mm256_loadu_si256(p as *const __m256i) }
}

#[target_feature(enable = "avx2")]
#[inline]
unsafe fn store(p: *mut u16, v: __m256i) {
    // SAFETY: the caller passes a pointer to 16 writable u16s; the CPU has AVX2 (target feature).
    unsafe { _mm256_storeu_si256(p as *mut __m256i, v) }
}

/// 16 bytes widened to u16.
#[target_feature(enable = "avx2")]
#[inline]
unsafe fn load_u8(p: *const u8) -> __m256i {
    // SAFETY: the caller passes a pointer to 16 readable bytes; the CPU has AVX2 (target feature).
    unsafe { _mm256_cvtepu8_epi16(_mm_loadu_si128(p as *const __m128i)) }
}

/// Bit 16 k + l of the result is lane l of `masks[k]` (each lane all ones or all zeros);
/// N <= 8, so 128 bits hold them all.
#[target_feature(enable = "avx2")]
#[inline]
unsafe fn lane_bits<const N: usize>(masks: &[__m256i; N]) -> u128 {
    {
        let mut words = [0u32; 4];
        let mut k = 0;
        while k < N {
            let b = if k + 1 < N {
                masks[k + 1]
            } else {
                _mm256_setzero_si256()
            };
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
            (words[0] as u64 | (words[1] as u64) << 32) as u128
                | ((words[2] as u64 | (words[3] as u64) << 32) as u128) << 64
        }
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
    // SAFETY: bounds_hold (checked above) bounds every pointer below as in row_pass_u16; the CPU has AVX2 and POPCNT (target features, the caller checked them).
    unsafe {
        if ctx.nd != 16 * N || !bounds_hold(ctx, col, tex, update, out) {
            return false;
        }
        let (nd, bs, w) = (ctx.nd, ctx.block, ctx.width);
        // (pointers bounded as in row_pass_u16: bounds_hold)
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
        // Software pipelining: the decision of pixel j - 2 (a long chain of dependent steps)
        // runs after the sums of pixel j in program order, so they overlap in the CPU. Costs of
        // the last four pixels stay in `spill` (a pixel's slot is reused 4 pixels later).
        let mut spill = [[0u16; 128]; 4];
        // Pixels waiting for their decision, oldest first: (j, per-lane minimum, texture sum).
        let mut pending: [Option<(usize, __m256i, u32)>; 2] = [None, None];
        macro_rules! decide {
            ($p:expr) => {
                if let Some((jp, vmin, t)) = $p {
                    out[jp] = if ctx.decide_cols.contains(&jp) {
                        decide_fixed::<N>(ctx, &spill[jp & 3], vmin, t)
                    } else {
                        None
                    };
                }
            };
        }
        for j in 0..ctx.width1 {
            let i = j + bs - 1;
            advance_column!(i, c);
            let cout = colp.add(j * nd);
            let mut vmin = _mm256_set1_epi16(-1);
            let sp = spill[j & 3].as_mut_ptr();
            for k in 0..N {
                let cur = _mm256_add_epi16(win[k], c[k]);
                vmin = _mm256_min_epu16(vmin, cur);
                store(sp.add(16 * k), cur);
                win[k] = _mm256_sub_epi16(cur, load(cout.add(16 * k)));
            }
            let t = twin + tex[i];
            twin = t - tex[j];
            decide!(pending[0]);
            pending = [pending[1], Some((j, vmin, t))];
        }
        decide!(pending[0]);
        decide!(pending[1]);
        true
    }
}

/// The decision of docs/dropins.md §2.8 for one pixel whose nd = 16 N costs are in `costs` (k = 0 is
/// disparity D), with per-lane minimum `vmin` and texture sum `t`.
#[target_feature(enable = "avx2,popcnt")]
#[inline]
unsafe fn decide_fixed<const N: usize>(ctx: &RowCtx, costs: &[u16; 128], vmin: __m256i, t: u32) -> Option<Match> {
    // SAFETY: the loads read 16 (k + 1) <= 16 N <= 128 lanes of `costs`; the CPU has AVX2 (target features).
    unsafe {
        if (t as i64) < ctx.texture_threshold {
            return None;
        }
        let mut cur = [_mm256_setzero_si256(); N];
        for (k, ck) in cur.iter_mut().enumerate() {
            // (16 (k + 1) <= 16 N <= 128 lanes of `costs`)
            *ck = load(costs.as_ptr().add(16 * k));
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
        // (Up to 64 lanes, the common nd <= 64, in 64-bit words: cheaper than 128-bit ones.)
        let kstar = if N <= 4 {
            (lane_bits(&eq) as u64).trailing_zeros()
        } else {
            lane_bits(&eq).trailing_zeros()
        } as usize;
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
            ambiguous = if N <= 4 {
                let exempt = if kstar == 0 { 0b11u64 } else { 0b111u64 << (kstar - 1) };
                (lane_bits(&le) as u64) & !exempt != 0
            } else {
                let exempt = if kstar == 0 { 0b11u128 } else { 0b111u128 << (kstar - 1) };
                lane_bits(&le) & !exempt != 0
            };
        }
        let m = decide_tail(&costs[..16 * N], kstar, s);
        if ambiguous {
            None
        } else {
            Some(m)
        }
    }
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
    // SAFETY: bounds_hold (checked above) bounds every pointer below (see the comment on them); the CPU has AVX2 and POPCNT (target features, the caller checked them).
    unsafe {
        if win.len() < ctx.nd || cur.len() < ctx.nd || !bounds_hold(ctx, col, tex, update, out) {
            return false;
        }
        let (nd, bs, w) = (ctx.nd, ctx.block, ctx.width);
        let chunks = nd / 16;
        // Pointer bounds (all reads and writes below): column index i < ncols, so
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
                    store(
                        c.add(16 * k),
                        _mm256_sub_epi16(_mm256_add_epi16(load(c.add(16 * k)), da), db),
                    );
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
                store(
                    winp.add(16 * k),
                    _mm256_add_epi16(load(winp.add(16 * k)), load(colp.add(i * nd + 16 * k))),
                );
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
                let near = (kstar.saturating_sub(1)..(kstar + 2).min(nd))
                    .filter(|&k| cur[k] <= thr)
                    .count();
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
