//! The robot shapes a controller carries code for (DESIGN §4.8). Eq. 8 is solved
//! with fixed-size matrices, one monomorphised solve per shape: 3 × 6 (a unicycle or
//! car-like platform with one arm), 3 × 7 (an omnidirectional one), 6 × 10 and
//! 6 × 11 (the same with two arms). A [`Controller`](crate::Controller) carries all
//! four unless its `SHAPES` parameter names fewer: a firmware for a fleet of one-arm
//! robots then links no two-arm solve. A three-input solve also serves a two-input
//! robot of its arm count that has no solve of its own ([`solve_for`]): the robot's
//! inputs are its first columns and the last is zero, which adds exact zeros to every
//! sum, so the commands are the same bit for bit; [`fewest`] names the smallest set
//! for a fleet (one solve less, a few more operations per such robot). Construction
//! refuses a fleet with a robot no carried solve serves
//! ([`ConfigError::ShapeNotBuilt`]). A [`RobotController`](crate::RobotController) has
//! the same parameter: a robot's own MCU needs its robot's shape only.
//!
//! ```
//! use comanip_core::kinematic::shapes;
//! use comanip_core::{ArmConfig, ConfigError, Controller, FleetConfig, Platform, RobotConfig};
//!
//! let mut cfg = FleetConfig::<f32>::empty();
//! let arm = ArmConfig::new([0.2, 0.0], [0.1, 0.35, 0.3, 0.1], [0.0, 0.6, -0.9, 0.3]);
//! cfg.push_robot(RobotConfig::new(Platform::Unicycle, 0.3, [0.0, -0.6, 1.57], arm))?;
//! cfg.push_robot(RobotConfig::new(Platform::Omnidirectional, 0.3, [0.0, 0.6, 1.57], arm))?;
//! cfg.formation.shape[0] = [1.2, 1.5708, 0.0];
//! assert_eq!(shapes::of_fleet(&cfg), shapes::ONE_ARM);
//!
//! // A controller with the one-arm solves only: enough for this fleet…
//! type OneArm = Controller<f32, { shapes::ONE_ARM }>;
//! assert!(OneArm::with_shapes(cfg).is_ok());
//! // …and so is the 3 × 7 solve alone, which serves the unicycle too…
//! assert_eq!(shapes::fewest(shapes::of_fleet(&cfg)), shapes::THREE_INPUTS_ONE_ARM);
//! assert!(Controller::<f32, { shapes::THREE_INPUTS_ONE_ARM }>::with_shapes(cfg).is_ok());
//! // …but not the 3 × 6 solve alone, which has no column for an omnidirectional
//! // platform's third input.
//! let err = Controller::<f32, { shapes::TWO_INPUTS_ONE_ARM }>::with_shapes(cfg).unwrap_err();
//! assert_eq!(err.to_string(), "robot[2]: the controller was built without the solve \
//!     for its shape (omnidirectional, 1 arm)");
//! # Ok::<(), ConfigError>(())
//! ```

use crate::config::{ConfigError, FleetConfig, RobotConfig};
use crate::kinds::Platform;
use crate::scalar::Real;

/// A unicycle or car-like platform (2 inputs) with one arm: eq. 8 is 3 × 6.
pub const TWO_INPUTS_ONE_ARM: u8 = 1 << 0;
/// An omnidirectional platform (3 inputs) with one arm: 3 × 7.
pub const THREE_INPUTS_ONE_ARM: u8 = 1 << 1;
/// A unicycle or car-like platform with two arms: 6 × 10.
pub const TWO_INPUTS_TWO_ARMS: u8 = 1 << 2;
/// An omnidirectional platform with two arms: 6 × 11.
pub const THREE_INPUTS_TWO_ARMS: u8 = 1 << 3;
/// Every one-arm shape.
pub const ONE_ARM: u8 = TWO_INPUTS_ONE_ARM | THREE_INPUTS_ONE_ARM;
/// Every shape: a [`Controller`](crate::Controller)'s default.
pub const ALL: u8 = ONE_ARM | TWO_INPUTS_TWO_ARMS | THREE_INPUTS_TWO_ARMS;

/// The shape bit of a robot on `platform` (by its input count, as the solve is
/// chosen) with `n_arms` arms; 0 for an arm count other than 1 or 2 (which
/// validation refuses).
pub const fn of(platform: Platform, n_arms: usize) -> u8 {
    match (platform.inputs(), n_arms) {
        (2, 1) => TWO_INPUTS_ONE_ARM,
        (3, 1) => THREE_INPUTS_ONE_ARM,
        (2, 2) => TWO_INPUTS_TWO_ARMS,
        (3, 2) => THREE_INPUTS_TWO_ARMS,
        _ => 0,
    }
}

