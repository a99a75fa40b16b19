//! Generated fleets of M = 2 … 16 end-effectors, the load of the scaling benchmarks
//! (host and firmware): the same fleet file text for a given M everywhere.

use crate::Fleet;
use comanip_core::{formation::Formation, planning, MAX_ZETA};

const LINKS: [f64; 4] = [0.10, 0.35, 0.30, 0.10];
const Q0: [f64; 4] = [0.0, 0.6, -0.9, 0.3];
const MOUNT_X: f64 = 0.2;
const PLATFORMS: [&str; 3] = ["unicycle", "omnidirectional", "car-like"];

fn robot_toml(i: usize, platform: &str, pose: [f64; 3], arms: &[([f64; 2], [f64; 4])]) -> String {
    let mut s = format!(
        "\n[[robot]]\nname = \"r{}\"\nplatform = \"{platform}\"\nheight = 0.30\npose = [{:.6}, {:.6}, {:.6}]\n",
        i + 1,
        pose[0],
        pose[1],
        pose[2]
    );
    if platform == "car-like" {
        s.push_str("wheelbase = 0.5\nmax_steer = 0.6\n");
    }
    for (mount, q) in arms {
        s.push_str(&format!(
            "  [[robot.arm]]\n  mount = [{}, {}]\n  links = [{}, {}, {}, {}]\n  q = [{:.6}, {}, {}, {}]\n",
            mount[0], mount[1], LINKS[0], LINKS[1], LINKS[2], LINKS[3], q[0], q[1], q[2], q[3]
        ));
    }
    s
}

/// A generated fleet of `m` end-effectors (2..=16) carrying one object around a
/// 3 m circle (centroid weighting, tangent θ): `m` single-arm robots cycling through
/// unicycle, omnidirectional and car-like platforms, or (`dual`) `m / 2`
/// omnidirectional dual-arm robots. Shape k: `d = 1 m` from the centroid of the
/// first k end-effectors at bearing `2πk/m` (per dual-arm robot, its second arm
/// 0.5 m across). Each robot starts a few centimetres and hundredths of a radian off
/// its place, as the reference scenarios do. `mode` is `paper` or `robust`.
pub fn generated_fleet_toml(m: usize, dual: bool, mode: &str) -> String {
    assert!((2..=16).contains(&m) && (!dual || m % 2 == 0));
    let mut shapes = Vec::new();
    for k in 1..m {
        if dual && k % 2 == 1 {
            shapes.push([0.5, std::f64::consts::FRAC_PI_2, 0.0]);
        } else {
            let b = 2.0 * std::f64::consts::PI * k as f64 / m as f64;
            shapes.push([1.0 + 0.05 * (k % 3) as f64, b, 0.0]);
        }
    }
    let shape = shapes
        .iter()
        .map(|s| format!("[{:.6}, {:.6}, {:.6}]", s[0], s[1], s[2]))
        .collect::<Vec<_>>()
        .join(", ");
    let head = format!(
        "name = \"gen-{m}{}\"\n[trajectory]\nkind = \"circle\"\ncenter = [0.0, 0.0, 0.55]\nradius = 3.0\nperiod = 60.0\n\
         [formation]\nweighting = \"centroid\"\ntheta = \"tangent\"\nshape = [{shape}]\n\
         [gains]\nk1 = 0.5\nk2 = 1.0\nk3 = 0.5\nk4 = 1.0\n[control]\nmode = \"{mode}\"\n[simulation]\nstep = 0.01\n",
        if dual { "-dual" } else { "" }
    );
    // Desired end-effector positions at t = 0 from the core's own planner and
    // inverse formation map, to place the robots.
    let mut placeholder = head.clone();
    let per = if dual { 2 } else { 1 };
    for i in 0..m / per {
        let arms: Vec<_> = (0..per)
            .map(|a| {
                (
                    [MOUNT_X, if dual { 0.25 - 0.5 * a as f64 } else { 0.0 }],
                    Q0,
                )
            })
            .collect();
        let p = if dual {
            "omnidirectional"
        } else {
            PLATFORMS[i % 3]
        };
        placeholder.push_str(&robot_toml(i, p, [i as f64, 0.0, 0.0], &arms));
    }
    let fleet = crate::parse(&placeholder).expect("generated fleet parses");
    let cfg = &fleet.config;
    let f = Formation {
        m,
        weighting: cfg.formation.weighting,
    };
    let (mut zd, mut zdd) = ([0.0; MAX_ZETA], [0.0; MAX_ZETA]);
    planning::desired(&cfg.trajectory, &cfg.formation, m, 0.0, &mut zd, &mut zdd);
    let mut hd = [[0.0; 3]; 16];
    f.inverse(&zd, &mut hd);
    let r0 = LINKS[1] * Q0[1].cos()
        + LINKS[2] * (Q0[1] + Q0[2]).cos()
        + LINKS[3] * (Q0[1] + Q0[2] + Q0[3]).cos();
    let heading = std::f64::consts::FRAC_PI_2; // circle at (R, 0) heads +y
    let mut text = head;
    for i in 0..m / per {
        let jit = |k: usize| 0.05 * (((i * 7 + k * 3) % 5) as f64 - 2.0) / 2.0;
        let psi = heading + jit(2);
        if dual {
            // Platform centre behind the pair's midpoint; arms yawed towards their points.
            let (a, b) = (hd[2 * i], hd[2 * i + 1]);
            let mid = [(a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0];
            let px = mid[0] - (MOUNT_X + r0) * psi.cos() + jit(0);
            let py = mid[1] - (MOUNT_X + r0) * psi.sin() + jit(1);
            let mut arms = Vec::new();
            for (j, h) in [a, b].iter().enumerate() {
                let my = 0.25 - 0.5 * j as f64;
                let mx_w = px + MOUNT_X * psi.cos() - my * psi.sin();
                let my_w = py + MOUNT_X * psi.sin() + my * psi.cos();
                let q1 = (h[1] - my_w).atan2(h[0] - mx_w) - psi;
                arms.push(([MOUNT_X, my], [q1, Q0[1], Q0[2], Q0[3]]));
            }
            text.push_str(&robot_toml(i, "omnidirectional", [px, py, psi], &arms));
        } else {
            let h = hd[i];
            let px = h[0] - (MOUNT_X + r0) * psi.cos() + jit(0);
            let py = h[1] - (MOUNT_X + r0) * psi.sin() + jit(1);
            text.push_str(&robot_toml(
                i,
                PLATFORMS[i % 3],
                [px, py, psi],
                &[([MOUNT_X, 0.0], Q0)],
            ));
        }
    }
    text
}

/// A generated fleet (see [`generated_fleet_toml`]), parsed.
pub fn generated_fleet(m: usize, dual: bool, mode: &str) -> (Fleet, String) {
    let text = generated_fleet_toml(m, dual, mode);
    (crate::parse(&text).expect("generated fleet"), text)
}
