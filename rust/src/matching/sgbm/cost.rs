//! The seam between a per-pixel matching cost and SGBM's aggregation: the box sums
//! (`block_sum`) and the path passes consume rows of pixel costs through [`PixelCost`] and
//! know nothing else about the images. cv2's Birchfield-Tomasi cost
//! (`pixel_cost::BirchfieldTomasi`) is the implementation today; a census (Hamming) cost
//! plugs in by implementing the trait. The drivers are generic over it, so each cost is
//! compiled into its own copy of the hot loops (no dynamic dispatch per row).

use super::pixel_cost::Geometry;

/// A matching cost computed one image row at a time.
pub trait PixelCost: Sync {
    /// Per-thread buffers, reused between the rows one thread computes.
    type Scratch: Default + Send;

    /// The image and search geometry the rows are computed for.
    fn geometry(&self) -> &Geometry;

    /// Row `y`'s costs: `out[x * nd + d]` (length `width1 * nd`) is the cost of left column
    /// `min_x1 + x` against right column `min_x1 + x - (min_d + d)`. Values are >= 0 and
    /// small enough that the box sums of cv2's int16 arithmetic mean what they say (they
    /// saturate, as cv2's do, when they do not fit).
    fn cost_row(&self, y: usize, scratch: &mut Self::Scratch, out: &mut [i16]);
}
