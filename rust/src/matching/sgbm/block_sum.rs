//! The aggregated cost C'(y, x, d) = wrap16(P2) + the (2*SW2+1) x (2*SH2+1) box sum of the
//! pixel costs, with the box clamped to the computed columns and to the rows
//! `[start, H)`, evaluated in int16 with saturation in exactly cv2's order of adds and
//! subtracts per mode (the order matters once the sums saturate, docs/dropins.md §3.4 and 3.8).
//! Rows are produced in order, each C' row from the one before.

use super::cost::PixelCost;
use super::memory::row_stride;
use super::pixel_cost::Geometry;
use super::saturate::{lanes, sat_add, sat_mul, sat_sub};

/// Which of cv2's three implementations of the box sum to mirror.
#[derive(Clone, Debug)]
pub enum BoxRules {
    /// MODE_SGBM and MODE_HH.
    Full,
    /// MODE_SGBM_3WAY (one stripe starting at `start`).
    ThreeWay,
    /// MODE_HH4, whose columns are split into ranges that each start their sums afresh.
    Hh4 { ranges: Vec<(usize, usize)> },
}

#[derive(Clone, Copy, PartialEq)]
enum Order {
    AddThenSub,
    SubThenAdd,
}

/// How C' rows are formed from the images: one row of horizontal sums H(k) (the pixel
/// costs of row k summed over the window's columns) and one row of C' from the previous
/// C' row and two H rows. Each call is self-contained, so rows can be produced by
/// different threads as long as each C' row follows the previous one.
pub struct BoxSum<'c, C: PixelCost> {
    cost: &'c C,
    geom: Geometry,
    sw2: usize,
    sh2: usize,
    p2: i16,
    rules: BoxRules,
    start: usize,
}

/// Per-thread buffers of [`BoxSum::hsum_row`] (`S`: the pixel cost's).
#[derive(Default)]
pub struct HsumScratch<S> {
    planes: S,
    /// The latest original pixel costs of a row being summed (see `slide_row_in_place`).
    ring: Vec<i16>,
    /// The columns where the sums start afresh.
    starts: Vec<usize>,
}

impl<'c, C: PixelCost> BoxSum<'c, C> {
    pub fn new(cost: &'c C, (sw2, sh2): (usize, usize), p2: i16, rules: BoxRules, start: usize) -> Self {
        BoxSum {
            cost,
            geom: *cost.geometry(),
            sw2,
            sh2,
            p2,
            rules,
            start,
        }
    }

    pub fn row_len(&self) -> usize {
        self.geom.width1 * self.geom.nd
    }

    /// H(k) into `out`. cv2 computes row k's sums while producing output row `k - SH2` (or
    /// the first row): that row decides the operation order.
    pub fn hsum_row(&self, k: usize, scratch: &mut HsumScratch<C::Scratch>, out: &mut [i16]) {
        let (nd, w1, sw2) = (self.geom.nd, self.geom.width1, self.sw2);
        let order = match self.rules {
            BoxRules::ThreeWay => Order::AddThenSub,
            _ if k > self.start + self.sh2 => Order::SubThenAdd,
            _ => Order::AddThenSub,
        };
        // The pixel costs go into `out` and are summed there (no row of scratch per thread).
        self.cost.cost_row(k, &mut scratch.planes, out);
        let HsumScratch { ring, starts, .. } = scratch;
        starts.clear();
        let hh4 = match &self.rules {
            BoxRules::Hh4 { ranges } => {
                starts.extend(ranges.iter().filter(|(a, b)| a < b).map(|&(a, _)| a));
                true
            }
            _ => {
                starts.push(0);
                false
            }
        };
        if order == Order::AddThenSub {
            slide_row_in_place_add_sub(out, nd, w1, sw2, ring, starts, hh4);
        } else {
            slide_row_in_place_sub_add(out, nd, w1, sw2, ring, starts, hh4);
        }
    }

    /// The H rows C'(y) needs that no earlier C' row needed: all of `start..=start+SH2`
    /// for the first row, then row `y + SH2` while it lies in the image.
    pub fn new_hsum_rows(&self, y: usize) -> std::ops::Range<usize> {
        let h = self.geom.height;
        if y == self.start {
            self.start..(self.start + self.sh2 + 1).min(h)
        } else if y + self.sh2 < h {
            y + self.sh2..y + self.sh2 + 1
        } else {
            0..0
        }
    }

