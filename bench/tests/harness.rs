//! The harnesses measure what they claim: the C API and the FMU give the core's
//! commands bit for bit, and the generated fleets run in closed loop.
#![allow(
    clippy::unwrap_used,
    clippy::indexing_slicing,
    clippy::needless_range_loop,
    clippy::neg_cmp_op_on_partial_ord
)]
use comanip_bench::*;
use comanip_core::{Controller, Output, Plant};

fn fleets() -> Vec<(String, comanip_fleet::Fleet, String)> {
    let mut v = Vec::new();
    for n in comanip_fleet::REFERENCE_FLEETS {
        let (f, t) = reference_fleet(n);
        v.push((n.to_string(), f, t));
    }
    for m in [2, 4, 8, 16] {
        for mode in ["paper", "robust"] {
            let (f, t) = generated_fleet(m, false, mode);
            v.push((format!("gen-{m}-{mode}"), f, t));
        }
    }
    let (f, t) = generated_fleet(16, true, "robust");
    v.push(("gen-16-dual".into(), f, t));
    v
}

#[test]
fn generated_fleets_converge_in_closed_loop() {
    for (name, f, _) in fleets() {
        let mut ctl = Controller::new(f.config).unwrap();
        let mut plant = Plant::new(f.config, 1).unwrap();
        let t = native_loop(&mut ctl, &mut plant, 2000, 0.01);
        assert!((t - 20.0).abs() < 1e-6, "{name} stopped at {t}");
        let mut out = Output::zero();
        ctl.step(t, plant.states(), None, &mut out).unwrap();
        let e = out.error[..f.config.n_zeta()]
            .iter()
            .fold(0.0f64, |a, x| a.max(x.abs()));
        println!(
            "{name}: M = {}, max |error| after 20 s = {e:.2e}",
            f.config.n_ee()
        );
        if name.starts_with("gen") {
            assert!(e < 0.1, "{name}: error {e}");
        }
    }
}

#[test]
fn capi_and_fmu_give_the_core_commands() {
    for (name, f, text) in fleets() {
        let states = warm_states(&f.config, 50);
        let mut ctl = Controller::new(f.config).unwrap();
        let mut out = Output::zero();
        ctl.step(0.0, &states, None, &mut out).unwrap();
        let n = f.config.n_robots;
        let mut c = CapiStep::<f64>::new(&f.config, &states);
        assert_eq!(c.step(0.0), comanip_capi::comanip_status::COMANIP_OK);
        assert_eq!(&c.commands()[..], &out.commands[..n], "{name}");
        let mut fm = FmuStep::new(&name, &text, &states);
        assert_eq!(fm.period(0.01, false), 0, "{name}");
        // Command outputs in table order: u, omega, (u_lat | delta), dq — compare as a set.
        let mut want: Vec<f64> = out.commands[..n]
            .iter()
            .zip(f.config.robots())
            .flat_map(|(c, r)| {
                let mut v = vec![c.u, c.omega];
                match r.platform {
                    comanip_core::Platform::Omnidirectional => v.push(c.u_lat),
                    comanip_core::Platform::CarLike => v.push(c.delta),
                    _ => {}
                }
                v.extend(c.dq[..r.n_arms].iter().flatten());
                v
            })
            .collect();
        let mut got = fm.out[..fm.cmd_vr.len()].to_vec();
        want.sort_by(f64::total_cmp);
        got.sort_by(f64::total_cmp);
        assert_eq!(got, want, "{name}");
    }
}

#[test]
fn capi_f32_keeps_stepping() {
    let (f, _) = reference_fleet("paper-2");
    let states = warm_states(&f.config, 100);
    let mut c = CapiStep::<f32>::new(&f.config, &cast_states::<f32>(&states));
    let mut t = 0.0f32;
    for k in 0..100_000 {
        t += 0.01;
        let s = c.step(t);
        assert_eq!(
            s,
            comanip_capi::comanip_status::COMANIP_OK,
            "step {k} t {t}"
        );
    }
}

