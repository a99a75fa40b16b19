//! The end-effector cache: after every change of the plant's state (creation,
//! parameter, sub-steps, step, restore, reset, refused changes) each `ee[e].*`
//! output equals a direct forward-kinematics evaluation of the state the plant
//! reports (`comanip_core::robot::arm_kinematics`).

use super::PlantModel;
use crate::model::{Causality, Model};
use comanip_core::robot::arm_kinematics;
use comanip_fleet::Fleet;

const FLEETS: [&str; 4] = [
    include_str!("../../../examples/fleets/paper-2.toml"),
    include_str!("../../../examples/fleets/paper-3.toml"),
    include_str!("../../../examples/fleets/paper-4.toml"),
    include_str!("../../../examples/fleets/dual-arm.toml"),
];

fn vr(m: &PlantModel, name: &str) -> usize {
    m.table()
        .iter()
        .position(|v| v.name == name)
        .unwrap_or_else(|| panic!("no variable {name}"))
}

fn get(m: &mut PlantModel, name: &str) -> f64 {
    let r = vr(m, name);
    m.get_real(r, 0.0).unwrap()
}

/// Every `ee[e].*` output, one value at a time and in one batch with all the
/// outputs (which must agree), checked against forward kinematics of the
/// reported platform poses and joints. Returns the positions.
fn check(m: &mut PlantModel, fleet: &Fleet, what: &str) -> Vec<f64> {
    let outputs: Vec<u32> = (0..m.table().len())
        .filter(|&i| m.table()[i].causality == Causality::Output)
        .map(|i| i as u32)
        .collect();
    let mut batch = vec![f64::NAN; outputs.len()];
    m.get_reals(&outputs, &mut batch, 0.0).unwrap();
    let mut got = Vec::new();
    let mut e = 0;
    for (i, r) in fleet.config.robots().iter().enumerate() {
        let n = i + 1;
        let pose = ["x", "y", "psi"].map(|c| get(m, &format!("robot[{n}].{c}")));
        for (j, arm) in r.arms().iter().enumerate() {
            let q = [1, 2, 3, 4].map(|k| get(m, &format!("robot[{n}].arm[{}].q[{k}]", j + 1)));
            let h = arm_kinematics(r.height, arm, &pose, &q).h;
            e += 1;
            for (c, ax) in ["x", "y", "z"].iter().enumerate() {
                let name = format!("ee[{e}].{ax}");
                let one = get(m, &name);
                let k = outputs.iter().position(|&o| o as usize == vr(m, &name));
                assert_eq!(one, batch[k.unwrap()], "{what}: {name} batch vs single");
                let err = (one - h[c]).abs();
                assert!(err <= 1e-12, "{what}: {name} = {one}, FK gives {}", h[c]);
                got.push(one);
            }
        }
    }
    assert!(e >= 2, "{what}: fleet with {e} end-effectors");
    got
}

/// Largest difference between two sets of positions.
fn moved(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

#[test]
fn ee_outputs_follow_every_state_change() {
    for text in FLEETS {
        let fleet = comanip_fleet::parse(text).unwrap();
        let mut m = PlantModel::new(&fleet).unwrap();
        let initial = check(&mut m, &fleet, "instantiated");

        // Parameters (before initialisation): a new initial pose and joint.
        let x0 = get(&mut m, "robot[1].x0");
        m.set_real(vr(&m, "robot[1].x0"), x0 + 0.3).unwrap();
        let q0 = vr(&m, "robot[1].arm[1].q0[2]");
        m.set_real(q0, 0.2).unwrap();
        let param = check(&mut m, &fleet, "parameters");
        assert!(moved(&initial, &param) > 0.1, "the parameters move the arm");
        // A refused parameter changes nothing.
        assert!(m.set_real(q0, f64::NAN).is_err());
        let refused = check(&mut m, &fleet, "refused parameter");
        assert_eq!(refused, param);
        m.set_integer(vr(&m, "substeps"), 3).unwrap();
        check(&mut m, &fleet, "substeps");

        // Commands alone do not move the plant; a step does.
        for (k, v) in m.table().to_vec().iter().enumerate() {
            if v.causality == Causality::Input {
                m.set_real(k, 0.02 * (1 + k % 5) as f64).unwrap();
            }
        }
        assert_eq!(check(&mut m, &fleet, "commands"), param);
        m.do_step(0.0, 0.5).unwrap();
        let step1 = check(&mut m, &fleet, "step 1");
        assert!(moved(&param, &step1) > 1e-3, "the step moves the plant");
        // A refused step changes nothing.
        assert!(m.do_step(0.5, -1.0).is_err());
        assert_eq!(check(&mut m, &fleet, "refused step"), step1);

        // Save, step on, restore.
        let saved = m.save();
        m.do_step(0.5, 0.5).unwrap();
        m.do_step(1.0, 0.5).unwrap();
        let step3 = check(&mut m, &fleet, "step 3");
        assert!(moved(&step1, &step3) > 1e-3);
        m.restore(&saved).unwrap();
        assert_eq!(check(&mut m, &fleet, "restored"), step1);
        // A refused FMU state changes nothing.
        assert!(m.restore(&saved[1..]).is_err());
        assert_eq!(check(&mut m, &fleet, "refused restore"), step1);

        m.reset();
        assert_eq!(check(&mut m, &fleet, "reset"), initial);
    }
}
