//! One step of the SGM path recurrence along a direction r (docs/dropins.md §3.5):
//!
//!   L(p,d) = C'(p,d) + min(L(q,d), L(q,d-1)+P1, L(q,d+1)+P1, M(q)+P2) - (M(q)+P2)
//!
//! in cv2's int16 arithmetic: each operation saturates; P1 and M+P2 are cast to int16
//! (wrapping in MODE_SGBM/HH/HH4, saturating in 3WAY). cv2 runs the first
//! `nd - nd % 8` disparities in 8-lane SIMD and the rest in scalar int code that does not
//! saturate; the tail is reproduced exactly where its sums fit in int16.
//!
//! Path rows are stored padded: `l[0]` and `l[nd+1]` are i16::MAX (cv2's L(q,-1) and
//! L(q,nd)), `l[1 + d]` holds disparity d.

use super::saturate::{lanes, min_lanes32, min_lanes8, sat16, wrap16};

pub const MAX_COST: i16 = i16::MAX;

/// Penalties of one matcher as each arithmetic form needs them.
#[derive(Clone, Copy, Debug)]
pub struct Penalties {
    pub p1: i32,
    pub p2: i32,
    /// 3WAY saturates P1 and M+P2 to int16; the other modes wrap them.
    pub saturating_casts: bool,
    /// Disparities handled by cv2's SIMD loop (a multiple of 8).
    pub simd_len: usize,
}

impl Penalties {
    #[inline]
    pub fn simd_p1(&self) -> i16 {
        if self.saturating_casts {
            sat16(self.p1)
        } else {
            wrap16(self.p1)
        }
    }
    #[inline]
    fn delta(&self, m_prev: i16) -> i32 {
        self.p2.wrapping_add(m_prev as i32)
    }
    #[inline]
    pub fn simd_delta(&self, m_prev: i16) -> i16 {
        if self.saturating_casts {
            sat16(self.delta(m_prev))
        } else {
            wrap16(self.delta(m_prev))
        }
    }
}

/// A padded path row full of "no predecessor": zeros, with the MAX end guards.
pub fn reset_row(l: &mut [i16]) {
    l.fill(0);
    let n = l.len();
    if n > 0 {
        l[0] = MAX_COST;
        l[n - 1] = MAX_COST;
    }
}

/// L(p) from L(q) = `prev` and C'(p) = `cost`; writes `out` (padded) and, when `acc` is
/// given, `acc[d] = sat(acc[d] + L(p,d))`. Returns M(p) = min_d L(p,d). Inlined into the
/// row drivers, which are compiled per instruction set (`crate::multiversion!`).
#[inline(always)]
pub fn step(prev: &[i16], m_prev: i16, cost: &[i16], out: &mut [i16], acc: Option<&mut [i16]>, pen: &Penalties) -> i16 {
    match acc {
        Some(acc) => paths::<1, true, false>([prev], [m_prev], cost, [out], acc, pen)[0],
        None => paths::<1, false, false>([prev], [m_prev], cost, [out], &mut [], pen)[0],
    }
}

/// cv2's scalar tail: int arithmetic, result cast to int16 (wrapping).
#[allow(clippy::too_many_arguments)]
#[inline(never)]
fn tail(
    prev: &[i16],
    m_prev: i16,
    cost: &[i16],
    out: &mut [i16],
    mut acc: Option<&mut [i16]>,
    pen: &Penalties,
    dv: usize,
    mut m: i16,
) -> i16 {
    let delta = pen.delta(m_prev);
    for d in dv..cost.len() {
        // C int arithmetic (wrapping, as the hardware does for cv2's huge penalties)
        let best = (prev[d + 1] as i32)
            .min((prev[d] as i32).wrapping_add(pen.p1))
            .min((prev[d + 2] as i32).wrapping_add(pen.p1))
            .min(delta);
        let l = wrap16((cost[d] as i32).wrapping_add(best).wrapping_sub(delta));
        out[d + 1] = l;
        m = m.min(l);
        if let Some(acc) = acc.as_deref_mut() {
            acc[d] = sat16(acc[d] as i32 + l as i32);
        }
    }
    m
}

/// The three paths from the previous row into one pixel of a forward pass, added to
/// `acc` after the path along the row (cv2's order). Returns their minima.
#[inline(always)]
pub fn step3_into(
    prev: [&[i16]; 3],
    m_prev: [i16; 3],
    cost: &[i16],
    out: [&mut [i16]; 3],
    acc: &mut [i16],
    pen: &Penalties,
) -> [i16; 3] {
    paths::<3, true, false>(prev, m_prev, cost, out, acc, pen)
}

/// Two independent paths into one pixel (no sums): their dependency chains overlap.
#[inline(always)]
pub fn step2(prev: [&[i16]; 2], m_prev: [i16; 2], cost: &[i16], out: [&mut [i16]; 2], pen: &Penalties) -> [i16; 2] {
    paths::<2, false, false>(prev, m_prev, cost, out, &mut [], pen)
}