/// The solve that serves a robot on `platform` with `n_arms` arms in a controller
/// carrying the solves `shapes`: its own shape's when carried, else, for a two-input
/// platform, the three-input solve of its arm count, in which the robot's inputs
/// are the first ones and the last column is zero (DESIGN §4.8); 0 when none does.
pub const fn solve_for(shapes: u8, platform: Platform, n_arms: usize) -> u8 {
    let own = of(platform, n_arms);
    if own & shapes != 0 {
        own
    } else {
        wider(own) & shapes
    }
}

/// The three-input shape of the same arm count that also serves the two-input shape
/// `shape` ([`solve_for`]); 0 for any other bit.
const fn wider(shape: u8) -> u8 {
    match shape {
        TWO_INPUTS_ONE_ARM => THREE_INPUTS_ONE_ARM,
        TWO_INPUTS_TWO_ARMS => THREE_INPUTS_TWO_ARMS,
        _ => 0,
    }
}

/// The fewest solves that serve every shape in `shapes`: a two-input shape is left
/// out where the three-input one of its arm count is there ([`solve_for`]).
pub fn fewest(shapes: u8) -> u8 {
    [TWO_INPUTS_ONE_ARM, TWO_INPUTS_TWO_ARMS]
        .into_iter()
        .filter(|&narrow| shapes & wider(narrow) != 0)
        .fold(shapes, |s, narrow| s & !narrow)
}

/// The shapes of `cfg`'s robots: the least `SHAPES` a controller for it needs.
pub fn of_fleet<T: Real>(cfg: &FleetConfig<T>) -> u8 {
    cfg.robots()
        .iter()
        .fold(0, |s, r| s | of(r.platform, r.n_arms))
}

/// Refuses `cfg` unless a solve of `shapes` serves every robot ([`solve_for`]): the
/// first robot none serves gives [`ConfigError::ShapeNotBuilt`].
pub fn check<T: Real>(shapes: u8, cfg: &FleetConfig<T>) -> Result<(), ConfigError> {
    cfg.robots()
        .iter()
        .enumerate()
        .try_for_each(|(i, r)| check_robot(shapes, i, r))
}

/// Refuses robot `robot` (0-based), configured as `r`, unless a solve of `shapes`
/// serves it ([`solve_for`], else [`ConfigError::ShapeNotBuilt`]).
pub fn check_robot<T: Real>(
    shapes: u8,
    robot: usize,
    r: &RobotConfig<T>,
) -> Result<(), ConfigError> {
    if solve_for(shapes, r.platform, r.n_arms) == 0 {
        return Err(ConfigError::ShapeNotBuilt {
            robot,
            platform: r.platform,
            arms: r.n_arms,
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each (platform, arms) pair has its own bit, the bits are `ALL`, and a shape
    /// agrees with the platform's input count.
    #[test]
    fn shapes_are_distinct_bits_by_inputs_and_arms() {
        let mut seen = 0u8;
        for p in [
            Platform::Unicycle,
            Platform::CarLike,
            Platform::Omnidirectional,
        ] {
            for arms in 1..=2 {
                let s = of(p, arms);
                assert_eq!(s.count_ones(), 1);
                let two_inputs = s & (TWO_INPUTS_ONE_ARM | TWO_INPUTS_TWO_ARMS) != 0;
                assert_eq!(two_inputs, p.inputs() == 2);
                assert_eq!(s & ONE_ARM != 0, arms == 1);
                seen |= s;
            }
            assert_eq!(of(p, 0), 0);
            assert_eq!(of(p, 3), 0);
        }
        assert_eq!(seen, ALL);
    }

    /// A robot's own solve serves it when carried; else a two-input robot takes the
    /// three-input solve of its arm count, and nothing else serves anything; `fewest`
    /// keeps exactly the solves needed for the same robots.
    #[test]
    fn a_solve_serves_its_shape_and_the_narrower_platform() {
        use Platform::{CarLike, Omnidirectional, Unicycle};
        for set in 0..=ALL {
            for p in [Unicycle, CarLike, Omnidirectional] {
                for arms in 1..=2 {
                    let own = of(p, arms);
                    let wider = of(Omnidirectional, arms);
                    let want = if set & own != 0 {
                        own
                    } else if p.inputs() == 2 {
                        set & wider
                    } else {
                        0
                    };
                    assert_eq!(solve_for(set, p, arms), want, "{set:#06b} {p:?} {arms}");
                    let served = |s: u8| solve_for(s, p, arms) != 0;
                    assert_eq!(served(fewest(set)), served(set), "{set:#06b} {p:?} {arms}");
                }
                assert_eq!(solve_for(set, p, 3), 0);
            }
        }
        assert_eq!(fewest(ALL), THREE_INPUTS_ONE_ARM | THREE_INPUTS_TWO_ARMS);
        assert_eq!(fewest(TWO_INPUTS_ONE_ARM), TWO_INPUTS_ONE_ARM);
        assert_eq!(
            fewest(ONE_ARM | TWO_INPUTS_TWO_ARMS),
            THREE_INPUTS_ONE_ARM | TWO_INPUTS_TWO_ARMS
        );
    }
}
