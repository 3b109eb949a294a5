//! Renders one pinhole view of a synthetic scene by ray casting with supersampling.
//!
//! Conventions: the camera frame is x right, y down, z forward (OpenCV's); `rotation` maps
//! camera-frame vectors to the world frame and `origin` is the optical centre (metres).
//! Pixel (x, y) has its centre at image coordinates (x, y), as in OpenCV. Each pixel's colour
//! is the mean of `supersample`^2 rays on a regular sub-pixel grid (anti-aliasing); its depth
//! (camera z, metres; NaN where nothing is hit) and primitive index (-1 where nothing is hit)
//! come from the one ray through the pixel centre, so they are exact, never blended.
//! Shading is Lambertian with a two-sided normal, hence the same in every view.

use crate::error::{Result, StereoError};
use crate::parallel::{for_each_stripe, STRIPE_ROWS};
use crate::synthetic::raycast::{decode_scene, dot, nearest_hit_among, Hit, Primitive, Shape};
use crate::synthetic::texture::{checker_factor, noise_factor};
use ndarray::{Array2, Array3, ArrayView2};

/// Largest supersampling factor (256 rays per pixel).
pub const MAX_SUPERSAMPLE: usize = 16;
/// Largest image, pixels (16384 x 16384).
pub const MAX_PIXELS: usize = 1 << 28;

const TEXTURE_UNIFORM: f64 = 0.0;
const TEXTURE_NOISE: f64 = 1.0;
const TEXTURE_CHECKER: f64 = 2.0;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct View {
    pub rotation: [[f64; 3]; 3],
    pub origin: [f64; 3],
    pub fx: f64,
    pub fy: f64,
    pub cx: f64,
    pub cy: f64,
    pub width: usize,
    pub height: usize,
    pub supersample: usize,
    /// Unit direction towards the light (world frame).
    pub light: [f64; 3],
    /// Fraction of the colour a surface shows when lit edge-on, in [0, 1].
    pub ambient: f64,
    /// Colour (all channels, 0..1) where no surface is hit.
    pub background: f64,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Rendered {
    /// (H, W, 3) mean BGR colour of each pixel, 0..1 before clipping (textures may exceed 1).
    pub colour: Array3<f32>,
    /// (H, W) camera-z depth of the pixel centre, metres; NaN where nothing is hit.
    pub depth: Array2<f64>,
    /// (H, W) index of the primitive hit at the pixel centre; -1 where nothing is hit.
    pub index: Array2<i32>,
}

fn invalid(name: &'static str, value: String, expected: &'static str) -> StereoError {
    StereoError::InvalidParameter { name, value, expected }
}

impl View {
    fn check(&self) -> Result<()> {
        let finite = self
            .rotation
            .iter()
            .flatten()
            .chain(self.origin.iter())
            .chain(self.light.iter());
        if finite.clone().any(|v| !v.is_finite()) {
            return Err(invalid(
                "view",
                format!("{self:?}"),
                "finite rotation, origin and light",
            ));
        }
        for (name, v) in [("fx", self.fx), ("fy", self.fy)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(invalid(name, format!("{v}"), "a finite focal length > 0"));
            }
        }
        for (name, v) in [("cx", self.cx), ("cy", self.cy), ("background", self.background)] {
            if !v.is_finite() {
                return Err(invalid(name, format!("{v}"), "finite"));
            }
        }
        // An absurd size would abort the process on allocation instead of raising.
        let pixels = self.width.saturating_mul(self.height);
        if self.width == 0 || self.height == 0 || pixels > MAX_PIXELS {
            return Err(invalid(
                "size",
                format!("{}x{}", self.width, self.height),
                "a positive image size of at most 2^28 pixels",
            ));
        }
        if self.supersample == 0 || self.supersample > MAX_SUPERSAMPLE {
            return Err(invalid("supersample", format!("{}", self.supersample), "from 1 to 16"));
        }
        if !(0.0..=1.0).contains(&self.ambient) {
            return Err(invalid("ambient", format!("{}", self.ambient), "in [0, 1]"));
        }
        if (dot(self.light, self.light) - 1.0).abs() > 1e-6 {
            return Err(invalid("light", format!("{:?}", self.light), "a unit vector"));
        }
        let r = &self.rotation;
        for i in 0..3 {
            for j in 0..3 {
                let col_dot = r[0][i] * r[0][j] + r[1][i] * r[1][j] + r[2][i] * r[2][j];
                if (col_dot - if i == j { 1.0 } else { 0.0 }).abs() > 1e-6 {
                    return Err(invalid("rotation", format!("{r:?}"), "an orthonormal matrix"));
                }
            }
        }
        Ok(())
    }

    /// World direction of the ray through image point (u, v); its camera-z component is 1.
    pub fn ray(&self, u: f64, v: f64) -> [f64; 3] {
        let c = [(u - self.cx) / self.fx, (v - self.cy) / self.fy, 1.0];
        let r = &self.rotation;
        [dot(r[0], c), dot(r[1], c), dot(r[2], c)]
    }
}

