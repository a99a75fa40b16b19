//! The planner's analytic ζ̇_d (DESIGN §5) against central finite differences of ζ_d.
#![allow(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::indexing_slicing,
    clippy::panic,
    clippy::needless_range_loop
)] // test code: index loops mirror the maths
mod common;
use comanip_core::planning::desired;
use comanip_core::*;

#[test]
fn analytic_derivatives_match_finite_differences() {
    let c = [0.3, -0.2, 0.55];
    let trajectories = [
        Trajectory::hold(c),
        Trajectory::line(c, [0.1, -0.05, 0.01]),
        Trajectory::circle(c, 2.0, 60.0),
        Trajectory::figure_eight(c, 1.5, 40.0),
    ];
    let m = 4;
    for traj in trajectories {
        for theta in [ThetaMode::Fixed, ThetaMode::Tangent] {
            let mut f = FleetConfig::<f64>::empty().formation;
            f.theta = theta;
            f.shape[0] = [1.2, std::f64::consts::FRAC_PI_2, 0.0];
            f.shape[1] = [0.8, 0.0, 0.1];
            f.shape[2] = [1.0, 3.0, -0.2];
            for i in 0..200 {
                let t = i as f64 * 0.37;
                let eps = 1e-6;
                let (mut z, mut zd) = ([0.0; MAX_ZETA], [0.0; MAX_ZETA]);
                let (mut zp, mut zm, mut scratch) =
                    ([0.0; MAX_ZETA], [0.0; MAX_ZETA], [0.0; MAX_ZETA]);
                desired(&traj, &f, m, t, &mut z, &mut zd);
                desired(&traj, &f, m, t + eps, &mut zp, &mut scratch);
                desired(&traj, &f, m, t - eps, &mut zm, &mut scratch);
                for k in 0..3 * m {
                    let mut diff = zp[k] - zm[k];
                    if k >= 3 && k % 3 != 0 {
                        diff = Real::wrap_angle(diff);
                    }
                    let fd = diff / (2.0 * eps);
                    assert!(
                        (fd - zd[k]).abs() < 1e-6,
                        "{traj:?} {theta:?} t={t} component {k}: fd {fd} vs {}",
                        zd[k]
                    );
                    if k >= 3 && k % 3 != 0 {
                        assert!(z[k] > -std::f64::consts::PI && z[k] <= std::f64::consts::PI);
                    }
                }
            }
        }
    }
}

#[test]
fn hold_has_zero_heading_and_circle_heading_is_tangent() {
    let f = {
        let mut f = FleetConfig::<f64>::empty().formation;
        f.shape[0] = [1.0, 0.5, 0.0];
        f
    };
    let (mut z, mut zd) = ([0.0; MAX_ZETA], [0.0; MAX_ZETA]);
    desired(
        &Trajectory::hold([1.0, 2.0, 0.5]),
        &f,
        2,
        3.0,
        &mut z,
        &mut zd,
    );
    assert_eq!(&z[..6], &[1.0, 2.0, 0.5, 1.0, 0.5, 0.0]);
    assert!(zd[..6].iter().all(|x| *x == 0.0));
    let circle = Trajectory::circle([0.0; 3], 2.0, 60.0);
    desired(&circle, &f, 2, 0.0, &mut z, &mut zd);
    // At t = 0 the circle moves along +y: χ = π/2, θ = χ + 0.5.
    assert!((z[4] - (std::f64::consts::FRAC_PI_2 + 0.5)).abs() < 1e-12);
    assert!((zd[4] - std::f64::consts::TAU / 60.0).abs() < 1e-12);
}
