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
    let mut rows = zeta_d
        .chunks_exact_mut(3)
        .zip(zeta_d_dot.chunks_exact_mut(3));
    if let Some((z, r)) = rows.next() {
        fill(z, pp.p);
        fill(r, pp.v);
    }
    for (s, (z, r)) in shapes.zip(rows) {
        fill(
            z,
            [s[0], Real::wrap_angle(s[1] + chi), Real::wrap_angle(s[2])],
        );
        fill(r, [T::ZERO, chi_dot, T::ZERO]);
    }
}

/// Copies the three entries of `src` into `dst` (a row of ζ).
fn fill<T: Copy>(dst: &mut [T], src: [T; 3]) {
    for (d, s) in dst.iter_mut().zip(src) {
        *d = s;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use core::f64::consts::PI;

    #[test]
    fn figure_eight_has_the_period_and_shape_of_a_lemniscate() {
        let tr = Trajectory::figure_eight([1.0, -1.0, 0.5], 2.0, 8.0);
        let at = |t: f64| path(&tr, t).p;
        // one lap per period, through the centre twice (t = 0, T/2)
        assert_eq!(at(0.0), [1.0, -1.0, 0.5]);
        let half = at(4.0);
        assert!((half[0] - 1.0).abs() < 1e-12 && (half[1] + 1.0).abs() < 1e-12);
        // x extremes ±R at T/4, 3T/4 with y back at the centre
        let q = at(2.0);
        assert!(
            (q[0] - 3.0).abs() < 1e-12 && (q[1] + 1.0).abs() < 1e-12,
            "{q:?}"
        );
        // y extreme R/2 at T/8: R sin(π/4) cos(π/4) = R/2
        let e = at(1.0);
        assert!((e[1] - (-1.0 + 1.0)).abs() < 1e-12, "{e:?}");
        let p = at(3.3);
        let lap = at(3.3 + 8.0);
        for k in 0..3 {
            assert!((p[k] - lap[k]).abs() < 1e-12);
        }
        let pp = path(&tr, 0.0);
        let w = 2.0 * PI / 8.0;
        assert!((pp.v[0] - 2.0 * w).abs() < 1e-12 && (pp.v[1] - 2.0 * w).abs() < 1e-12);
    }

    #[test]
    fn circle_and_line_positions() {
        let tr = Trajectory::circle([1.0, 2.0, 0.3], 0.5, 10.0);
        let p = path(&tr, 2.5).p; // a quarter lap
        assert!((p[0] - 1.0).abs() < 1e-12 && (p[1] - 2.5).abs() < 1e-12 && p[2] == 0.3);
        let tr = Trajectory::line([1.0, 2.0, 0.3], [0.1, -0.2, 0.05]);
        let pp = path(&tr, 2.0);
        assert_eq!(pp.p, [1.0 + 0.2, 2.0 - 0.4, 0.3 + 0.1]);
        assert_eq!(pp.v, [0.1, -0.2, 0.05]);
        assert_eq!(pp.a, [0.0; 3]);
        let ext = path(&Trajectory::<f64>::external(), 3.0);
        assert_eq!((ext.p, ext.v, ext.a), ([0.0; 3], [0.0; 3], [0.0; 3]));
    }

    #[test]
    fn desired_adds_the_heading_to_theta_only_in_tangent_mode() {
        let tr = Trajectory::line([0.0; 3], [0.0, 1.0, 0.0]); // heading π/2
        let mut f = FormationConfig::<f64>::default();
        f.shape[0] = [1.0, 3.0, 0.2];
        f.shape[1] = [2.0, -0.5, -3.5];
        f.theta = ThetaMode::Tangent;
        let (mut zd, mut zdd) = ([9.0; 12], [9.0; 12]);
        desired(&tr, &f, 3, 1.0, &mut zd, &mut zdd);
        let w = |x: f64| Real::wrap_angle(x);
        assert_eq!(
            &zd[..9],
            &[
                0.0,
                1.0,
                0.0,
                1.0,
                w(3.0 + PI / 2.0),
                0.2,
                2.0,
                PI / 2.0 - 0.5,
                w(-3.5)
            ]
        );
        assert_eq!(&zdd[..9], &[0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
        assert_eq!(&zd[9..], &[9.0; 3], "past 3m untouched");
        f.theta = ThetaMode::Fixed;
        desired(&tr, &f, 2, 1.0, &mut zd, &mut zdd);
        assert_eq!(zd[4], 3.0);
        // tangent θ̇ on a circle: the path's turn rate 2π/T
        let tr = Trajectory::circle([0.0; 3], 1.0, 10.0);
        f.theta = ThetaMode::Tangent;
        desired(&tr, &f, 2, 1.3, &mut zd, &mut zdd);
        assert!((zdd[4] - 2.0 * PI / 10.0).abs() < 1e-12, "{}", zdd[4]);
    }

    #[test]
    fn velocity_and_acceleration_are_the_derivatives_of_the_path() {
        let trs = [
            Trajectory::circle([1.0, 2.0, 0.3], 0.7, 9.0),
            Trajectory::figure_eight([1.0, -1.0, 0.5], 2.0, 8.0),
            Trajectory::line([0.1, 0.2, 0.3], [0.4, -0.5, 0.6]),
        ];
        let h = 1e-5;
        for tr in trs {
            for t in [0.3, 1.7, 5.2] {
                let (a, b, c) = (path(&tr, t - h), path(&tr, t), path(&tr, t + h));
                for k in 0..3 {
                    let v = (c.p[k] - a.p[k]) / (2.0 * h);
                    let acc = (c.v[k] - a.v[k]) / (2.0 * h);
                    assert!((v - b.v[k]).abs() < 1e-8, "{:?} t {t} v[{k}]", tr.kind);
                    assert!((acc - b.a[k]).abs() < 1e-8, "{:?} t {t} a[{k}]", tr.kind);
                }
                let (chi0, _) = heading(&a);
                let (chi1, rate) = heading(&b);
                let (chi2, _) = heading(&c);
                assert!((chi1 - f64::atan2(b.v[1], b.v[0])).abs() < 1e-15);
                let fd = Real::wrap_angle(chi2 - chi0) / (2.0 * h);
                assert!(
                    (fd - rate).abs() < 1e-6,
                    "{:?} t {t}: χ̇ {rate} vs {fd}",
                    tr.kind
                );
            }
        }
        // no planar speed: no heading
        let pp = PathPoint {
            p: [0.0; 3],
            v: [0.0, 0.0, 1.0],
            a: [1.0, 1.0, 0.0],
        };
        assert_eq!(heading(&pp), (0.0, 0.0));
    }
}
