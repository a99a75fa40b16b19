//! Prints the core's end-effector position and joint Jacobian columns of the fleets'
//! 4-DOF arm at platform pose 0, mount 0, height 0 (as `tests/arm4.urdf`), for the
//! Pinocchio cross-check: `arm_jacobian q1 q2 q3 q4 [q1 q2 q3 q4 …]` → one line per
//! configuration: `hx hy hz` then the 3×4 joint block row by row.
use comanip_core::{robot::arm_kinematics, ArmConfig, Platform};

fn main() {
    let v: Vec<f64> = std::env::args()
        .skip(1)
        .map(|a| a.parse().expect("numbers"))
        .collect();
    let arm = ArmConfig::new([0.0, 0.0], [0.10, 0.35, 0.30, 0.10], [0.0; 4]);
    for q in v.chunks_exact(4) {
        let q = [q[0], q[1], q[2], q[3]];
        let k = arm_kinematics(0.0, &arm, &[0.0, 0.0, 0.0], &q);
        let cols = k.jacobian(Platform::Unicycle, &arm, 0);
        let mut line: Vec<String> = k.h.iter().map(|x| format!("{x:.17e}")).collect();
        for r in 0..3 {
            for col in &cols[2..6] {
                line.push(format!("{:.17e}", col[r]));
            }
        }
        println!("{}", line.join(" "));
    }
}