/// Brightness factor of the texture of `p` at `hit`.
pub fn texture_at(p: &Primitive, hit: &Hit) -> f64 {
    let row = &p.row;
    let (kind, scale, contrast, seed) = (row[19], row[20], row[21], row[22]);
    if kind == TEXTURE_NOISE {
        noise_factor(hit.point, scale, contrast, seed as u64)
    } else if kind == TEXTURE_CHECKER {
        let (hu, hv) = match p.shape {
            Shape::Rectangle { half_u, half_v } => (half_u, half_v),
            _ => (0.0, 0.0),
        };
        checker_factor(hit.local, hu, hv, scale, contrast)
    } else {
        1.0
    }
}

fn check_materials(scene: &[Primitive]) -> Result<()> {
    for p in scene {
        let r = &p.row;
        if r[16..19].iter().any(|c| !(0.0..=1.0).contains(c)) {
            return Err(invalid("colour", format!("{:?}", &r[16..19]), "BGR values in [0, 1]"));
        }
        if ![TEXTURE_UNIFORM, TEXTURE_NOISE, TEXTURE_CHECKER].contains(&r[19]) {
            return Err(invalid("texture", format!("{}", r[19]), "kind 0, 1 or 2"));
        }
        if r[19] != TEXTURE_UNIFORM && r[20] <= 0.0 {
            return Err(invalid("texture scale", format!("{}", r[20]), "> 0 metres"));
        }
        if !(0.0..=1.0).contains(&r[21]) || r[22] < 0.0 || r[22].fract() != 0.0 {
            return Err(invalid(
                "texture",
                format!("contrast {} seed {}", r[21], r[22]),
                "contrast in [0, 1], integer seed >= 0",
            ));
        }
    }
    Ok(())
}

#[derive(Clone, Copy)]
struct PixelOut {
    colour: [f64; 3],
    depth: f64,
    index: i32,
}

/// Columns per tile of the culling below (tiles are STRIPE_ROWS high).
const TILE: usize = 16;

/// Where a primitive can appear in the image.
#[derive(Clone, Copy)]
enum Footprint {
    /// Unbounded, or reaching behind the camera: may cover any pixel.
    Anywhere,
    /// Wholly behind the camera: never seen.
    Nowhere,
    /// Inside the image-space box (u_min, u_max, v_min, v_max).
    Within([f64; 4]),
}

fn screen_bounds(p: &Primitive, view: &View) -> Footprint {
    let Some(corners) = p.hull_corners() else {
        return Footprint::Anywhere;
    };
    let r = &view.rotation;
    let mut b = [f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY];
    let mut behind = 0;
    for c in &corners {
        let d = [c[0] - view.origin[0], c[1] - view.origin[1], c[2] - view.origin[2]];
        // Camera coordinates: the transpose of the camera-to-world rotation.
        let cam = [0, 1, 2].map(|k| r[0][k] * d[0] + r[1][k] * d[1] + r[2][k] * d[2]);
        if cam[2] <= 1e-6 {
            behind += 1;
            continue;
        }
        let (u, v) = (view.fx * cam[0] / cam[2] + view.cx, view.fy * cam[1] / cam[2] + view.cy);
        b = [b[0].min(u), b[1].max(u), b[2].min(v), b[3].max(v)];
    }
    // The hull is convex: if every corner is behind the image plane, so is all of it; rays
    // only go forward (camera z = 1 per unit t), so they can never reach it.
    match behind {
        0 => Footprint::Within(b),
        n if n == corners.len() => Footprint::Nowhere,
        _ => Footprint::Anywhere,
    }
}

/// Indices of the primitives whose projection may touch pixels x0..x1, y0..y1 (ascending).
/// The one-pixel margin covers the sub-pixel rays, so culling never changes a result.
fn candidates(bounds: &[Footprint], x0: usize, x1: usize, y0: usize, y1: usize) -> Vec<usize> {
    let (x0, x1, y0, y1) = (x0 as f64 - 1.0, x1 as f64, y0 as f64 - 1.0, y1 as f64);
    (0..bounds.len())
        .filter(|&i| match bounds[i] {
            Footprint::Anywhere => true,
            Footprint::Nowhere => false,
            Footprint::Within(b) => b[1] >= x0 && b[0] <= x1 && b[3] >= y0 && b[2] <= y1,
        })
        .collect()
}

fn shade(scene: &[Primitive], hit: Option<Hit>, view: &View) -> [f64; 3] {
    match hit {
        None => [view.background; 3],
        Some(hit) => {
            let p = &scene[hit.index];
            let light = if p.row[23] != 0.0 {
                1.0
            } else {
                view.ambient + (1.0 - view.ambient) * dot(hit.normal, view.light).abs()
            };
            let k = light * texture_at(p, &hit);
            [p.row[16] * k, p.row[17] * k, p.row[18] * k]
        }
    }
}

