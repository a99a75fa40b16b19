//! The kinds a fleet file chooses by name: platform, trajectory, formation weighting,
//! θ mode and control mode. The index of a value is its number in the C API.

use crate::fields::choice;

choice! {
    /// Mobile platform kind (DESIGN §2).
    pub enum Platform {
        /// Differential drive: inputs `u` (m/s), `ω` (rad/s).
        Unicycle = "unicycle",
        /// Ackermann steering (rear-axle reference): inputs `u` (m/s), `δ` (rad).
        CarLike = "car-like",
        /// Holonomic: inputs `u`, `u_lat` (m/s), `ω` (rad/s).
        Omnidirectional = "omnidirectional",
    }
}

impl Platform {
    /// Number of platform velocity inputs the controller solves for:
    /// 2 (`u, ω`) for unicycle and car-like, 3 (`u, u_lat, ω`) for omnidirectional.
    pub const fn inputs(self) -> usize {
        match self {
            Platform::Omnidirectional => 3,
            Platform::Unicycle | Platform::CarLike => 2,
        }
    }
}

choice! {
    /// Trajectory of the point of interest (DESIGN §5).
    pub enum TrajectoryKind {
        /// `P_d = center`.
        Hold = "hold",
        /// `P_d = center + velocity·t`.
        Line = "line",
        /// `P_d = center + R [cos wt, sin wt, 0]`, `w = 2π/period`.
        Circle = "circle",
        /// Gerono lemniscate `P_d = center + [R sin wt, R sin wt cos wt, 0]`.
        FigureEight = "figure-eight",
        /// ζ_d and ζ̇_d are supplied by the caller at every step.
        External = "external",
    }
}

choice! {
    /// Weighting of the formation chain (DESIGN §3).
    pub enum Weighting {
        /// α_k = ½ (the paper's midpoint).
        Midpoint = "midpoint",
        /// α_k = 1/(k+1): the point of interest is the centroid of all end-effectors.
        Centroid = "centroid",
    }
}

choice! {
    /// How the desired θ_k are produced (DESIGN §5).
    pub enum ThetaMode {
        /// θ_k = shape θ_k.
        Fixed = "fixed",
        /// θ_k = path heading χ + shape θ_k.
        Tangent = "tangent",
    }
}

choice! {
    /// Control mode (DESIGN §4.4, §4.5).
    pub enum ControlMode {
        /// The law as the paper writes it: W = I, λ = 0, ν = 0, steering clamped after the solve.
        Paper = "paper",
        /// Weights, variable damping, null-space terms, car-like clamp-and-resolve, limits.
        Robust = "robust",
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fields::ChoiceSlot;

    #[test]
    fn names_and_indices_round_trip() {
        for (i, p) in Platform::ALL.iter().enumerate() {
            assert_eq!(*p as usize, i);
            assert_eq!(Platform::from_index(i), Some(*p));
            assert_eq!(Platform::NAMES[i], p.name());
        }
        assert_eq!(TrajectoryKind::from_index(5), None);
        let mut m = ControlMode::Paper;
        assert!(m.set_index(1));
        assert_eq!(m, ControlMode::Robust);
        assert!(!m.set_index(2));
        assert_eq!(
            m,
            ControlMode::Robust,
            "an out-of-range index leaves the value"
        );
        assert_eq!(Platform::CarLike.name(), "car-like");
        assert_eq!(TrajectoryKind::FigureEight.name(), "figure-eight");
    }
}
