//! κ(t) profiles: how fast the polygon morphs. Time in s, κ dimensionless in [0, 1].

use crate::MorphError;

/// A κ(t) profile over `duration` (s), clamped: κ = 0 before t = 0, κ = 1 after `duration`,
/// derivatives 0 outside. κ and κ̇ are continuous; κ̈ is piecewise constant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum KappaProfile {
    /// κ = t / T: constant speed 1/T.
    Linear {
        /// Duration T (s), > 0.
        duration: f64,
    },
    /// The paper's trapezoidal speed ("quadratic interpolation", sections V.B and VI): constant
    /// acceleration over the first `accel_fraction` of T, constant speed, constant deceleration
    /// over the last `accel_fraction`. Peak speed 1 / (T (1 − f)), acceleration 1 / (T² f (1 − f)).
    Trapezoidal {
        /// Duration T (s), > 0.
        duration: f64,
        /// Fraction f of T spent accelerating (and as much decelerating), in (0, 0.5].
        accel_fraction: f64,
    },
}

impl KappaProfile {
    /// A linear profile.
    ///
    /// # Errors
    /// [`MorphError::BadProfile`] unless `duration` is finite and > 0.
    pub fn linear(duration: f64) -> Result<Self, MorphError> {
        let p = KappaProfile::Linear { duration };
        p.validate()?;
        Ok(p)
    }

    /// A trapezoidal-speed profile.
    ///
    /// # Errors
    /// [`MorphError::BadProfile`] unless `duration` > 0 and `accel_fraction` in (0, 0.5].
    pub fn trapezoidal(duration: f64, accel_fraction: f64) -> Result<Self, MorphError> {
        let p = KappaProfile::Trapezoidal {
            duration,
            accel_fraction,
        };
        p.validate()?;
        Ok(p)
    }

    /// Checks the parameters.
    ///
    /// # Errors
    /// [`MorphError::BadProfile`] naming the parameter.
    pub fn validate(&self) -> Result<(), MorphError> {
        let duration = match *self {
            KappaProfile::Linear { duration } | KappaProfile::Trapezoidal { duration, .. } => {
                duration
            }
        };
        if !(duration.is_finite() && duration > 0.0) {
            return Err(MorphError::BadProfile {
                name: "duration",
                value: duration,
                expected: "finite and > 0",
            });
        }
        if let KappaProfile::Trapezoidal {
            accel_fraction: f, ..
        } = *self
        {
            if !(f > 0.0 && f <= 0.5) {
                return Err(MorphError::BadProfile {
                    name: "accel_fraction",
                    value: f,
                    expected: "in (0, 0.5]",
                });
            }
        }
        Ok(())
    }

    /// Duration (s).
    #[must_use]
    pub fn duration(&self) -> f64 {
        match *self {
            KappaProfile::Linear { duration } | KappaProfile::Trapezoidal { duration, .. } => {
                duration
            }
        }
    }

    /// [κ, κ̇ (1/s), κ̈ (1/s²)] at time `t` (s). A NaN `t` gives κ = 0.
    #[must_use]
    pub fn sample(&self, t: f64) -> [f64; 3] {
        let big_t = self.duration();
        if t.is_nan() || t <= 0.0 {
            return [0.0, 0.0, 0.0];
        }
        if t >= big_t {
            return [1.0, 0.0, 0.0];
        }
        match *self {
            KappaProfile::Linear { duration } => [t / duration, 1.0 / duration, 0.0],
            KappaProfile::Trapezoidal {
                duration,
                accel_fraction,
            } => {
                let ta = accel_fraction * duration;
                let v = 1.0 / (duration - ta);
                let a = v / ta;
                if t < ta {
                    [0.5 * a * t * t, a * t, a]
                } else if t <= duration - ta {
                    [0.5 * a * ta * ta + v * (t - ta), v, 0.0]
                } else {
                    let r = duration - t;
                    [1.0 - 0.5 * a * r * r, a * r, -a]
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn profiles_are_continuous_clamped_and_consistent() {
        for p in [
            KappaProfile::linear(2.0).unwrap(),
            KappaProfile::trapezoidal(30.0, 0.2).unwrap(),
            KappaProfile::trapezoidal(1.0, 0.5).unwrap(),
        ] {
            let big_t = p.duration();
            assert_eq!(p.sample(-1.0), [0.0, 0.0, 0.0]);
            assert_eq!(p.sample(big_t + 1.0), [1.0, 0.0, 0.0]);
            let n = 2000;
            let h = big_t / f64::from(n);
            let mut prev = p.sample(0.0);
            for i in 1..=n {
                let t = f64::from(i) * h;
                let s = p.sample(t);
                // Continuity of κ and κ̇, monotone κ.
                assert!((s[0] - prev[0]).abs() < 3.0 * h / big_t * 2.0 + 1e-12);
                assert!(s[0] >= prev[0] - 1e-12);
                // κ̇ is the derivative of κ (central differences away from the ends).
                if t > 2.0 * h && t < big_t - 2.0 * h {
                    let fd = (p.sample(t + 1e-6)[0] - p.sample(t - 1e-6)[0]) / 2e-6;
                    assert_relative_eq!(fd, s[1], epsilon = 1e-6 / big_t + 1e-6);
                }
                prev = s;
            }
            assert_relative_eq!(p.sample(big_t * (1.0 - 1e-12))[0], 1.0, epsilon = 1e-9);
        }
    }

    #[test]
    fn bad_parameters_are_errors() {
        assert!(KappaProfile::linear(0.0).is_err());
        assert!(KappaProfile::linear(f64::NAN).is_err());
        assert!(KappaProfile::trapezoidal(1.0, 0.0).is_err());
        assert!(KappaProfile::trapezoidal(1.0, 0.6).is_err());
    }
}
