//! The plant model (DESIGN §7): commands in, states and end-effector positions out
//! (functions of the state only), initial pose and joints as fixed parameters,
//! the core's RK4 plant over each communication step (`substeps` sub-steps).

use crate::error::ModelError;
use crate::model::{pack, unpack, Causality as C, Model, Ty, Var, Variability as V};
use comanip_core::{FleetConfig, Plant, Platform, RobotCommand, RobotState, JOINTS, MAX_EE};
use comanip_fleet::Fleet;

#[derive(Clone, Copy, Debug, PartialEq)]
enum B {
    Pose0(usize, usize),
    Q0(usize, usize, usize),
    Substeps,
    U(usize),
    Omega(usize),
    ULat(usize),
    Delta(usize),
    Dq(usize, usize, usize),
    Pose(usize, usize),
    Q(usize, usize, usize),
    Ee(usize, usize),
}

const XYZ: [&str; 3] = ["x", "y", "z"];
const POSE: [(&str, &str); 3] = [("x", "m"), ("y", "m"), ("psi", "rad")];

/// The plant FMU's model.
pub struct PlantModel {
    table: Vec<Var>,
    binds: Vec<B>,
    initial_cfg: FleetConfig<f64>,
    /// Configuration with the current initial-pose/joint parameters.
    cfg: FleetConfig<f64>,
    substeps: i32,
    plant: Plant<f64>,
    /// End-effector positions of `plant`'s current state (world frame, m):
    /// refreshed by [`PlantModel::refresh_ee`] after every change of the state,
    /// so every `ee[e].*` read is a lookup.
    ee: [[f64; 3]; MAX_EE],
    commands: Vec<RobotCommand<f64>>,
}

fn push(table: &mut Vec<Var>, binds: &mut Vec<B>, v: Var, b: B) -> usize {
    table.push(v);
    binds.push(b);
    table.len() - 1
}

