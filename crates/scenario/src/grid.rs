//! The resolution of a protobuf run log. Every number that changes from one control period to
//! the next is rounded to a multiple of a power of two, [`Grid::DEFAULT`] = 2⁻¹⁶ (1.5e-5 of its
//! SI unit: 15 µm, 15 µrad, 15 µN, 15 µN m of a contact's force, 15 µs; κ and quaternions are
//! unitless), before it is encoded. The joint arrays' velocities and efforts use coarser steps,
//! [`Grid::velocity`] 2⁻¹² (0.24 mm/s, 0.24 mrad/s) and [`Grid::effort`] 2⁻¹⁰ (0.98 mN, 0.98 mN m).
//! That clears the low bits of each number, which zstd then compresses: the shipped scenarios'
//! logs are about 3x smaller than at full precision.
//!
//! Nothing a measurement could tell apart is lost. A humanoid's joint encoders resolve about
//! 1e-5 rad, so a velocity from two encoder readings one 5 ms period apart resolves about
//! 3 mrad/s, twelve of the velocity steps; 1 mN m is 1e-5 of a 100 N m joint's torque range; a
//! force sensor resolves about 0.1 N. `Grid::EXACT` (`simulate --log-exact`) keeps every digit,
//! and JSON logs always do.

use foxglove::schemas::{FrameTransforms, Point3, Pose, Quaternion, SceneUpdate, Vector3};

/// A log's resolution.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Grid {
    /// The step (a power of two), or 0 for none.
    step: f64,
}

impl Grid {
    /// 2⁻¹⁶.
    pub(crate) const DEFAULT: Self = Self {
        step: 1.0 / 65_536.0,
    };
    /// No rounding.
    pub(crate) const EXACT: Self = Self { step: 0.0 };

    /// The grid of the joint arrays' velocities: 16 steps of this one (2⁻¹² by default), none
    /// for [`Self::EXACT`].
    pub(crate) fn velocity(self) -> Self {
        Self {
            step: self.step * 16.0,
        }
    }

    /// The grid of the joint arrays' efforts: 64 steps of this one (2⁻¹⁰ by default), none for
    /// [`Self::EXACT`].
    pub(crate) fn effort(self) -> Self {
        Self {
            step: self.step * 64.0,
        }
    }

    /// `x` rounded to the grid (exact: the scaling is by a power of two); `x` itself without a
    /// grid, where the scaling would overflow, or for a non-finite `x`.
    pub(crate) fn x(self, x: f64) -> f64 {
        if self.step == 0.0 {
            return x;
        }
        let y = (x / self.step).round() * self.step;
        if y.is_finite() {
            y
        } else {
            x
        }
    }

    fn v3(self, v: &mut Vector3) {
        v.x = self.x(v.x);
        v.y = self.x(v.y);
        v.z = self.x(v.z);
    }

    fn p3(self, v: &mut Point3) {
        v.x = self.x(v.x);
        v.y = self.x(v.y);
        v.z = self.x(v.z);
    }

    fn quat(self, q: &mut Quaternion) {
        q.x = self.x(q.x);
        q.y = self.x(q.y);
        q.z = self.x(q.z);
        q.w = self.x(q.w);
    }

    fn pose(self, p: &mut Option<Pose>) {
        if let Some(p) = p {
            if let Some(v) = &mut p.position {
                self.v3(v);
            }
            if let Some(q) = &mut p.orientation {
                self.quat(q);
            }
        }
    }

    /// Every transform's translation and rotation on the grid.
    pub(crate) fn frames(self, f: &mut FrameTransforms) {
        for t in &mut f.transforms {
            if let Some(v) = &mut t.translation {
                self.v3(v);
            }
            if let Some(q) = &mut t.rotation {
                self.quat(q);
            }
        }
    }

    /// Every pose, size, length and point of the scene's arrows, lines, spheres, cylinders and
    /// cubes on the grid (the primitives the run's scenes use).
    pub(crate) fn scene(self, s: &mut SceneUpdate) {
        for e in &mut s.entities {
            for a in &mut e.arrows {
                self.pose(&mut a.pose);
                a.shaft_length = self.x(a.shaft_length);
                a.head_length = self.x(a.head_length);
            }
            for l in &mut e.lines {
                self.pose(&mut l.pose);
                l.points.iter_mut().for_each(|p| self.p3(p));
            }
            for p in &mut e.spheres {
                self.pose(&mut p.pose);
            }
            for p in &mut e.cylinders {
                self.pose(&mut p.pose);
            }
            for p in &mut e.cubes {
                self.pose(&mut p.pose);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_land_on_the_grid_within_half_a_step() {
        let g = Grid::DEFAULT;
        for x in [0.0, 1e-9, -0.123_456_789, 2.718_281_7, 512.345_678, -1e9] {
            let y = g.x(x);
            assert!((y - x).abs() <= 0.5 * g.step, "{x} -> {y}");
            // A multiple of the step: its low 16 bits below the binary point are clear.
            assert_eq!((y / g.step).fract(), 0.0, "{x} -> {y}");
            #[allow(clippy::cast_possible_truncation)]
            let f = y as f32;
            if x.abs() < 100.0 {
                assert_eq!(f64::from(f), y, "{x}: on the grid and exact in f32");
            }
        }
        assert_eq!(g.x(1e300), 1e300);
        assert!(g.x(f64::NAN).is_nan());
        assert_eq!(Grid::EXACT.x(0.123_456_789), 0.123_456_789);
        assert_eq!(Grid::EXACT.velocity().x(0.123_456_789), 0.123_456_789);
        assert_eq!(Grid::EXACT.effort().x(0.123_456_789), 0.123_456_789);
        // The coarser grids: velocities on 2⁻¹², efforts on 2⁻¹⁰.
        for (g, step) in [(g.velocity(), 2f64.powi(-12)), (g.effort(), 2f64.powi(-10))] {
            for x in [0.0, -0.123_456_789, 37.123_456_789] {
                let y = g.x(x);
                assert!((y - x).abs() <= 0.5 * step, "{x} -> {y}");
                assert_eq!((y / step).fract(), 0.0, "{x} -> {y}");
            }
        }
    }
}
