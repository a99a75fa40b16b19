//! Conditions a controller step met (DESIGN §10): bit flags, none of them an error.

/// Conditions the controller met in one step (bit flags; none of them is an error).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Status(pub u8);

impl Status {
    /// Robust mode: variable damping engaged for some robot (σ_min(J W^-½) < ε).
    pub const DAMPED: u8 = 1;
    /// A car-like robot's yaw rate or steering angle was clamped.
    pub const STEER_CLAMPED: u8 = 2;
    /// Robust mode: some robot's command was scaled down to its velocity limits.
    pub const LIMITED: u8 = 4;
    /// The measured formation is near rank loss of J_F⁻¹ (d_k or |cos φ_k| < 1e-3).
    pub const NEAR_SINGULAR: u8 = 8;
    /// Robust mode: some joint was held at its range bound (or braking bound) and the
    /// other inputs re-solved.
    pub const JOINT_LIMITED: u8 = 16;
    /// Robust mode: some command's change over the period was limited (acceleration,
    /// yaw acceleration, joint acceleration or steering-rate limit).
    pub const ACCEL_LIMITED: u8 = 32;
    /// Decentralized: a robot controller had no reference newer than its timeout and
    /// is bringing its robot to a stop (DESIGN §12).
    pub const REFERENCE_STALE: u8 = 64;

    /// True when flag `bit` is set.
    pub fn has(self, bit: u8) -> bool {
        self.0 & bit != 0
    }
    /// Sets flag `bit`.
    pub fn set(&mut self, bit: u8) {
        self.0 |= bit;
    }
    /// Sets every flag set in `other`.
    pub fn merge(&mut self, other: Status) {
        self.0 |= other.0;
    }
}