#[test]
fn sizes_of_what_a_step_copies() {
    use std::mem::size_of;
    println!(
        "FleetConfig<f64> {} B, Output<f64> {} B, Controller<f64> {} B, RobotState<f64> {} B",
        size_of::<comanip_core::FleetConfig<f64>>(),
        size_of::<Output<f64>>(),
        size_of::<Controller<f64>>(),
        size_of::<comanip_core::RobotState<f64>>()
    );
}

/// A copy of the core's Jacobi loop (`linalg::min_eigenvalue`: rotations in
/// Rutishauser's form, stopping at an off-diagonal sum of ε times the diagonal's) that
/// counts sweeps, on a matrix the robust mode hands it (J W⁻¹ Jᵀ of a robot along the
/// closed loop): how many sweeps a call costs when it runs (only near a singularity),
/// for the FLOP count of docs/BENCHMARKS.md. Its eigenvalue must be the core's, bit for
/// bit, so the copy cannot drift from the core unnoticed.
#[test]
fn jacobi_sweeps_used_by_robust_mode() {
    fn sweeps<const N: usize>(a: [[f64; N]; N]) -> (usize, f64) {
        let mut m = a;
        let mut used = 10;
        for sweep in 0..8 {
            let (mut off, mut diag) = (0.0f64, 0.0f64);
            for p in 0..N {
                diag += m[p][p].abs();
                for q in (p + 1)..N {
                    off += m[p][q].abs();
                }
            }
            if !(off > f64::EPSILON * diag) {
                used = sweep;
                break;
            }
            for p in 0..N {
                for q in (p + 1)..N {
                    let apq = m[p][q];
                    if apq == 0.0 {
                        continue;
                    }
                    let theta = (m[q][q] - m[p][p]) / (2.0 * apq);
                    let t = if theta.abs() > 1e15 {
                        0.5 / theta
                    } else {
                        let sgn = if theta < 0.0 { -1.0 } else { 1.0 };
                        sgn / (theta.abs() + (theta * theta + 1.0).sqrt())
                    };
                    let c = 1.0 / (t * t + 1.0).sqrt();
                    let s = t * c;
                    let tau = s / (1.0 + c);
                    m[p][p] += -(t * apq);
                    m[q][q] += t * apq;
                    (m[p][q], m[q][p]) = (0.0, 0.0);
                    for r in (0..N).filter(|&r| r != p && r != q) {
                        let (g, h) = (m[r][p], m[r][q]);
                        let (rp, rq) = (g - s * (h + g * tau), h + s * (g - h * tau));
                        (m[r][p], m[p][r], m[r][q], m[q][r]) = (rp, rp, rq, rq);
                    }
                }
            }
        }
        let lo = (1..N).fold(m[0][0], |lo, i| if m[i][i] < lo { m[i][i] } else { lo });
        (used, lo)
    }
    let (f, _) = reference_fleet("paper-3");
    let states = warm_states(&f.config, 200);
    let mut ctl = Controller::new(f.config).unwrap();
    let mut out = Output::zero();
    ctl.step(2.0, &states, None, &mut out).unwrap();
    // J W⁻¹ Jᵀ of robot 1 (unicycle, W = diag(5, 5, 1, 1, 1, 1)).
    let r = &f.config.robots()[0];
    let k = comanip_core::robot::arm_kinematics(
        r.height,
        &r.arms()[0],
        &states[0].pose,
        &states[0].q[0],
    );
    let cols = k.jacobian(r.platform, &r.arms()[0], 0);
    let w = [0.2, 0.2, 1.0, 1.0, 1.0, 1.0];
    let mut a = [[0.0; 3]; 3];
    for (i, row) in a.iter_mut().enumerate() {
        for (j, x) in row.iter_mut().enumerate() {
            *x = (0..6).map(|c| cols[c][i] * w[c] * cols[c][j]).sum();
        }
    }
    let (n, lo) = sweeps(a);
    let core = comanip_core::linalg::min_eigenvalue(&nalgebra::Matrix3::from_fn(|i, j| a[i][j]));
    assert_eq!(
        lo.to_bits(),
        core.to_bits(),
        "the copy is the core's iteration"
    );
    println!(
        "Jacobi sweeps to the core's stopping test on a 3x3 J W^-1 J^T: {n} (10: not stopped)"
    );
}