impl PlantModel {
    /// Builds the table and the plant from a loaded fleet.
    pub fn new(fleet: &Fleet) -> Result<Self, ModelError> {
        let cfg = fleet.config;
        let plant = Plant::new(cfg, 1).map_err(ModelError::InvalidFleet)?;
        let (mut t, mut b) = (Vec::new(), Vec::new());
        // Parameters: initial pose and joints, substeps.
        let mut pose_par: Vec<[usize; 3]> = Vec::new();
        let mut q_par: Vec<Vec<[usize; JOINTS]>> = Vec::new();
        for (i, r) in cfg.robots().iter().enumerate() {
            let n = i + 1;
            let mut pp = [0; 3];
            for (c, (nm, unit)) in POSE.iter().enumerate() {
                let v = Var::real(
                    format!("robot[{n}].{nm}0"),
                    C::Parameter,
                    V::Fixed,
                    Some(r.pose0[c]),
                    Some(unit),
                    format!("initial platform {nm} of robot {n}"),
                );
                pp[c] = push(&mut t, &mut b, v, B::Pose0(i, c));
            }
            pose_par.push(pp);
            let mut qa = Vec::new();
            for (j, a) in r.arms().iter().enumerate() {
                let mut qp = [0; JOINTS];
                for (k, slot) in qp.iter_mut().enumerate() {
                    let v = Var::real(
                        format!("robot[{n}].arm[{}].q0[{}]", j + 1, k + 1),
                        C::Parameter,
                        V::Fixed,
                        Some(a.q0[k]),
                        Some("rad"),
                        format!("initial joint q{} of arm {} of robot {n}", k + 1, j + 1),
                    );
                    *slot = push(&mut t, &mut b, v, B::Q0(i, j, k));
                }
                qa.push(qp);
            }
            q_par.push(qa);
        }
        let mut sv = Var::real(
            "substeps".into(),
            C::Parameter,
            V::Fixed,
            Some(1.0),
            None,
            "RK4 sub-steps per communication step (>= 1)".into(),
        );
        sv.ty = Ty::Integer;
        push(&mut t, &mut b, sv, B::Substeps);
        // Inputs: commands.
        for (i, r) in cfg.robots().iter().enumerate() {
            let n = i + 1;
            let inp = |name: String, unit: &'static str, d: String| {
                Var::real(name, C::Input, V::Continuous, Some(0.0), Some(unit), d)
            };
            push(
                &mut t,
                &mut b,
                inp(
                    format!("robot[{n}].u"),
                    "m/s",
                    format!("forward speed of robot {n}"),
                ),
                B::U(i),
            );
            let om = if r.platform == Platform::CarLike {
                format!("yaw rate of robot {n} (ignored: car-like, steered by delta)")
            } else {
                format!("yaw rate of robot {n}")
            };
            push(
                &mut t,
                &mut b,
                inp(format!("robot[{n}].omega"), "rad/s", om),
                B::Omega(i),
            );
            if r.platform == Platform::Omnidirectional {
                push(
                    &mut t,
                    &mut b,
                    inp(
                        format!("robot[{n}].u_lat"),
                        "m/s",
                        format!("lateral speed of robot {n}"),
                    ),
                    B::ULat(i),
                );
            }
            if r.platform == Platform::CarLike {
                push(
                    &mut t,
                    &mut b,
                    inp(
                        format!("robot[{n}].delta"),
                        "rad",
                        format!("steering angle of robot {n}"),
                    ),
                    B::Delta(i),
                );
            }
            for j in 0..r.n_arms {
                for k in 0..JOINTS {
                    push(
                        &mut t,
                        &mut b,
                        inp(
                            format!("robot[{n}].arm[{}].dq[{}]", j + 1, k + 1),
                            "rad/s",
                            format!("joint rate q{}' of arm {} of robot {n}", k + 1, j + 1),
                        ),
                        B::Dq(i, j, k),
                    );
                }
            }
        }
        // Outputs: states and end-effectors, functions of the state only.
        let out = |name: String, unit: &'static str, d: String, init: Vec<usize>| {
            let mut v = Var::real(name, C::Output, V::Continuous, None, Some(unit), d);
            v.init_deps = init;
            v
        };
        let mut e = 0;
        for (i, r) in cfg.robots().iter().enumerate() {
            let n = i + 1;
            for (c, (nm, unit)) in POSE.iter().enumerate() {
                let v = out(
                    format!("robot[{n}].{nm}"),
                    unit,
                    format!("platform {nm} of robot {n}"),
                    vec![pose_par[i][c]],
                );
                push(&mut t, &mut b, v, B::Pose(i, c));
            }
            for j in 0..r.n_arms {
                for k in 0..JOINTS {
                    let v = out(
                        format!("robot[{n}].arm[{}].q[{}]", j + 1, k + 1),
                        "rad",
                        format!("joint q{} of arm {} of robot {n}", k + 1, j + 1),
                        vec![q_par[i][j][k]],
                    );
                    push(&mut t, &mut b, v, B::Q(i, j, k));
                }
            }
        }
        for (i, r) in cfg.robots().iter().enumerate() {
            for j in 0..r.n_arms {
                let mut deps = pose_par[i].to_vec();
                deps.extend_from_slice(&q_par[i][j]);
                for (c, ax) in XYZ.iter().enumerate() {
                    let v = out(
                        format!("ee[{}].{ax}", e + 1),
                        "m",
                        format!("end-effector {} position {ax}", e + 1),
                        deps.clone(),
                    );
                    push(&mut t, &mut b, v, B::Ee(e, c));
                }
                e += 1;
            }
        }
        let commands = vec![RobotCommand::zero(); cfg.n_robots];
        let mut m = PlantModel {
            table: t,
            binds: b,
            initial_cfg: cfg,
            cfg,
            substeps: 1,
            plant,
            ee: [[0.0; 3]; MAX_EE],
            commands,
        };
        m.refresh_ee();
        Ok(m)
    }

    /// Forward kinematics of the current state into `ee` (once per change).
    fn refresh_ee(&mut self) {
        self.plant.ee_positions(&mut self.ee);
    }

    fn rebuild(&mut self) -> Result<(), ModelError> {
        self.plant = Plant::new(self.cfg, self.substeps.max(1) as usize)
            .map_err(ModelError::InvalidInitialState)?;
        self.refresh_ee();
        Ok(())
    }

    fn state_values(&self) -> Vec<f64> {
        let mut v = Vec::new();
        for s in self.plant.states() {
            v.extend_from_slice(&s.pose);
            for q in &s.q {
                v.extend_from_slice(q);
            }
        }
        v
    }

    fn n_state_values(&self) -> usize {
        self.cfg.n_robots * (3 + 2 * JOINTS)
    }

    fn stored(&self, b: B) -> Option<f64> {
        let r = &self.cfg.robots;
        let c = &self.commands;
        Some(match b {
            B::Pose0(i, k) => r[i].pose0[k],
            B::Q0(i, j, k) => r[i].arms[j].q0[k],
            B::Substeps => f64::from(self.substeps),
            B::U(i) => c[i].u,
            B::Omega(i) => c[i].omega,
            B::ULat(i) => c[i].u_lat,
            B::Delta(i) => c[i].delta,
            B::Dq(i, j, k) => c[i].dq[j][k],
            _ => return None,
        })
    }

    /// Value of variable `b`: stored, from the state, or from the cached
    /// end-effector positions.
    fn value(&self, b: B) -> f64 {
        if let Some(v) = self.stored(b) {
            return v;
        }
        let s = self.plant.states();
        match b {
            B::Pose(i, k) => s[i].pose[k],
            B::Q(i, j, k) => s[i].q[j][k],
            B::Ee(e, k) => self.ee[e][k],
            _ => 0.0,
        }
    }
}

impl Model for PlantModel {
    fn table(&self) -> &[Var] {
        &self.table
    }

