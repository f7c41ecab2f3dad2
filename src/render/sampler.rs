//! Where inside a pixel the camera rays go (contracts.md, "Image sampling").

/// The placement of the `s x s` samples of a pixel: the scene's `image.pattern`.
#[derive(
    Debug,
    Clone,
    Copy,
    Default,
    PartialEq,
    Eq,
    serde::Serialize,
    serde::Deserialize,
    schemars::JsonSchema,
)]
#[schemars(description = "Sample placement inside a pixel.")]
pub enum SamplePattern {
    /// The original's offsets `(i - s/2) / s` from the pixel's corner, `s/2` not rounded
    /// (`samples: 1`: -1/2; 3: -1/2, -1/6, 1/6).
    // `s/2` is a real division as the original's `superSample / 2.0f`; the reference image
    // uses this pattern.
    #[default]
    Spec,
    /// Offsets `(i + 1/2) / s`: one sample at the pixel centre for `samples: 1`.
    // Samples centred in their sub-cells: the peer benchmark's convention.
    Centered,
    /// Stratified jitter: one sample at a random place in each of the `s x s` sub-cells,
    /// the same places in every render (a fixed seed, hashed with the pixel).
    // Offsets `(i + u) / s`, `u` a hash of the pixel, the sub-cell, the axis and
    // `JITTER_SEED`, so every render of a scene puts the samples in the same places,
    // whatever the thread count or the order of the pixels.
    Jittered,
    /// Stratified jitter over the footprint of [`SamplePattern::Spec`], the pixel-sized box
    /// centred on the pixel's top-left corner: offsets `(i + u) / s - 1/2`. Not offered in
    /// scenes: it is the reference that `ronray cost` measures the Spec pattern against.
    #[serde(skip)]
    #[schemars(skip)]
    JitteredCorner,
}

/// The fixed seed of [`SamplePattern::Jittered`].
pub const JITTER_SEED: u64 = 0x243f_6a88_85a3_08d3;

/// A uniform number in `[0, 1)` from the sub-cell `(i, j)` of the `s x s` of pixel
/// `(px, py)` and the axis (0 for x, 1 for y): SplitMix64's finaliser over the packed coordinates.
#[inline]
#[must_use]
pub fn jitter(px: u32, py: u32, s: u32, i: u32, j: u32, axis: u32) -> f32 {
    let cell = u64::from(s) << 48 | u64::from(i) << 32 | u64::from(j) << 8 | u64::from(axis);
    let mut z = JITTER_SEED
        ^ (u64::from(px) << 32 | u64::from(py))
            .wrapping_mul(0x9e37_79b9_7f4a_7c15)
            .rotate_left(17)
        ^ cell.wrapping_mul(0xd6e8_feb8_6659_fd93);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^= z >> 31;
    (z >> 40) as f32 / (1u64 << 24) as f32
}

/// The sample positions of every pixel of a `width x height` image.
#[derive(Debug, Clone, PartialEq)]
pub struct Sampler {
    per_axis: u32,
    pattern: SamplePattern,
    offsets: Vec<f32>,
    width: f32,
    height: f32,
}

impl Sampler {
    /// `per_axis x per_axis` samples per pixel in `pattern` (the factory checked
    /// `per_axis >= 1`).
    #[must_use]
    pub fn new(width: u32, height: u32, per_axis: u32, pattern: SamplePattern) -> Self {
        let s = per_axis as f32;
        let offsets = (0..per_axis)
            .map(|i| match pattern {
                SamplePattern::Spec => (i as f32 - s / 2.0) / s,
                SamplePattern::Centered => (i as f32 + 0.5) / s,
                // Unused: jittered offsets depend on the pixel.
                SamplePattern::Jittered | SamplePattern::JitteredCorner => 0.0,
            })
            .collect();
        Self {
            per_axis,
            pattern,
            offsets,
            width: width as f32,
            height: height as f32,
        }
    }

    /// Samples per axis.
    #[must_use]
    pub fn per_axis(&self) -> u32 {
        self.per_axis
    }

    /// The number of samples of one pixel.
    #[must_use]
    pub fn per_pixel(&self) -> u32 {
        self.per_axis * self.per_axis
    }

    /// Where the samples go.
    #[must_use]
    pub fn pattern(&self) -> SamplePattern {
        self.pattern
    }

    /// The normalised film point of sample `(i, j)` (`i, j < per_axis`) of pixel
    /// `(px, py)`: `x = (px + offset_i) / W`, `y = (py + offset_j) / H`. Pixels outside
    /// the image are allowed (adaptive sampling reads the corners of the next pixel).
    #[inline]
    #[must_use]
    pub fn point(&self, px: u32, py: u32, i: u32, j: u32) -> (f32, f32) {
        let (fx, fy) = (px as f32, py as f32);
        let (ox, oy) = if self.is_jittered() {
            let n = self.per_axis;
            let s = n as f32;
            let shift = if self.pattern == SamplePattern::JitteredCorner {
                0.5
            } else {
                0.0
            };
            (
                (i as f32 + jitter(px, py, n, i, j, 0)) / s - shift,
                (j as f32 + jitter(px, py, n, i, j, 1)) / s - shift,
            )
        } else {
            return self.fixed_point(px, py, i, j);
        };
        ((fx + ox) / self.width, (fy + oy) / self.height)
    }

    /// Whether sample places depend on the pixel (a jittered pattern).
    #[inline]
    #[must_use]
    pub fn is_jittered(&self) -> bool {
        matches!(
            self.pattern,
            SamplePattern::Jittered | SamplePattern::JitteredCorner
        )
    }

