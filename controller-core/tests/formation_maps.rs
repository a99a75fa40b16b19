//! The virtual structure (DESIGN §3): round trips, J_F⁻¹ against finite differences
//! of f⁻¹, and J_F⁻¹·J_F = I, both weightings, M = 2..8.
#![allow(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::indexing_slicing,
    clippy::panic,
    clippy::needless_range_loop
)] // test code: index loops mirror the maths
mod common;
use comanip_core::formation::{Formation, Points};
use comanip_core::*;
use common::*;

fn random_zeta(rng: &mut Rng, m: usize) -> [f64; MAX_ZETA] {
    let mut z = [0.0; MAX_ZETA];
    z[0] = rng.uniform(-3.0, 3.0);
    z[1] = rng.uniform(-3.0, 3.0);
    z[2] = rng.uniform(0.2, 1.0);
    for k in 1..m {
        z[3 * k] = rng.uniform(0.2, 2.0);
        z[3 * k + 1] = rng.uniform(-3.1, 3.1);
        z[3 * k + 2] = rng.uniform(-1.3, 1.3);
    }
    z
}

fn formations() -> impl Iterator<Item = Formation> {
    (2..=8).flat_map(|m| {
        [Weighting::Midpoint, Weighting::Centroid]
            .into_iter()
            .map(move |weighting| Formation { m, weighting })
    })
}

#[test]
fn forward_of_inverse_is_identity() {
    let mut rng = Rng::new(1);
    for f in formations() {
        for _ in 0..50 {
            let z = random_zeta(&mut rng, f.m);
            let mut h: Points<f64> = [[0.0; 3]; MAX_EE];
            f.inverse(&z, &mut h);
            let mut z2 = [0.0; MAX_ZETA];
            f.forward(&h, &mut z2).unwrap();
            for i in 0..3 * f.m {
                assert!(
                    (z[i] - z2[i]).abs() < 1e-12,
                    "{f:?} component {i}: {} vs {}",
                    z[i],
                    z2[i]
                );
            }
            // and the other way round: f⁻¹(f(x)) = x
            let mut h2: Points<f64> = [[0.0; 3]; MAX_EE];
            f.inverse(&z2, &mut h2);
            for e in 0..f.m {
                for ax in 0..3 {
                    assert!((h[e][ax] - h2[e][ax]).abs() < 1e-12);
                }
            }
        }
    }
}

#[test]
fn centroid_weighting_puts_p_at_the_centroid() {
    let mut rng = Rng::new(2);
    for m in 2..=8 {
        let f = Formation {
            m,
            weighting: Weighting::Centroid,
        };
        let mut h: Points<f64> = [[0.0; 3]; MAX_EE];
        for p in h.iter_mut().take(m) {
            *p = [
                rng.uniform(-2.0, 2.0),
                rng.uniform(-2.0, 2.0),
                rng.uniform(0.0, 1.0),
            ];
        }
        let mut z = [0.0; MAX_ZETA];
        f.forward(&h, &mut z).unwrap();
        for ax in 0..3 {
            let c: f64 = h.iter().take(m).map(|p| p[ax]).sum::<f64>() / m as f64;
            assert!((z[ax] - c).abs() < 1e-12);
        }
    }
}

#[test]
fn inverse_jacobian_matches_finite_differences_and_inverts_jf() {
    let mut rng = Rng::new(3);
    for f in formations() {
        for _ in 0..10 {
            let z = random_zeta(&mut rng, f.m);
            let n = 3 * f.m;
            let mut h: Points<f64> = [[0.0; 3]; MAX_EE];
            f.inverse(&z, &mut h);
            for col in 0..n {
                let mut unit = [0.0; MAX_ZETA];
                unit[col] = 1.0;
                let mut xdot: Points<f64> = [[0.0; 3]; MAX_EE];
                f.inverse_jacobian_apply(&z, &unit, &mut xdot);
                // Central finite difference of f⁻¹ along ζ_col.
                let eps = 1e-6;
                let (mut zp, mut zm) = (z, z);
                zp[col] += eps;
                zm[col] -= eps;
                let (mut hp, mut hm): (Points<f64>, Points<f64>) =
                    ([[0.0; 3]; MAX_EE], [[0.0; 3]; MAX_EE]);
                f.inverse(&zp, &mut hp);
                f.inverse(&zm, &mut hm);
                for e in 0..f.m {
                    for ax in 0..3 {
                        let fd = (hp[e][ax] - hm[e][ax]) / (2.0 * eps);
                        assert!(
                            (fd - xdot[e][ax]).abs() < 1e-7,
                            "{f:?} col {col} ee {e} ax {ax}"
                        );
                    }
                }
                // J_F (J_F⁻¹ e_col) = e_col.
                let mut back = [0.0; MAX_ZETA];
                f.jacobian_apply(&h, &xdot, &mut back).unwrap();
                for i in 0..n {
                    let want = if i == col { 1.0 } else { 0.0 };
                    assert!(
                        (back[i] - want).abs() < 1e-9,
                        "{f:?} (J_F J_F⁻¹)[{i},{col}] = {}",
                        back[i]
                    );
                }
            }
        }
    }
}

#[test]
fn forward_map_reports_vertically_stacked_points() {
    let f = Formation {
        m: 3,
        weighting: Weighting::Midpoint,
    };
    let mut h: Points<f64> = [[0.0; 3]; MAX_EE];
    h[0] = [0.0, 0.0, 0.5];
    h[1] = [1.0, 0.0, 0.5];
    h[2] = [0.5, 0.0, 1.5]; // exactly above the midpoint of the first pair
    let mut z = [0.0; MAX_ZETA];
    assert_eq!(
        f.forward(&h, &mut z),
        Err(Error::FormationUndefined { k: 1 })
    );
    h[1] = h[0]; // d = 0
    assert_eq!(
        f.forward(&h, &mut z),
        Err(Error::FormationUndefined { k: 0 })
    );
}

#[test]
fn near_singular_formation_is_reported_not_failed() {
    let f = Formation {
        m: 2,
        weighting: Weighting::Midpoint,
    };
    let mut h: Points<f64> = [[0.0; 3]; MAX_EE];
    h[0] = [0.0, 0.0, 0.5];
    h[1] = [1e-4, 0.0, 1.5]; // φ → π/2
    let mut z = [0.0; MAX_ZETA];
    let cond = f.forward(&h, &mut z).unwrap();
    assert!(cond.near_singular);
    h[1] = [0.5, 0.5, 0.5];
    assert!(!f.forward(&h, &mut z).unwrap().near_singular);
}