    /// The oldest H row C'(y) reads.
    pub fn oldest_hsum_row(&self, y: usize) -> usize {
        if y == self.start {
            self.start
        } else {
            (y as i64 - self.sh2 as i64 - 1).max(self.start as i64) as usize
        }
    }

    /// C'(y) into `out` from C'(y-1) = `prev`, or in place from C'(y-1) in `out` when
    /// `prev` is None (unused for the first row), and the H rows given by `hsum(k)`.
    pub fn cost_row<'h>(&self, y: usize, prev: Option<&[i16]>, hsum: impl Fn(usize) -> &'h [i16], out: &mut [i16]) {
        let (h, sh2, start, nd) = (self.geom.height, self.sh2, self.start, self.geom.nd);
        let c = out;
        if y == start {
            c.fill(self.p2);
            for k in start..=start + sh2 {
                if k < h {
                    let scale = if k == start { sh2 as i32 + 1 } else { 1 };
                    c.iter_mut()
                        .zip(hsum(k))
                        .for_each(|(a, &b)| *a = sat_add(*a, sat_mul(b, scale)));
                } else {
                    c.iter_mut().zip(hsum(h - 1)).for_each(|(a, &b)| *a = sat_add(*a, b));
                }
            }
            return;
        }
        let k = y + sh2;
        let sub = hsum(self.oldest_hsum_row(y));
        let add = hsum(k.min(h - 1));
        // c[r] = prev[r] + add[r] - sub[r] in `order`
        let part = |c: &mut [i16], r: std::ops::Range<usize>, order: Order| match prev {
            Some(prev) => slide(&mut c[r.clone()], &prev[r.clone()], &add[r.clone()], &sub[r], order),
            None => slide_in_place(&mut c[r.clone()], &add[r.clone()], &sub[r], order),
        };
        let n = c.len();
        match (&self.rules, k < h) {
            (BoxRules::Full, true) => {
                part(c, 0..nd, Order::AddThenSub);
                part(c, nd..n, Order::SubThenAdd);
            }
            (BoxRules::Full, false) => part(c, 0..n, Order::SubThenAdd),
            (BoxRules::ThreeWay, _) => part(c, 0..n, Order::AddThenSub),
            (BoxRules::Hh4 { ranges }, true) => {
                for &(x1, x2) in ranges {
                    if x1 >= x2 {
                        continue;
                    }
                    let (a, b, e) = (x1 * nd, (x1 + 1) * nd, x2 * nd);
                    part(c, a..b, Order::AddThenSub);
                    part(c, b..e, Order::SubThenAdd);
                }
            }
            // cv2's HH4 never accumulates the bottom rows (docs/dropins.md §3.4).
            (BoxRules::Hh4 { .. }, false) => c.fill(self.p2),
        }
    }
}

/// Produces the C' rows of one image (or one 3WAY stripe) one by one, in order, keeping a
/// ring of the H rows still needed and the last C' row (updated in place) in a caller's
/// buffer of [`CostRows::buffer_len`] values.
pub struct CostRows<'c, 'b, C: PixelCost> {
    sums: BoxSum<'c, C>,
    ring: &'b mut [i16],
    ring_rows: usize,
    computed: usize,
    next_row: usize,
    c: &'b mut [i16],
    scratch: HsumScratch<C::Scratch>,
}

impl<'c, 'b, C: PixelCost> CostRows<'c, 'b, C> {
    fn ring_rows(sums: &BoxSum<'_, C>) -> usize {
        2 * sums.sh2 + 3
    }

    /// Values of the buffer [`CostRows::new`] needs (rows [`row_stride`] apart).
    pub fn buffer_len(sums: &BoxSum<'_, C>) -> usize {
        (Self::ring_rows(sums) + 1) * row_stride(sums.row_len())
    }

    /// `buf` holds at least `buffer_len` values (any).
    pub fn new(sums: BoxSum<'c, C>, buf: &'b mut [i16]) -> Self {
        let row_len = sums.row_len();
        let ring_rows = Self::ring_rows(&sums);
        let start = sums.start;
        let (ring, rest) = buf.split_at_mut(ring_rows * row_stride(row_len));
        let c = &mut rest[..row_len];
        CostRows {
            sums,
            ring,
            ring_rows,
            computed: start,
            next_row: start,
            c,
            scratch: HsumScratch::default(),
        }
    }

    fn hsum(ring: &[i16], ring_rows: usize, n: usize, k: usize) -> &[i16] {
        let s = (k % ring_rows) * row_stride(n);
        &ring[s..s + n]
    }

