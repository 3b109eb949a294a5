//! The one rayon driver of the crate: split a row-major output image into stripes of whole
//! rows and let each stripe be filled by a closure. Stripe boundaries depend only on the
//! image size, never on the thread count, so every kernel gives the same numbers on 1 or N
//! threads (and honours RAYON_NUM_THREADS through the pool, `pool`). Each stripe starts
//! with a check of the call's cancel token (`cancel`), so every striped kernel stops
//! promptly on Ctrl-C.

use crate::cancel;
use rayon::prelude::*;

/// Rows per stripe: large enough that a stripe's set-up cost (e.g. priming a window of
/// `block_size` rows) is small next to its work, small enough that 2-8 cores stay busy on
/// a 240-row image.
pub const STRIPE_ROWS: usize = 16;

/// Outputs up to this many elements are filled on the calling thread (same stripes, same
/// values: only who computes them changes).
pub const SEQUENTIAL_ELEMENTS: usize = 16 * 1024;

/// Rows per stripe for a kernel that must prime a window of `window_rows` rows per stripe.
/// About two stripes per thread keeps both cores busy while the priming stays a small part
/// of each stripe. The split only changes which thread does a row, never a row's value:
/// kernels that use it compute each row exactly, whatever its stripe.
pub fn stripe_rows(height: usize, window_rows: usize) -> usize {
    let stripes = 2 * rayon::current_num_threads().max(1);
    height.div_ceil(stripes).max(STRIPE_ROWS).max(2 * window_rows)
}

/// Calls `fill(first_row, stripe)` for consecutive stripes of `rows_per_stripe` rows of a
/// row-major image `out` that is `width` elements wide, in parallel. `stripe` holds whole rows.
pub fn for_each_stripe<T, F>(out: &mut [T], width: usize, rows_per_stripe: usize, fill: F)
where
    T: Send,
    F: Fn(usize, &mut [T]) + Sync,
{
    if width == 0 || out.is_empty() {
        return;
    }
    let rows_per_stripe = rows_per_stripe.max(1);
    if out.len() <= SEQUENTIAL_ELEMENTS {
        // Handing a job to the pool costs microseconds: small images stay on this thread.
        out.chunks_mut(rows_per_stripe * width)
            .enumerate()
            .for_each(|(i, stripe)| fill(i * rows_per_stripe, stripe));
        return;
    }
    let stop = cancel::token();
    out.par_chunks_mut(rows_per_stripe * width)
        .enumerate()
        .for_each(|(i, stripe)| {
            stop.check();
            fill(i * rows_per_stripe, stripe)
        });
}

/// Like [`for_each_stripe`], but stripe `i` also gets `states[i]`: per-stripe scratch that a
/// caller keeps between calls (so buffers are reused, never shared between threads).
/// `states` is resized to the number of stripes with `S::default()`.
pub fn for_each_stripe_with<T, S, F>(out: &mut [T], width: usize, rows_per_stripe: usize, states: &mut Vec<S>, fill: F)
where
    T: Send,
    S: Send + Default,
    F: Fn(usize, &mut [T], &mut S) + Sync,
{
    if width == 0 || out.is_empty() {
        return;
    }
    let rows_per_stripe = rows_per_stripe.max(1);
    let chunk = rows_per_stripe * width;
    states.resize_with(out.len().div_ceil(chunk), S::default);
    let stop = cancel::token();
    out.par_chunks_mut(chunk)
        .zip(states.par_iter_mut())
        .enumerate()
        .for_each(|(i, (stripe, state))| {
            stop.check();
            fill(i * rows_per_stripe, stripe, state)
        });
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_row_is_visited_once_with_its_index() {
        let (h, w) = (37, 5);
        let mut out = vec![0usize; h * w];
        for_each_stripe(&mut out, w, 8, |y0, stripe| {
            for (i, row) in stripe.chunks_mut(w).enumerate() {
                row.iter_mut().for_each(|v| *v += y0 + i + 1);
            }
        });
        for y in 0..h {
            assert!(out[y * w..(y + 1) * w].iter().all(|&v| v == y + 1));
        }
    }

    #[test]
    fn stripes_with_state_get_their_own_state() {
        let (h, w) = (37, 3);
        let mut out = vec![0usize; h * w];
        let mut states: Vec<Vec<usize>> = Vec::new();
        for_each_stripe_with(&mut out, w, 8, &mut states, |y0, stripe, st| {
            st.push(y0);
            stripe.iter_mut().for_each(|v| *v = y0);
        });
        assert_eq!(states.len(), 5);
        for (i, st) in states.iter().enumerate() {
            assert_eq!(st, &vec![i * 8]);
        }
    }
}
