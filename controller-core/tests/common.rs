//! Shared helpers of the core's integration tests.
#![allow(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::indexing_slicing,
    clippy::panic,
    clippy::needless_range_loop
)] // test code: index loops mirror the maths
#![allow(dead_code)]

use comanip_core::*;

/// Deterministic xorshift generator (no dependency, reproducible).
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Rng(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1)
    }
    pub fn next_u64(&mut self) -> u64 {
        let mut x = self.0;
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        self.0 = x;
        x
    }
    /// Uniform in [lo, hi).
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        let u = (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
        lo + (hi - lo) * u
    }
}

pub const LINKS: [f64; 4] = [0.10, 0.35, 0.30, 0.10];
pub const Q0: [f64; 4] = [0.0, 0.6, -0.9, 0.3];

/// A robot of the given kind with one or two arms.
pub fn robot(platform: Platform, arms: usize) -> RobotConfig<f64> {
    let mut r = RobotConfig::new(
        platform,
        0.3,
        [0.0, 0.0, 0.0],
        ArmConfig::new([0.2, -0.05], LINKS, Q0),
    );
    if arms == 2 {
        r.n_arms = 2;
        r.arms[1] = ArmConfig::new([-0.1, 0.25], [0.12, 0.3, 0.25, 0.15], Q0);
    }
    if platform == Platform::CarLike {
        r.wheelbase = 0.5;
        r.max_steer = 0.6;
    }
    r
}

/// A two-robot fleet on a hold reference (valid configuration).
pub fn two_robot_fleet() -> FleetConfig<f64> {
    let mut cfg = FleetConfig::empty();
    let mut a = robot(Platform::Unicycle, 1);
    a.pose0 = [0.0, -0.6, std::f64::consts::FRAC_PI_2];
    let mut b = robot(Platform::Omnidirectional, 1);
    b.pose0 = [0.0, 0.6, std::f64::consts::FRAC_PI_2];
    cfg.push_robot(a).unwrap();
    cfg.push_robot(b).unwrap();
    cfg.formation.shape[0] = [1.2, std::f64::consts::FRAC_PI_2, 0.0];
    cfg.trajectory = Trajectory::hold([0.0, 0.8, 0.55]);
    cfg
}
