//! Uniform samplers over axis-aligned boxes: the whole space (RRT-Connect, hybrid RRT, the goal tree of the
//! goal-directional planner) and the study's "sample area" around the goal (its Algorithm 2: the start tree
//! draws its samples in a box of half-width `sample_area_half_width` around the goal, clipped to the bounds).

use rand::Rng;

use super::space::Space;

/// A box `[lower, upper]` sampled uniformly, one `rng.random::<f64>()` per dimension.
#[derive(Debug, Clone)]
pub(crate) struct BoxSampler {
    lower: Vec<f64>,
    width: Vec<f64>,
}

impl BoxSampler {
    /// The whole space.
    pub(crate) fn whole(space: &Space) -> Self {
        let width = space
            .upper()
            .iter()
            .zip(space.lower())
            .map(|(u, l)| u - l)
            .collect();
        Self {
            lower: space.lower().to_vec(),
            width,
        }
    }

    /// The sample area `center ± half_width`, clipped to the space's bounds (the study's Algorithm 2).
    pub(crate) fn around(center: &[f64], half_width: f64, space: &Space) -> Self {
        let lower: Vec<f64> = center
            .iter()
            .zip(space.lower())
            .map(|(c, l)| (c - half_width).max(*l))
            .collect();
        let width = center
            .iter()
            .zip(space.upper())
            .zip(&lower)
            .map(|((c, u), l)| (c + half_width).min(*u) - l)
            .collect();
        Self { lower, width }
    }

    /// Writes a uniform sample into `out` `(dim)`.
    #[inline]
    pub(crate) fn sample<R: Rng + ?Sized>(&self, rng: &mut R, out: &mut [f64]) {
        for ((q, l), w) in out.iter_mut().zip(&self.lower).zip(&self.width) {
            *q = l + w * rng.random::<f64>();
        }
    }
}

/// The start tree's sampler in the swap loop: a fixed box, or the goal-directional sample area that
/// widens by a factor each time the start tree's extension is trapped, until it covers the whole space.
#[derive(Debug, Clone)]
pub(crate) struct StartSampler<'a> {
    area: BoxSampler,
    widening: Option<Widening<'a>>,
}

#[derive(Debug, Clone)]
struct Widening<'a> {
    space: &'a Space,
    center: &'a [f64],
    half_width: f64,
    factor: f64,
    max_width: f64,
}

impl<'a> StartSampler<'a> {
    /// A sampler that never changes.
    pub(crate) fn fixed(area: BoxSampler) -> Self {
        Self {
            area,
            widening: None,
        }
    }

    /// The sample area `center ± half_width`, widened by `factor` (> 1) on each [`StartSampler::trapped`].
    pub(crate) fn widening(
        center: &'a [f64],
        half_width: f64,
        factor: f64,
        space: &'a Space,
    ) -> Self {
        let max_width = space
            .upper()
            .iter()
            .zip(space.lower())
            .map(|(u, l)| u - l)
            .fold(0.0, f64::max);
        Self {
            area: BoxSampler::around(center, half_width, space),
            widening: Some(Widening {
                space,
                center,
                half_width,
                factor,
                max_width,
            }),
        }
    }

    /// Writes a uniform sample of the current area into `out` `(dim)`.
    #[inline]
    pub(crate) fn sample<R: Rng + ?Sized>(&self, rng: &mut R, out: &mut [f64]) {
        self.area.sample(rng, out);
    }

    /// The start tree's extension was trapped: widen the area (if widening and not yet the whole space).
    pub(crate) fn trapped(&mut self) {
        if let Some(w) = &mut self.widening {
            if w.half_width < w.max_width {
                w.half_width *= w.factor;
                self.area = BoxSampler::around(w.center, w.half_width, w.space);
            }
        }
    }
}
