//! The robot shapes a controller carries code for (DESIGN §4.8). Eq. 8 is solved
//! with fixed-size matrices, one monomorphised solve per shape: 3 × 6 (a unicycle or
//! car-like platform with one arm), 3 × 7 (an omnidirectional one), 6 × 10 and
//! 6 × 11 (the same with two arms). A [`Controller`](crate::Controller) carries all
//! four unless its `SHAPES` parameter names fewer: a firmware for a fleet of one-arm
//! robots then links no two-arm solve. Its construction refuses a fleet with a robot
//! of a shape it does not carry ([`ConfigError::ShapeNotBuilt`]). A
//! [`RobotController`](crate::RobotController) has the same parameter: a robot's own
//! MCU needs its robot's shape only.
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
//! // …but not for one with an omnidirectional robot when it has the 3 × 6 solve only.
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

/// The shapes of `cfg`'s robots: the least `SHAPES` a controller for it needs.
pub fn of_fleet<T: Real>(cfg: &FleetConfig<T>) -> u8 {
    cfg.robots()
        .iter()
        .fold(0, |s, r| s | of(r.platform, r.n_arms))
}

/// Refuses `cfg` unless every robot's shape is in `shapes`: the first robot that
/// is not gives [`ConfigError::ShapeNotBuilt`].
pub fn check<T: Real>(shapes: u8, cfg: &FleetConfig<T>) -> Result<(), ConfigError> {
    cfg.robots()
        .iter()
        .enumerate()
        .try_for_each(|(i, r)| check_robot(shapes, i, r))
}

/// Refuses robot `robot` (0-based), configured as `r`, unless its shape is in
/// `shapes` ([`ConfigError::ShapeNotBuilt`]).
pub fn check_robot<T: Real>(
    shapes: u8,
    robot: usize,
    r: &RobotConfig<T>,
) -> Result<(), ConfigError> {
    if of(r.platform, r.n_arms) & shapes == 0 {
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
}