    /// [`Self::point`] for a pattern that is not jittered: the fixed offsets alone, so
    /// a caller that checked [`Self::is_jittered`] once per image pays nothing per sample
    /// for the jitter.
    #[inline]
    #[must_use]
    pub fn fixed_point(&self, px: u32, py: u32, i: u32, j: u32) -> (f32, f32) {
        debug_assert!(!self.is_jittered());
        let (fx, fy) = (px as f32, py as f32);
        let (ox, oy) = (self.offsets[i as usize], self.offsets[j as usize]);
        ((fx + ox) / self.width, (fy + oy) / self.height)
    }

    /// The normalised film points of pixel `(px, py)`: `x = (px + offset_i) / W`,
    /// `y = (py + offset_j) / H`, rows (j) outer.
    #[inline]
    pub fn points(&self, px: u32, py: u32) -> impl Iterator<Item = (f32, f32)> + '_ {
        let n = self.per_axis;
        (0..n).flat_map(move |j| (0..n).map(move |i| self.point(px, py, i, j)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_by_two_spec_offsets_are_minus_half_and_zero() {
        let s = Sampler::new(640, 480, 2, SamplePattern::Spec);
        let pts: Vec<_> = s.points(10, 20).collect();
        assert_eq!(pts.len(), 4);
        assert_eq!(pts[0], (9.5 / 640.0, 19.5 / 480.0));
        assert_eq!(pts[1], (10.0 / 640.0, 19.5 / 480.0));
        assert_eq!(pts[3], (10.0 / 640.0, 20.0 / 480.0));
    }

    #[test]
    fn centered_single_sample_is_the_pixel_centre() {
        let s = Sampler::new(1024, 768, 1, SamplePattern::Centered);
        assert_eq!(
            s.points(0, 0).collect::<Vec<_>>(),
            vec![(0.5 / 1024.0, 0.5 / 768.0)]
        );
    }

    /// The offsets of one axis, in pixels from the pixel's corner.
    fn spec_offsets(s: u32) -> Vec<f32> {
        Sampler::new(1, 1, s, SamplePattern::Spec)
            .points(0, 0)
            .take(s as usize)
            .map(|p| p.0)
            .collect()
    }

    #[test]
    fn spec_offsets_are_i_minus_half_s_over_s_with_a_real_division() {
        // contracts.md, "Image sampling": `(i - s/2) / s`, s/2 not rounded.
        assert_eq!(spec_offsets(1), vec![-0.5]);
        assert_eq!(spec_offsets(2), vec![-0.5, 0.0]);
        assert_eq!(spec_offsets(3), vec![-0.5, -1.0 / 6.0, 1.0 / 6.0]);
        assert_eq!(spec_offsets(4), vec![-0.5, -0.25, 0.0, 0.25]);
        for s in 1..=9u32 {
            let expected: Vec<f32> = (0..s)
                .map(|i| ((f64::from(i) - f64::from(s) / 2.0) / f64::from(s)) as f32)
                .collect();
            assert_eq!(spec_offsets(s), expected, "s = {s}");
        }
    }

    #[test]
    fn jittered_samples_stay_in_their_sub_cells_and_repeat() {
        let s = Sampler::new(8, 8, 4, SamplePattern::Jittered);
        let a: Vec<_> = s.points(3, 5).collect();
        assert_eq!(a, s.points(3, 5).collect::<Vec<_>>(), "the same every time");
        assert_ne!(a, s.points(4, 5).collect::<Vec<_>>(), "other pixels differ");
        for (k, (x, y)) in a.iter().enumerate() {
            let (i, j) = ((k % 4) as f32, (k / 4) as f32);
            let (ox, oy) = (x * 8.0 - 3.0, y * 8.0 - 5.0);
            assert!(
                ox >= i / 4.0 && ox < (i + 1.0) / 4.0,
                "x of sample {k}: {ox}"
            );
            assert!(
                oy >= j / 4.0 && oy < (j + 1.0) / 4.0,
                "y of sample {k}: {oy}"
            );
        }
        // Spread over [0, 1): the mean of many is near 1/2.
        let n = 10_000u32;
        let mean: f32 = (0..n).map(|p| jitter(p, 7, 4, 1, 2, 0)).sum::<f32>() / n as f32;
        assert!((mean - 0.5).abs() < 0.02, "{mean}");
    }

    #[test]
    fn fixed_points_are_the_points_of_patterns_without_jitter() {
        for pattern in [SamplePattern::Spec, SamplePattern::Centered] {
            for n in [1, 2, 3, 5] {
                let s = Sampler::new(37, 11, n, pattern);
                assert!(!s.is_jittered());
                for (px, py) in [(0, 0), (36, 10), (37, 11), (5, 7)] {
                    let fixed: Vec<_> = (0..n)
                        .flat_map(|j| (0..n).map(move |i| (i, j)))
                        .map(|(i, j)| s.fixed_point(px, py, i, j))
                        .collect();
                    assert_eq!(fixed, s.points(px, py).collect::<Vec<_>>());
                }
            }
        }
        for pattern in [SamplePattern::Jittered, SamplePattern::JitteredCorner] {
            assert!(Sampler::new(4, 4, 2, pattern).is_jittered());
        }
    }

    #[test]
    fn one_spec_sample_sits_half_a_pixel_up_and_left_of_the_corner() {
        let s = Sampler::new(4, 2, 1, SamplePattern::Spec);
        assert_eq!(
            s.points(1, 1).collect::<Vec<_>>(),
            vec![(0.5 / 4.0, 0.5 / 2.0)]
        );
        assert_eq!(
            s.points(0, 0).collect::<Vec<_>>(),
            vec![(-0.5 / 4.0, -0.5 / 2.0)]
        );
    }
}
