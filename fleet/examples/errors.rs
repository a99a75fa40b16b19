//! Prints the closed-loop formation errors of fleet files over time:
//! `cargo run -p comanip-fleet --example errors -- examples/fleets/*.toml`.
use std::path::Path;

fn main() {
    for arg in std::env::args().skip(1) {
        let fleet = match comanip_fleet::load(Path::new(&arg)) {
            Ok(f) => f,
            Err(e) => {
                eprintln!("{arg}: {e}");
                std::process::exit(1);
            }
        };
        for w in &fleet.warnings {
            eprintln!("{arg}: warning: {w}");
        }
        let m = fleet.config.n_ee();
        match comanip_fleet::simulate(&fleet, fleet.step(), fleet.duration()) {
            Ok(samples) => {
                println!("{} (M = {m}, {} s)", fleet.name, fleet.duration());
                let mut worst_pos = 0.0f64;
                let mut worst_ang = 0.0f64;
                for s in &samples {
                    let e = &s.output.error;
                    let pos = (0..3 * m)
                        .filter(|i| *i < 3 || i % 3 == 0)
                        .map(|i| e[i].abs())
                        .fold(0.0, f64::max);
                    let ang = (3..3 * m)
                        .filter(|i| i % 3 != 0)
                        .map(|i| e[i].abs())
                        .fold(0.0, f64::max);
                    if s.t >= 30.0 {
                        worst_pos = worst_pos.max(pos);
                        worst_ang = worst_ang.max(ang);
                    }
                    if (s.t * 100.0).round() as i64 % 1000 == 0 {
                        println!(
                            "  t={:6.1} pos/dist {:9.2e} m  ang {:9.2e} rad  V {:9.2e} status {}",
                            s.t, pos, ang, s.output.lyapunov, s.output.status.0
                        );
                    }
                }
                println!("  worst after 30 s: {worst_pos:.2e} m, {worst_ang:.2e} rad");
                let last = samples.last().map(|s| &s.states);
                for (i, r) in fleet.config.robots().iter().enumerate() {
                    for (j, a) in r.arms().iter().enumerate() {
                        let worst_dev = samples
                            .iter()
                            .map(|s| {
                                (0..4)
                                    .map(|k| (s.states[i].q[j][k] - a.q_nominal[k]).abs())
                                    .fold(0.0, f64::max)
                            })
                            .fold(0.0, f64::max);
                        let reach = last
                            .map(|st| comanip_core::robot::arm_reach(&a.links, &st[i].q[j]))
                            .unwrap_or(0.0);
                        let max_reach = a.links[1] + a.links[2] + a.links[3];
                        println!(
                            "  robot {} arm {}: final reach {reach:.3} of {max_reach:.3} m, worst |q - q_nom| {worst_dev:.3} rad",
                            i + 1,
                            j + 1
                        );
                    }
                }
            }
            Err(e) => println!("{}: {e}", fleet.name),
        }
    }
}