/// Renders the packed scene `rows` (see raycast.rs) as seen by `view`.
pub fn render_view(rows: ArrayView2<f64>, view: &View) -> Result<Rendered> {
    view.check()?;
    let scene = decode_scene(rows)?;
    check_materials(&scene)?;
    let (w, h, s) = (view.width, view.height, view.supersample);
    // Per pixel: its samples' record, then the colour, depth and index planes.
    let per_pixel = std::mem::size_of::<PixelOut>() + 3 * 8 + 8 + 4;
    crate::budget::reserve(crate::budget::image_bytes((h, w), per_pixel), "the rendered view")?;
    let blank = PixelOut {
        colour: [0.0; 3],
        depth: f64::NAN,
        index: -1,
    };
    let mut out = vec![blank; w * h];
    let offsets: Vec<f64> = (0..s).map(|i| (i as f64 + 0.5) / s as f64 - 0.5).collect();
    let norm = 1.0 / (s * s) as f64;
    let bounds: Vec<Footprint> = scene.iter().map(|p| screen_bounds(p, view)).collect();
    // With an odd factor the middle sub-pixel ray is the pixel-centre ray: reuse its hit.
    let middle = (s % 2 == 1).then_some(s / 2);
    // Rows cost about the same, so the shared fixed stripe height balances well; within a
    // stripe, TILE-wide tiles each test only the primitives that can appear in them.
    for_each_stripe(&mut out, w, STRIPE_ROWS, |y0, stripe| {
        let rows = stripe.len() / w;
        for tx in (0..w).step_by(TILE) {
            let x_end = (tx + TILE).min(w);
            let cand = candidates(&bounds, tx, x_end, y0, y0 + rows);
            for r in 0..rows {
                for x in tx..x_end {
                    let px = &mut stripe[r * w + x];
                    let (xf, yf) = (x as f64, (y0 + r) as f64);
                    let cast =
                        |u: f64, v: f64| nearest_hit_among(&scene, cand.iter().copied(), view.origin, view.ray(u, v));
                    let mut acc = [0.0; 3];
                    let mut centre = None;
                    for (j, dy) in offsets.iter().enumerate() {
                        for (i, dx) in offsets.iter().enumerate() {
                            let hit = cast(xf + dx, yf + dy);
                            if middle == Some(i) && middle == Some(j) {
                                centre = hit;
                            }
                            let c = shade(&scene, hit, view);
                            acc = [acc[0] + c[0], acc[1] + c[1], acc[2] + c[2]];
                        }
                    }
                    px.colour = [acc[0] * norm, acc[1] * norm, acc[2] * norm];
                    if middle.is_none() {
                        centre = cast(xf, yf);
                    }
                    if let Some(hit) = centre {
                        px.depth = hit.t;
                        px.index = hit.index as i32;
                    }
                }
            }
        }
    });
    let colour = Array3::from_shape_fn((h, w, 3), |(y, x, c)| out[y * w + x].colour[c] as f32);
    let depth = Array2::from_shape_fn((h, w), |(y, x)| out[y * w + x].depth);
    let index = Array2::from_shape_fn((h, w), |(y, x)| out[y * w + x].index);
    Ok(Rendered { colour, depth, index })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synthetic::raycast::ROW_LEN;

    fn wall(z: f64, texture: f64) -> Array2<f64> {
        let mut r = vec![0.0, 0.0, 0.0, z, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];
        r.extend_from_slice(&[0.0, 0.0, 0.0, 0.5, 0.5, 0.5, texture, 0.02, 0.8, 1.0, 0.0]);
        Array2::from_shape_vec((1, ROW_LEN), r).unwrap()
    }

    fn view(s: usize) -> View {
        View {
            rotation: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            origin: [0.0; 3],
            fx: 100.0,
            fy: 100.0,
            cx: 15.5,
            cy: 11.5,
            width: 32,
            height: 24,
            supersample: s,
            light: [0.0, 0.0, 1.0],
            ambient: 0.5,
            background: 0.0,
        }
    }

    #[test]
    fn fronto_parallel_wall_has_constant_depth() {
        let r = render_view(wall(2.5, TEXTURE_UNIFORM).view(), &view(2)).unwrap();
        assert!(r.depth.iter().all(|&z| (z - 2.5).abs() < 1e-12));
        assert!(r.index.iter().all(|&i| i == 0));
        assert!(r.colour.iter().all(|&c| (c - 0.5).abs() < 1e-6));
    }

    #[test]
    fn textured_wall_varies_and_nothing_behind_is_background() {
        let r = render_view(wall(2.5, TEXTURE_NOISE).view(), &view(3)).unwrap();
        let (lo, hi) = r
            .colour
            .iter()
            .fold((1e9f32, -1e9f32), |(a, b), &c| (a.min(c), b.max(c)));
        assert!(hi - lo > 0.2);
        let behind = render_view(wall(-1.0, TEXTURE_NOISE).view(), &view(1)).unwrap();
        assert!(behind.depth.iter().all(|z| z.is_nan()) && behind.colour.iter().all(|&c| c == 0.0));
    }

    #[test]
    fn bad_views_are_rejected() {
        let s = wall(2.0, TEXTURE_NOISE);
        let mut v = view(0);
        assert!(render_view(s.view(), &v).is_err());
        v.supersample = 2;
        v.fx = -1.0;
        assert!(render_view(s.view(), &v).is_err());
        v.fx = 100.0;
        v.rotation[0][0] = 2.0;
        assert!(render_view(s.view(), &v).is_err());
    }
}
