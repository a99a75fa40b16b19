//! Task-planning layer (DESIGN §5): the desired formation ζ_d(t) and its analytic
//! derivative ζ̇_d(t) for hold, line, circle and figure-eight paths, with fixed or
//! tangent θ.

use crate::config::{FormationConfig, Trajectory};
use crate::kinds::{ThetaMode, TrajectoryKind};
use crate::scalar::Real;

/// Position, velocity and acceleration of the point of interest at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PathPoint<T> {
    /// P_d, m.
    pub p: [T; 3],
    /// Ṗ_d, m/s.
    pub v: [T; 3],
    /// P̈_d, m/s².
    pub a: [T; 3],
}

/// The point of interest of a trajectory at time `t` (s). `External` gives zeros.
pub fn path<T: Real>(traj: &Trajectory<T>, t: T) -> PathPoint<T> {
    let z = T::ZERO;
    let (center, velocity, radius, period) = (traj.center, traj.velocity, traj.radius, traj.period);
    match traj.kind {
        TrajectoryKind::Hold => PathPoint {
            p: center,
            v: [z; 3],
            a: [z; 3],
        },
        TrajectoryKind::Line => PathPoint {
            p: [
                center[0] + velocity[0] * t,
                center[1] + velocity[1] * t,
                center[2] + velocity[2] * t,
            ],
            v: velocity,
            a: [z; 3],
        },
        TrajectoryKind::Circle => {
            let w = T::TWO * T::PI / period;
            let (s, c) = Real::sin_cos(w * t);
            PathPoint {
                p: [center[0] + radius * c, center[1] + radius * s, center[2]],
                v: [-radius * w * s, radius * w * c, z],
                a: [-radius * w * w * c, -radius * w * w * s, z],
            }
        }
        TrajectoryKind::FigureEight => {
            // P = c + [R sin wt, R sin wt cos wt] = c + [R sin wt, (R/2) sin 2wt].
            let w = T::TWO * T::PI / period;
            let (s, c) = Real::sin_cos(w * t);
            let (s2, c2) = Real::sin_cos(T::TWO * w * t);
            PathPoint {
                p: [
                    center[0] + radius * s,
                    center[1] + radius * s * c,
                    center[2],
                ],
                v: [radius * w * c, radius * w * c2, z],
                a: [-radius * w * w * s, -T::TWO * radius * w * w * s2, z],
            }
        }
        TrajectoryKind::External => PathPoint {
            p: [z; 3],
            v: [z; 3],
            a: [z; 3],
        },
    }
}

/// Path heading χ = atan2(Ṗy, Ṗx) and its rate χ̇ (DESIGN §5); both 0 where the
/// planar speed is 0.
pub fn heading<T: Real>(pp: &PathPoint<T>) -> (T, T) {
    let [vx, vy, _] = pp.v;
    let [ax, ay, _] = pp.a;
    let v2 = vx * vx + vy * vy;
    if !(v2 > T::ZERO) {
        return (T::ZERO, T::ZERO);
    }
    (Real::atan2(vy, vx), (vx * ay - vy * ax) / v2)
}

/// Writes ζ_d(t) and ζ̇_d(t) for `m` end-effectors into the first 3m entries of
/// `zeta_d` and `zeta_d_dot` (DESIGN §5); desired angles are wrapped to (−π, π].
pub fn desired<T: Real>(
    traj: &Trajectory<T>,
    formation: &FormationConfig<T>,
    m: usize,
    t: T,
    zeta_d: &mut [T],
    zeta_d_dot: &mut [T],
) {
    let pp = path(traj, t);
    let (chi, chi_dot) = match formation.theta {
        ThetaMode::Tangent => heading(&pp),
        ThetaMode::Fixed => (T::ZERO, T::ZERO),
    };
    let shapes = formation.shape.iter().take(m.saturating_sub(1));
    let values = pp.p.into_iter().chain(
        shapes
            .clone()
            .flat_map(|s| [s[0], Real::wrap_angle(s[1] + chi), Real::wrap_angle(s[2])]),
    );
    for (z, v) in zeta_d.iter_mut().zip(values) {
        *z = v;
    }
    let rates =
        pp.v.into_iter()
            .chain(shapes.flat_map(|_| [T::ZERO, chi_dot, T::ZERO]));
    for (z, v) in zeta_d_dot.iter_mut().zip(rates) {
        *z = v;
    }
}
