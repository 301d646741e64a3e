//! The background: a checkerboard floor at `z = 0` fading with distance into a sky gradient.
//!
//! The floor is found per pixel by intersecting the pixel's ray with the plane. The checkerboard is box
//! filtered over the pixel's footprint on the floor (the analytic filter of I. Quilez, "filtering the
//! checkerboard pattern"), so it does not alias into moiré toward the horizon. All colours are linear RGB.

/// Side of a checkerboard square, metres.
pub(crate) const SQUARE: f64 = 0.5;

/// Background colours, linear RGB.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Background {
    /// Floor albedo of the even squares.
    pub floor_a: [f32; 3],
    /// Floor albedo of the odd squares.
    pub floor_b: [f32; 3],
    /// Sky at the horizon (also the colour distant floor fades into).
    pub horizon: [f32; 3],
    /// Sky straight up.
    pub zenith: [f32; 3],
    /// Distance at which the fog reaches `1 − 1/e`, metres.
    pub fog_distance: f32,
}

/// Linear value of an sRGB-encoded `u8` (exact transfer function).
pub(crate) fn srgb_to_linear(c: u8) -> f32 {
    let c = c as f64 / 255.0;
    (if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }) as f32
}

impl Default for Background {
    fn default() -> Self {
        let lin = |c: [u8; 3]| c.map(srgb_to_linear);
        Self {
            floor_a: lin([196, 197, 199]),
            floor_b: lin([164, 166, 170]),
            horizon: lin([224, 229, 236]),
            zenith: lin([142, 172, 212]),
            fog_distance: 20.0,
        }
    }
}

/// Fraction of fog for a point `distance` metres away: about `1 − exp(−(d / fog_distance)²)`, with the
/// exponential replaced by its cubic Taylor polynomial (monotone, no libm call in the per-pixel loop).
#[inline]
pub(crate) fn fog(distance: f32, fog_distance: f32) -> f32 {
    let x = distance * (1.0 / fog_distance);
    let u = x * x;
    1.0 - 1.0 / (1.0 + u * (1.0 + u * (0.5 + u * (1.0 / 6.0))))
}

/// `x.floor()` without a libm call on baseline x86-64 (exact for |x| < 2³¹, saturating beyond).
#[inline]
fn fast_floor(x: f32) -> f32 {
    let t = x as i32 as f32;
    if t > x {
        t - 1.0
    } else {
        t
    }
}

impl Background {
    /// Sky colour for a ray whose unit direction has vertical component `up`.
    #[inline]
    pub fn sky(&self, up: f32) -> [f32; 3] {
        let down = 1.0 - up.max(0.0);
        let t = 1.0 - down * down * down;
        std::array::from_fn(|k| self.horizon[k] + t * (self.zenith[k] - self.horizon[k]))
    }

    /// Checkerboard mix at floor point `(x, y)`, box filtered over the footprint `(wx, wy)` (metres): 0 on
    /// `floor_a` squares, 1 on `floor_b` squares, ½ when the footprint spans many squares.
    #[inline]
    pub fn checker(&self, x: f32, y: f32, wx: f32, wy: f32) -> f32 {
        let inv_square = (1.0 / SQUARE) as f32;
        // Triangle wave of period 2; its difference over the footprint is the box-filtered square wave.
        let tri = |x: f32| {
            let h = 0.5 * x;
            (h - fast_floor(h) - 0.5).abs()
        };
        let (wx, wy) = (wx * inv_square + 1e-3, wy * inv_square + 1e-3);
        // One division for both reciprocals.
        let r = 1.0 / (wx * wy);
        let filtered = |p: f32, w: f32, inv_w: f32| {
            let p = p * inv_square;
            (2.0 * (tri(p - 0.5 * w) - tri(p + 0.5 * w)) * inv_w).clamp(-1.0, 1.0)
        };
        0.5 - 0.5 * filtered(x, wx, wy * r) * filtered(y, wy, wx * r)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn checker_alternates_and_averages_when_blurred() {
        let bg = Background::default();
        let a = bg.checker(0.25, 0.25, 1e-4, 1e-4);
        let b = bg.checker(0.75, 0.25, 1e-4, 1e-4);
        let c = bg.checker(-0.25, 0.25, 1e-4, 1e-4);
        assert!((a - b).abs() > 0.99, "neighbouring squares differ");
        assert!((b - c).abs() < 1e-3, "squares alternate across x = 0");
        let far = bg.checker(0.3, 0.1, 50.0, 50.0);
        assert!(
            (far - 0.5).abs() < 0.01,
            "a wide footprint averages the two greys"
        );
    }
}