    /// The H rows up to (not including) `end`.
    fn compute_hsums(&mut self, end: usize) {
        let (n, ring_rows) = (self.sums.row_len(), self.ring_rows);
        for k in self.computed..end {
            let s = (k % ring_rows) * row_stride(n);
            self.sums.hsum_row(k, &mut self.scratch, &mut self.ring[s..s + n]);
        }
        self.computed = self.computed.max(end);
    }

    /// C' of the next row.
    pub fn next_row(&mut self) -> &[i16] {
        let y = self.next_row;
        let (h, sh2, n) = (self.sums.geom.height, self.sums.sh2, self.sums.row_len());
        self.compute_hsums((y + sh2 + 1).min(h));
        let (ring, ring_rows) = (&*self.ring, self.ring_rows);
        self.sums
            .cost_row(y, None, |k| Self::hsum(ring, ring_rows, n, k), self.c);
        self.next_row += 1;
        self.c
    }
}

crate::multiversion!(fn slide_row_in_place_add_sub(row: &mut [i16], nd: usize, w1: usize, sw2: usize, ring: &mut Vec<i16>, starts: &[usize], hh4: bool) => slide_row_in_place_add_sub_body);
crate::multiversion!(fn slide_row_in_place_sub_add(row: &mut [i16], nd: usize, w1: usize, sw2: usize, ring: &mut Vec<i16>, starts: &[usize], hh4: bool) => slide_row_in_place_sub_add_body);

#[inline(always)]
fn slide_row_in_place_add_sub_body(
    row: &mut [i16],
    nd: usize,
    w1: usize,
    sw2: usize,
    ring: &mut Vec<i16>,
    starts: &[usize],
    hh4: bool,
) {
    slide_row_in_place(row, nd, w1, sw2, ring, starts, hh4, slide_add_sub_body)
}

#[inline(always)]
fn slide_row_in_place_sub_add_body(
    row: &mut [i16],
    nd: usize,
    w1: usize,
    sw2: usize,
    ring: &mut Vec<i16>,
    starts: &[usize],
    hh4: bool,
) {
    slide_row_in_place(row, nd, w1, sw2, ring, starts, hh4, slide_sub_add_body)
}

/// A row of pixel costs P (`w1` columns of `nd`) replaced by its horizontal box sums, in
/// place. At each column of `starts` (sorted, the first 0) the sum starts afresh: MODE_HH4
/// (`hh4`) adds P(clamp(x + j)) for j = -SW2..=SW2 one by one from 0, the other modes take
/// P(0) (SW2+1) + P(1) + ... + P(SW2); between starts H(x) = H(x-1) plus
/// P(min(x+SW2, W1-1)) minus P(max(x-SW2-1, 0)), in the slide's order. H(x) overwrites P(x), which later columns
/// still read: the SW2+2 latest originals of the chunk are kept in `ring`. Chunks of
/// disparities (32, then 8, then 1) outside and columns inside, so that a chunk's
/// running sum stays in a register.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn slide_row_in_place(
    row: &mut [i16],
    nd: usize,
    w1: usize,
    sw2: usize,
    ring: &mut Vec<i16>,
    starts: &[usize],
    hh4: bool,
    slide: impl Fn(&mut [i16], &[i16], &[i16], &[i16]) + Copy,
) {
    if w1 == 0 {
        return;
    }
    ring.resize((sw2 + 2) * 32, 0);
    let mut d = 0;
    d = in_place_chunks::<32>(d, row, nd, w1, sw2, ring, starts, hh4, slide);
    d = in_place_chunks::<8>(d, row, nd, w1, sw2, ring, starts, hh4, slide);
    in_place_chunks::<1>(d, row, nd, w1, sw2, ring, starts, hh4, slide);
}