/// One path into a pixel, added to `acc` (`FRESH`: `acc` starts at 0). Returns M(p).
#[inline(always)]
pub fn step_into<const FRESH: bool>(
    prev: &[i16],
    m_prev: i16,
    cost: &[i16],
    out: &mut [i16],
    acc: &mut [i16],
    pen: &Penalties,
) -> i16 {
    paths::<1, true, FRESH>([prev], [m_prev], cost, [out], acc, pen)[0]
}

/// K paths into one pixel; with `ACC`, `acc = sat(...sat(acc + L0)... + L(K-1))` (from 0
/// with `FRESH`). The SIMD part runs in fixed chunks of 32 and then 8 lanes, each lane
/// operation written once per chunk so that it compiles to whole vector instructions
/// (a plain loop over 64 disparities would leave the widest vectors unused).
#[inline(always)]
fn paths<const K: usize, const ACC: bool, const FRESH: bool>(
    prev: [&[i16]; K],
    m_prev: [i16; K],
    cost: &[i16],
    out: [&mut [i16]; K],
    acc: &mut [i16],
    pen: &Penalties,
) -> [i16; K] {
    let nd = cost.len();
    let dv = pen.simd_len.min(nd);
    let (p1, d) = (pen.simd_p1(), m_prev.map(|m| pen.simd_delta(m)));
    let mut out = out;
    let n = out
        .iter()
        .map(|r| r.len())
        .chain(prev.iter().map(|r| r.len()))
        .fold(dv + 2, usize::min)
        .saturating_sub(2);
    let n = if ACC { n.min(acc.len()) } else { n };
    let mut m = [MAX_COST; K];
    {
        let q = prev.map(|p| &p[..n + 2]);
        let c = &cost[..n];
        let mut w: [&mut [i16]; K] = out.each_mut().map(|o| &mut o[1..n + 1]);
        let a: &mut [i16] = if ACC { &mut acc[..n] } else { &mut [] };
        let mut i = 0;
        let mut m32 = [[MAX_COST; 32]; K];
        while i + 32 <= n {
            chunk::<32, K, ACC, FRESH>(i, &q, c, &mut w, a, p1, &d, &mut m32);
            i += 32;
        }
        for k in 0..K {
            m[k] = min_lanes32(m32[k]);
        }
        if i + 8 <= n {
            // (only when nd is not a multiple of 32: no second reduction otherwise)
            let mut m8 = [[MAX_COST; 8]; K];
            while i + 8 <= n {
                chunk::<8, K, ACC, FRESH>(i, &q, c, &mut w, a, p1, &d, &mut m8);
                i += 8;
            }
            for k in 0..K {
                m[k] = m[k].min(min_lanes8(m8[k]));
            }
        }
        // (n is a multiple of 8 unless the rows were short; finish any rest lane by lane)
        while i < n {
            chunk::<1, K, ACC, FRESH>(i, &q, c, &mut w, a, p1, &d, &mut [[MAX_COST; 1]; K]);
            for k in 0..K {
                m[k] = m[k].min(w[k][i]);
            }
            i += 1;
        }
    }
    if dv < nd {
        if ACC && FRESH {
            acc[dv..nd].fill(0);
        }
        // per element the order is still L0, L1, ...
        for (k, o) in out.into_iter().enumerate() {
            let acc = if ACC { Some(&mut *acc) } else { None };
            m[k] = tail(prev[k], m_prev[k], cost, o, acc, pen, dv, m[k]);
        }
    }
    m
}

#[inline(always)]
fn load<const L: usize>(s: &[i16], i: usize) -> [i16; L] {
    s[i..i + L].try_into().expect("chunk in bounds")
}

/// Lanes `i..i + L` of the K paths.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn chunk<const L: usize, const K: usize, const ACC: bool, const FRESH: bool>(
    i: usize,
    q: &[&[i16]; K],
    c: &[i16],
    w: &mut [&mut [i16]; K],
    a: &mut [i16],
    p1: i16,
    d: &[i16; K],
    m: &mut [[i16; L]; K],
) {
    let cv = load::<L>(c, i);
    let mut s = if ACC && !FRESH { load::<L>(a, i) } else { [0; L] };
    for k in 0..K {
        let (lo, mid, hi) = (load::<L>(q[k], i), load::<L>(q[k], i + 1), load::<L>(q[k], i + 2));
        let dk = d[k];
        // min(lo + P1, hi + P1) as min(lo, hi) + P1: a saturating add of a constant is
        // monotone, so the two agree exactly, with one add fewer
        let l: [i16; L] = lanes(|j| {
            mid[j]
                .min(lo[j].min(hi[j]).saturating_add(p1))
                .min(dk)
                .saturating_sub(dk)
                .saturating_add(cv[j])
        });
        w[k][i..i + L].copy_from_slice(&l);
        m[k] = lanes(|j| m[k][j].min(l[j]));
        if ACC {
            s = if FRESH && k == 0 {
                l
            } else {
                lanes(|j| s[j].saturating_add(l[j]))
            };
        }
    }
    if ACC {
        a[i..i + L].copy_from_slice(&s);
    }
}
