//! The native closed loop on the four reference fleets (DESIGN §8): convergence bars,
//! what `robust` buys over `paper`, and f32 against f64.
use comanip_core::{robot::arm_reach, ControlMode, Platform};
use comanip_fleet::{load, simulate, simulate_config, Fleet};

fn fleet(name: &str) -> Fleet {
    load(&comanip_fleet::reference_fleet_path(
        std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/..")),
        name,
    ))
    .unwrap()
}

/// Worst |error| after `from` seconds: (positions and distances in m, angles in rad).
fn worst_errors(f: &Fleet, from: f64) -> (f64, f64) {
    let m = f.config.n_ee();
    let samples = simulate(f, f.step(), f.duration()).unwrap();
    let mut worst = (0.0f64, 0.0f64);
    for s in samples.iter().filter(|s| s.t >= from) {
        for (i, e) in s.output.error.iter().take(3 * m).enumerate() {
            if i < 3 || i % 3 == 0 {
                worst.0 = worst.0.max(e.abs());
            } else {
                worst.1 = worst.1.max(e.abs());
            }
        }
    }
    worst
}

#[test]
fn reference_fleets_converge_and_hold_the_formation_for_three_laps() {
    for name in comanip_fleet::REFERENCE_FLEETS {
        let f = fleet(name);
        use comanip_core::TrajectoryKind as K;
        let t = f.config.trajectory;
        assert!(
            matches!(t.kind, K::Circle | K::FigureEight),
            "{name}: reference fleets follow closed paths"
        );
        let period = t.period;
        assert!(
            f.duration() >= 3.0 * period,
            "{name}: run at least three laps"
        );
        let car = f
            .config
            .robots()
            .iter()
            .any(|r| r.platform == Platform::CarLike);
        let bar = if car { 0.03 } else { 0.01 };
        // It starts off the formation …
        let first = simulate(&f, f.step(), 0.0).unwrap();
        let e0 = first[0]
            .output
            .error
            .iter()
            .take(3 * f.config.n_ee())
            .fold(0.0f64, |a, e| a.max(e.abs()));
        assert!(e0 > 0.05, "{name}: must start off the formation ({e0})");
        // … and converges.
        let (pos, ang) = worst_errors(&f, 30.0);
        println!("{name}: worst after 30 s: {pos:.2e} m, {ang:.2e} rad");
        assert!(pos < bar, "{name}: position/distance error {pos} m");
        assert!(ang < 0.01, "{name}: angle error {ang} rad");
    }
}

/// Worst arm stretch (reach / max reach) and joint deviation from nominal after 30 s.
fn arm_drift(f: &Fleet) -> (f64, f64) {
    let samples = simulate(f, f.step(), f.duration()).unwrap();
    let mut worst = (0.0f64, 0.0f64);
    for s in samples.iter().filter(|s| s.t >= 30.0) {
        for (i, r) in f.config.robots().iter().enumerate() {
            for (j, a) in r.arms().iter().enumerate() {
                let q = s.states[i].q[j];
                let stretch = arm_reach(&a.links, &q) / (a.links[1] + a.links[2] + a.links[3]);
                worst.0 = worst.0.max(stretch);
                for (qk, qn) in q.iter().zip(&a.q_nominal) {
                    worst.1 = worst.1.max((qk - qn).abs());
                }
            }
        }
    }
    worst
}

#[test]
fn robust_mode_keeps_arms_near_their_posture_where_paper_mode_drifts() {
    for name in ["paper-3", "dual-arm"] {
        let mut f = fleet(name);
        f.config.simulation.duration = 600.0; // ten laps
        let (stretch_r, dev_r) = arm_drift(&f);
        f.config.control.mode = ControlMode::Paper;
        let (stretch_p, dev_p) = arm_drift(&f);
        println!("{name}: robust stretch {stretch_r:.3} dev {dev_r:.3}; paper stretch {stretch_p:.3} dev {dev_p:.3}");
        assert!(
            stretch_r < 0.96 && dev_r < 0.6,
            "{name}: robust arms drifted"
        );
        assert!(
            stretch_p > 0.97,
            "{name}: paper mode was expected to stretch its arms"
        );
        assert!(dev_p > 2.0 * dev_r);
    }
}

#[test]
fn f32_and_f64_runs_agree_within_a_millimetre() {
    for name in ["paper-4", "dual-arm"] {
        let f = fleet(name);
        let a = simulate_config::<f64>(&f.config, f.step(), f.duration()).unwrap();
        let b = simulate_config::<f32>(&f.config, f.step(), f.duration()).unwrap();
        let m = f.config.n_ee();
        let mut worst = 0.0f64;
        for (x, y) in a.iter().zip(&b) {
            for e in 0..m {
                for ax in 0..3 {
                    worst = worst.max((x.2.ee[e][ax] - f64::from(y.2.ee[e][ax])).abs());
                }
            }
        }
        println!("{name}: worst f32 vs f64 end-effector difference {worst:.2e} m");
        assert!(worst < 1e-3, "{name}: {worst} m");
    }
}
