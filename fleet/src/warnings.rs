//! Load-time warnings that need the whole fleet: paths a car-like robot cannot follow
//! (DESIGN §6).

use comanip_core::formation::Formation;
use comanip_core::{FleetConfig, Platform, TrajectoryKind, MAX_EE, MAX_ZETA};

/// DESIGN §6: warns when a car-like robot's end-effector path is tighter than the
/// platform can turn (tan δmax / L) beyond what its arm can absorb.
pub(crate) fn curvature(cfg: &FleetConfig<f64>, names: &[String], warnings: &mut Vec<String>) {
    let radius = cfg.trajectory.radius;
    let eight = match cfg.trajectory.kind {
        TrajectoryKind::Circle => false,
        TrajectoryKind::FigureEight => true,
        _ => return,
    };
    // Smallest radius of curvature of the point of interest's path: R for a circle;
    // for the Gerono lemniscate it is found numerically over one lap.
    let path_radius = if eight {
        let mut best = f64::INFINITY;
        for i in 0..3600 {
            let tt = i as f64 / 3600.0 * std::f64::consts::TAU;
            let (vx, vy) = (tt.cos(), (2.0 * tt).cos());
            let (ax, ay) = (-tt.sin(), -2.0 * (2.0 * tt).sin());
            let k = (vx * ay - vy * ax).abs() / (vx * vx + vy * vy).powf(1.5);
            if k > 0.0 {
                best = best.min(1.0 / k);
            }
        }
        radius * best
    } else {
        radius
    };
    let m = cfg.n_ee();
    let mut e = 0;
    for (r, name) in cfg.robots().iter().zip(names) {
        if r.platform == Platform::CarLike {
            let min_turn = r.wheelbase / r.max_steer.tan();
            let reach: f64 = r
                .arms()
                .iter()
                .map(|a| a.links[1] + a.links[2] + a.links[3])
                .fold(0.0, f64::max);
            // End-effector offsets from the point of interest shrink or grow the path.
            let mut h = [[0.0; 3]; MAX_EE];
            let mut zeta = [0.0; MAX_ZETA];
            for k in 1..m {
                zeta[3 * k..3 * k + 3].copy_from_slice(&cfg.formation.shape[k - 1]);
            }
            Formation {
                m,
                weighting: cfg.formation.weighting,
            }
            .inverse(&zeta, &mut h);
            let off = h[e][0].hypot(h[e][1]);
            let ee_radius = (path_radius - off).abs().min(path_radius);
            // The platform may drive a wider curve than its end-effector by up to the
            // arm's reach; half of it is taken as the usable margin (the arm must
            // also swing across where the curvature changes sign).
            if ee_radius + 0.5 * reach < min_turn {
                warnings.push(format!(
                    "robot \"{name}\" (car-like): the path's radius of curvature at its end-effector (~{ee_radius:.2} m) plus half its arm's reach ({reach:.2} m) is below the platform's turning radius {min_turn:.2} m; it cannot follow this path"
                ));
            }
        }
        e += r.n_arms;
    }
}
