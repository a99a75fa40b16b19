//! Robustness of the closed loop: generous bounds on the steady formation
//! error of the reference fleets under model errors, measurement noise, a one-step
//! delay, actuator limits and a velocity disturbance. The full table is
//! `cargo xtask robustness` → docs/ROBUSTNESS.md; the simulation is `robustness/sim.rs`.
#![allow(clippy::unwrap_used, clippy::indexing_slicing)] // test code
#[path = "robustness/sim.rs"]
mod sim;

fn fleet(name: &str) -> comanip_fleet::Fleet {
    comanip_fleet::load(&comanip_fleet::reference_fleet_path(
        std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/..")),
        name,
    ))
    .unwrap()
}

/// Generous bounds (m, rad) on the steady (last-lap) error: about 2–10 times what the
/// study measures (docs/ROBUSTNESS.md), below what a lost formation looks like.
fn bound(scenario: &str) -> (f64, f64) {
    match scenario {
        "nominal" => (0.02, 0.05),
        "noise" | "delay" | "actuators" => (0.02, 0.05),
        "model" | "disturbance" => (0.12, 0.25),
        _ => (0.2, 0.35), // all at once
    }
}

fn check(name: &str, scenarios: &[&str]) {
    let f = fleet(name);
    let duration = f.duration();
    for s in scenarios {
        let r = sim::run(&f.config, f.step(), duration, &sim::Perturbation::of(s), 7);
        let (bl, ba) = bound(s);
        eprintln!("{name} {s}: {r:?}");
        assert_eq!(r.failed_steps, 0, "{name} {s}: controller errors");
        assert!(
            r.steady_len <= bl && r.steady_ang <= ba,
            "{name} {s}: steady error {:.4} m / {:.4} rad above {bl} / {ba}",
            r.steady_len,
            r.steady_ang
        );
    }
}

#[test]
fn paper_2_is_robust() {
    check("paper-2", &sim::SCENARIOS);
}

#[test]
fn paper_3_with_a_car_is_robust() {
    check("paper-3", &sim::SCENARIOS);
}

#[test]
fn paper_4_is_robust() {
    check("paper-4", &sim::SCENARIOS);
}

#[test]
fn dual_arm_is_robust() {
    check("dual-arm", &sim::SCENARIOS);
}

#[test]
fn the_study_is_deterministic() {
    let f = fleet("paper-2");
    let p = sim::Perturbation::of("all");
    let a = sim::run(&f.config, f.step(), 5.0, &p, 3);
    let b = sim::run(&f.config, f.step(), 5.0, &p, 3);
    assert_eq!(a.steady_len.to_bits(), b.steady_len.to_bits());
}