    fn get_real(&mut self, vr: usize, _t: f64) -> Result<f64, ModelError> {
        Ok(self.value(self.binds[vr]))
    }

    fn get_reals(&mut self, vrs: &[u32], out: &mut [f64], _t: f64) -> Result<(), ModelError> {
        // Outputs are functions of the state only: nothing to compute here.
        for (&vr, o) in vrs.iter().zip(out.iter_mut()) {
            *o = self.value(self.binds[vr as usize]);
        }
        Ok(())
    }

    fn set_real(&mut self, vr: usize, v: f64) -> Result<(), ModelError> {
        let c = &mut self.commands;
        match self.binds[vr] {
            B::Pose0(i, k) => {
                let old = self.cfg.robots[i].pose0[k];
                self.cfg.robots[i].pose0[k] = v;
                if let Err(e) = self.rebuild() {
                    self.cfg.robots[i].pose0[k] = old;
                    return Err(e);
                }
            }
            B::Q0(i, j, k) => {
                let old = self.cfg.robots[i].arms[j].q0[k];
                self.cfg.robots[i].arms[j].q0[k] = v;
                if let Err(e) = self.rebuild() {
                    self.cfg.robots[i].arms[j].q0[k] = old;
                    return Err(e);
                }
            }
            B::U(i) => c[i].u = v,
            B::Omega(i) => c[i].omega = v,
            B::ULat(i) => c[i].u_lat = v,
            B::Delta(i) => c[i].delta = v,
            B::Dq(i, j, k) => c[i].dq[j][k] = v,
            _ => return Err(ModelError::NotSettable),
        }
        Ok(())
    }

    fn get_integer(&mut self, vr: usize) -> Result<i32, ModelError> {
        match self.binds[vr] {
            B::Substeps => Ok(self.substeps),
            _ => Err(ModelError::NotInteger),
        }
    }

    fn set_integer(&mut self, vr: usize, v: i32) -> Result<(), ModelError> {
        match self.binds[vr] {
            B::Substeps if v >= 1 => {
                self.substeps = v;
                self.rebuild()
            }
            B::Substeps => Err(ModelError::Substeps(v)),
            _ => Err(ModelError::NotInteger),
        }
    }

    fn exit_initialization(&mut self, _t: f64) -> Result<(), ModelError> {
        Ok(())
    }

    fn do_step(&mut self, t: f64, h: f64) -> Result<(), ModelError> {
        self.plant
            .step(&self.commands, h)
            .map_err(|error| ModelError::PlantStep { t, error })?;
        self.refresh_ee();
        Ok(())
    }

    fn reset(&mut self) {
        self.cfg = self.initial_cfg;
        self.substeps = 1;
        let _ = self.rebuild();
        self.commands = vec![RobotCommand::zero(); self.cfg.n_robots];
    }

    fn save(&self) -> Vec<u8> {
        let mut v: Vec<f64> = (0..self.table.len())
            .filter_map(|vr| self.stored(self.binds[vr]))
            .collect();
        v.extend(self.state_values());
        pack(&v)
    }

    fn restore(&mut self, bytes: &[u8]) -> Result<(), ModelError> {
        let vrs: Vec<usize> = (0..self.table.len())
            .filter(|&vr| self.stored(self.binds[vr]).is_some())
            .collect();
        let vals = unpack(bytes, vrs.len() + self.n_state_values()).ok_or(ModelError::StateSize)?;
        let mut next = PlantModel {
            table: Vec::new(),
            binds: Vec::new(),
            initial_cfg: self.initial_cfg,
            cfg: self.cfg,
            substeps: self.substeps,
            plant: self.plant,
            ee: self.ee,
            commands: self.commands.clone(),
        };
        for (n, &vr) in vrs.iter().enumerate() {
            let v = vals[n];
            match self.binds[vr] {
                B::Substeps => next.substeps = v as i32,
                B::Pose0(i, k) => next.cfg.robots[i].pose0[k] = v,
                B::Q0(i, j, k) => next.cfg.robots[i].arms[j].q0[k] = v,
                b => {
                    next.binds = self.binds.clone();
                    next.set_real(vr, v)?;
                    let _ = b;
                }
            }
        }
        next.rebuild()?;
        let mut it = vals[vrs.len()..].iter().copied();
        for i in 0..next.cfg.n_robots {
            let mut s = RobotState::zero();
            for p in s.pose.iter_mut() {
                *p = it.next().unwrap_or(0.0);
            }
            for arm in s.q.iter_mut() {
                for q in arm.iter_mut() {
                    *q = it.next().unwrap_or(0.0);
                }
            }
            next.plant.set_state(i, s).map_err(ModelError::BadState)?;
        }
        self.cfg = next.cfg;
        self.substeps = next.substeps;
        self.plant = next.plant;
        self.refresh_ee();
        self.commands = next.commands;
        Ok(())
    }
}

#[cfg(test)]
mod tests;
