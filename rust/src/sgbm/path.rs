//! One step of the SGM path recurrence along a direction r (spec 3.5):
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

use super::saturate::{sat16, wrap16};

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
    fn simd_p1(&self) -> i16 {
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
    fn simd_delta(&self, m_prev: i16) -> i16 {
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
    let nd = cost.len();
    let dv = pen.simd_len.min(nd);
    let (p1, delta) = (pen.simd_p1(), pen.simd_delta(m_prev));
    match acc {
        Some(acc) => {
            let m = step_acc(&prev[..dv + 2], &cost[..dv], &mut out[1..dv + 1], &mut acc[..dv], p1, delta);
            if dv < nd { tail(prev, m_prev, cost, out, Some(acc), pen, dv, m) } else { m }
        }
        None => {
            let m = step_plain(&prev[..dv + 2], &cost[..dv], &mut out[1..dv + 1], p1, delta);
            if dv < nd { tail(prev, m_prev, cost, out, None, pen, dv, m) } else { m }
        }
    }
}

/// cv2's scalar tail: int arithmetic, result cast to int16 (wrapping).
#[allow(clippy::too_many_arguments)]
#[inline(never)]
fn tail(prev: &[i16], m_prev: i16, cost: &[i16], out: &mut [i16], mut acc: Option<&mut [i16]>, pen: &Penalties, dv: usize, mut m: i16) -> i16 {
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

#[inline(always)]
fn step_plain(prev: &[i16], cost: &[i16], out: &mut [i16], p1: i16, delta: i16) -> i16 {
    let n = cost.len().min(out.len()).min(prev.len().saturating_sub(2));
    let (lo, mid, hi) = (&prev[..n], &prev[1..n + 1], &prev[2..n + 2]);
    let (cost, out) = (&cost[..n], &mut out[..n]);
    let mut m = MAX_COST;
    for i in 0..n {
        let best = mid[i].min(lo[i].saturating_add(p1)).min(hi[i].saturating_add(p1)).min(delta);
        let l = best.saturating_sub(delta).saturating_add(cost[i]);
        out[i] = l;
        m = m.min(l);
    }
    m
}

#[inline(always)]
fn step_acc(prev: &[i16], cost: &[i16], out: &mut [i16], acc: &mut [i16], p1: i16, delta: i16) -> i16 {
    let n = cost.len().min(out.len()).min(acc.len()).min(prev.len().saturating_sub(2));
    let (lo, mid, hi) = (&prev[..n], &prev[1..n + 1], &prev[2..n + 2]);
    let (cost, out, acc) = (&cost[..n], &mut out[..n], &mut acc[..n]);
    let mut m = MAX_COST;
    for i in 0..n {
        let best = mid[i].min(lo[i].saturating_add(p1)).min(hi[i].saturating_add(p1)).min(delta);
        let l = best.saturating_sub(delta).saturating_add(cost[i]);
        out[i] = l;
        m = m.min(l);
        acc[i] = acc[i].saturating_add(l);
    }
    m
}

/// Three paths into the same pixel at once (MODE_SGBM/HH's directions from the previous
/// row): `acc = sat(sat(sat(acc + L1) + L2) + L3)`, the per-element order of cv2, with one
/// pass over `acc`. Returns (M1, M2, M3).
#[inline(always)]
pub fn step3(prev: [&[i16]; 3], m_prev: [i16; 3], cost: &[i16], out: [&mut [i16]; 3], acc: &mut [i16], pen: &Penalties) -> [i16; 3] {
    let nd = cost.len();
    let dv = pen.simd_len.min(nd);
    let [o1, o2, o3] = out;
    let (p1, d) = (pen.simd_p1(), m_prev.map(|m| pen.simd_delta(m)));
    let mut m = [MAX_COST; 3];
    {
        let n = dv.min(acc.len()).min(o1.len().saturating_sub(2)).min(o2.len().saturating_sub(2)).min(o3.len().saturating_sub(2));
        let n = n.min(prev[0].len().saturating_sub(2)).min(prev[1].len().saturating_sub(2)).min(prev[2].len().saturating_sub(2));
        let (a, c) = (&mut acc[..n], &cost[..n]);
        let (q1, q2, q3) = (&prev[0][..n + 2], &prev[1][..n + 2], &prev[2][..n + 2]);
        let (w1, w2, w3) = (&mut o1[1..n + 1], &mut o2[1..n + 1], &mut o3[1..n + 1]);
        for i in 0..n {
            let l1 = q1[i + 1].min(q1[i].saturating_add(p1)).min(q1[i + 2].saturating_add(p1)).min(d[0]).saturating_sub(d[0]).saturating_add(c[i]);
            let l2 = q2[i + 1].min(q2[i].saturating_add(p1)).min(q2[i + 2].saturating_add(p1)).min(d[1]).saturating_sub(d[1]).saturating_add(c[i]);
            let l3 = q3[i + 1].min(q3[i].saturating_add(p1)).min(q3[i + 2].saturating_add(p1)).min(d[2]).saturating_sub(d[2]).saturating_add(c[i]);
            w1[i] = l1;
            w2[i] = l2;
            w3[i] = l3;
            m[0] = m[0].min(l1);
            m[1] = m[1].min(l2);
            m[2] = m[2].min(l3);
            a[i] = a[i].saturating_add(l1).saturating_add(l2).saturating_add(l3);
        }
    }
    if dv < nd {
        // per element the order is still L1, L2, L3
        m[0] = tail(prev[0], m_prev[0], cost, o1, Some(&mut *acc), pen, dv, m[0]);
        m[1] = tail(prev[1], m_prev[1], cost, o2, Some(&mut *acc), pen, dv, m[1]);
        m[2] = tail(prev[2], m_prev[2], cost, o3, Some(&mut *acc), pen, dv, m[2]);
    }
    m
}