/// Chunks of `L` disparities from `d` while whole ones fit; returns where they stop.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn in_place_chunks<const L: usize>(
    mut d: usize,
    row: &mut [i16],
    nd: usize,
    w1: usize,
    sw2: usize,
    ring: &mut [i16],
    starts: &[usize],
    hh4: bool,
    slide: impl Fn(&mut [i16], &[i16], &[i16], &[i16]),
) -> usize {
    let r = sw2 + 2;
    while d + L <= nd {
        let at = |x: usize| x * nd + d;
        // P(j) while column x is being summed: columns before x from the ring, the others
        // (x included) still in the row
        let orig = |row: &[i16], ring: &[i16], x: usize, j: usize| -> [i16; L] {
            let s = if j < x {
                &ring[(j % r) * L..(j % r + 1) * L]
            } else {
                &row[at(j)..at(j) + L]
            };
            s.try_into().expect("chunk")
        };
        let mut acc = [0i16; L];
        let mut next_start = 0;
        for x in 0..w1 {
            if next_start < starts.len() && starts[next_start] == x {
                next_start += 1;
                if hh4 {
                    acc = [0; L];
                    for j in x as i64 - sw2 as i64..=(x + sw2) as i64 {
                        let p = orig(row, ring, x, j.clamp(0, w1 as i64 - 1) as usize);
                        acc = lanes(|l| sat_add(acc[l], p[l]));
                    }
                } else {
                    // (x = 0; SW2 < width1 is checked by the caller)
                    let p0 = orig(row, ring, x, 0);
                    acc = lanes(|l| sat_mul(p0[l], sw2 as i32 + 1));
                    for j in 1..=sw2 {
                        let p = orig(row, ring, x, j);
                        acc = lanes(|l| sat_add(acc[l], p[l]));
                    }
                }
            } else {
                let add = orig(row, ring, x, (x + sw2).min(w1 - 1));
                let sub = orig(row, ring, x, x.saturating_sub(sw2 + 1));
                let prev = acc;
                slide(&mut acc, &prev, &add, &sub);
            }
            // column x's original, kept before H(x) replaces it
            let slot = (x % r) * L;
            ring[slot..slot + L].copy_from_slice(&row[at(x)..at(x) + L]);
            row[at(x)..at(x) + L].copy_from_slice(&acc);
        }
        d += L;
    }
    d
}

/// `out = prev + add - sub` with int16 saturation after each operation, in `order`.
fn slide(out: &mut [i16], prev: &[i16], add: &[i16], sub: &[i16], order: Order) {
    if order == Order::AddThenSub {
        slide_add_sub(out, prev, add, sub)
    } else {
        slide_sub_add(out, prev, add, sub)
    }
}

/// `out = out + add - sub`, as `slide`.
fn slide_in_place(out: &mut [i16], add: &[i16], sub: &[i16], order: Order) {
    if order == Order::AddThenSub {
        slide_add_sub_in_place(out, add, sub)
    } else {
        slide_sub_add_in_place(out, add, sub)
    }
}

crate::multiversion!(fn slide_add_sub_in_place(out: &mut [i16], add: &[i16], sub: &[i16]) => slide_add_sub_in_place_body);
crate::multiversion!(fn slide_sub_add_in_place(out: &mut [i16], add: &[i16], sub: &[i16]) => slide_sub_add_in_place_body);

#[inline(always)]
fn slide_add_sub_in_place_body(out: &mut [i16], add: &[i16], sub: &[i16]) {
    let n = out.len().min(add.len()).min(sub.len());
    let (out, add, sub) = (&mut out[..n], &add[..n], &sub[..n]);
    for i in 0..n {
        out[i] = sat_sub(sat_add(out[i], add[i]), sub[i]);
    }
}

#[inline(always)]
fn slide_sub_add_in_place_body(out: &mut [i16], add: &[i16], sub: &[i16]) {
    let n = out.len().min(add.len()).min(sub.len());
    let (out, add, sub) = (&mut out[..n], &add[..n], &sub[..n]);
    for i in 0..n {
        out[i] = sat_add(sat_sub(out[i], sub[i]), add[i]);
    }
}

crate::multiversion!(fn slide_add_sub(out: &mut [i16], prev: &[i16], add: &[i16], sub: &[i16]) => slide_add_sub_body);
crate::multiversion!(fn slide_sub_add(out: &mut [i16], prev: &[i16], add: &[i16], sub: &[i16]) => slide_sub_add_body);

#[inline(always)]
fn slide_add_sub_body(out: &mut [i16], prev: &[i16], add: &[i16], sub: &[i16]) {
    let n = out.len().min(prev.len()).min(add.len()).min(sub.len());
    let (out, prev, add, sub) = (&mut out[..n], &prev[..n], &add[..n], &sub[..n]);
    for i in 0..n {
        out[i] = sat_sub(sat_add(prev[i], add[i]), sub[i]);
    }
}

#[inline(always)]
fn slide_sub_add_body(out: &mut [i16], prev: &[i16], add: &[i16], sub: &[i16]) {
    let n = out.len().min(prev.len()).min(add.len()).min(sub.len());
    let (out, prev, add, sub) = (&mut out[..n], &prev[..n], &add[..n], &sub[..n]);
    for i in 0..n {
        out[i] = sat_add(sat_sub(prev[i], sub[i]), add[i]);
    }
}
