//! Rectangles in pixel coordinates and the region where a block matcher's disparity is valid
//! (cv2.getValidDisparityROI). Shared by StereoBM and StereoSGBM. Arithmetic is in i64 so that
//! any i32 parameters a user sets give an answer instead of an overflow.

/// An axis-aligned rectangle: top-left corner (x, y), width and height, in pixels.
/// A rectangle with width <= 0 or height <= 0 is empty.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Rect {
    pub x: i64,
    pub y: i64,
    pub width: i64,
    pub height: i64,
}

impl Rect {
    pub const fn new(x: i64, y: i64, width: i64, height: i64) -> Self {
        Rect { x, y, width, height }
    }

    pub fn is_empty(&self) -> bool {
        self.width <= 0 || self.height <= 0
    }

    /// The intersection, or the all-zero rectangle when it is empty (as cv::Rect's `&`).
    pub fn intersect(&self, other: &Rect) -> Rect {
        let x0 = self.x.max(other.x);
        let y0 = self.y.max(other.y);
        let x1 = (self.x + self.width).min(other.x + other.width);
        let y1 = (self.y + self.height).min(other.y + other.height);
        if x1 > x0 && y1 > y0 {
            Rect::new(x0, y0, x1 - x0, y1 - y0)
        } else {
            Rect::default()
        }
    }
}

/// The rectangle of the left image where a matcher searching disparities
/// `[min_disparity, min_disparity + num_disparities)` with a `block_size` window has every
/// window inside both valid image regions `roi1` (left) and `roi2` (right); all-zero if empty.
pub fn valid_disparity_roi(roi1: Rect, roi2: Rect, min_disparity: i64, num_disparities: i64, block_size: i64) -> Rect {
    let s = block_size / 2;
    let max_d = min_disparity + num_disparities - 1;
    let xmin = roi1.x.max(roi2.x + max_d) + s;
    let xmax = (roi1.x + roi1.width).min(roi2.x + roi2.width) - s;
    let ymin = roi1.y.max(roi2.y) + s;
    let ymax = (roi1.y + roi1.height).min(roi2.y + roi2.height) - s;
    if xmax - xmin > 0 && ymax - ymin > 0 {
        Rect::new(xmin, ymin, xmax - xmin, ymax - ymin)
    } else {
        Rect::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn full_image_roi_is_the_window_inset() {
        let full = Rect::new(0, 0, 640, 480);
        // max disparity 63, half window 10: x from 73 to 630, y from 10 to 470.
        assert_eq!(valid_disparity_roi(full, full, 0, 64, 21), Rect::new(73, 10, 557, 460));
        // cv2.getValidDisparityROI((0,0,40,30),(0,0,40,30),0,16,5) == (17, 2, 21, 26)
        let small = Rect::new(0, 0, 40, 30);
        assert_eq!(valid_disparity_roi(small, small, 0, 16, 5), Rect::new(17, 2, 21, 26));
    }

    #[test]
    fn empty_results_are_all_zero() {
        let r = Rect::new(0, 0, 16, 16);
        assert_eq!(valid_disparity_roi(r, r, 0, 16, 9), Rect::default());
        assert!(Rect::new(0, 0, 0, 5).is_empty());
        assert_eq!(
            Rect::new(0, 0, 5, 5).intersect(&Rect::new(10, 10, 5, 5)),
            Rect::default()
        );
    }

    #[test]
    fn extreme_parameters_do_not_overflow() {
        let r = Rect::new(i32::MAX as i64, i32::MIN as i64, i32::MAX as i64, i32::MAX as i64);
        let _ = valid_disparity_roi(r, r, i32::MIN as i64, i32::MAX as i64, i32::MAX as i64);
    }
}
