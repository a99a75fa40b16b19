//! The plant model (DESIGN §7): commands in, states and end-effector positions out
//! (functions of the state only), the robots' geometry and initial state as fixed
//! parameters (from the schema), the core's RK4 plant over each communication step
//! (`substeps` sub-steps). End-effector positions are computed once per state.

use crate::error::ModelError;
use crate::model::{pack, unpack, Model, Var};
use crate::table::{self, param_value, Bind, Table};
use crate::Kind;
use comanip_core::formation::Points;
use comanip_core::signals::{SignalAt, SignalId as S};
use comanip_core::{FleetConfig, Plant, RobotCommand, RobotState, JOINTS, MAX_ARMS, MAX_EE};
use comanip_fleet::Fleet;

/// The plant FMU's model.
pub struct PlantModel {
    table: Table,
    initial_cfg: FleetConfig<f64>,
    /// Configuration with the current parameter values.
    cfg: FleetConfig<f64>,
    substeps: i32,
    plant: Plant<f64>,
    commands: Vec<RobotCommand<f64>>,
    /// End-effector positions of the current state.
    ee: Points<f64>,
}

impl PlantModel {
    /// Builds the table and the plant from a loaded fleet.
    pub fn new(fleet: &Fleet) -> Result<Self, ModelError> {
        let cfg = fleet.config;
        let plant = Plant::new(cfg, 1).map_err(ModelError::InvalidFleet)?;
        let mut m = PlantModel {
            table: table::build(Kind::Plant, fleet),
            initial_cfg: cfg,
            cfg,
            substeps: 1,
            plant,
            commands: vec![RobotCommand::zero(); cfg.n_robots],
            ee: [[0.0; 3]; MAX_EE],
        };
        m.refresh_ee();
        Ok(m)
    }

    fn refresh_ee(&mut self) {
        self.plant.ee_positions(&mut self.ee);
    }

    fn rebuild(&mut self) -> Result<(), ModelError> {
        self.plant = Plant::new(self.cfg, self.substeps.max(1) as usize)
            .map_err(ModelError::InvalidInitialState)?;
        self.refresh_ee();
        Ok(())
    }

    fn command_mut(&mut self, s: &SignalAt) -> Option<&mut f64> {
        let c = self.commands.get_mut(s.robot)?;
        match s.signal.id {
            S::U => Some(&mut c.u),
            S::Omega => Some(&mut c.omega),
            S::ULat => Some(&mut c.u_lat),
            S::Delta => Some(&mut c.delta),
            S::Dq => c.dq.get_mut(s.arm)?.get_mut(s.index),
            _ => None,
        }
    }

    /// Value of a parameter or input (no computation); `None` for outputs.
    fn stored(&self, b: Bind) -> Option<f64> {
        match b {
            Bind::Param(at) => Some(param_value(&self.cfg, at)),
            Bind::Substeps => Some(f64::from(self.substeps)),
            Bind::Sent(_) | Bind::Net(_) => None,
            Bind::Signal(s) => {
                let c = self.commands.get(s.robot)?;
                match s.signal.id {
                    S::U => Some(c.u),
                    S::Omega => Some(c.omega),
                    S::ULat => Some(c.u_lat),
                    S::Delta => Some(c.delta),
                    S::Dq => c.dq.get(s.arm)?.get(s.index).copied(),
                    _ => None,
                }
            }
        }
    }

    fn output(&self, s: &SignalAt) -> f64 {
        let st = self.plant.states().get(s.robot);
        let x = match s.signal.id {
            S::X => st.map(|x| x.pose[0]),
            S::Y => st.map(|x| x.pose[1]),
            S::Psi => st.map(|x| x.pose[2]),
            S::Q => st.and_then(|x| x.q.get(s.arm)?.get(s.index).copied()),
            S::EeX | S::EeY | S::EeZ => {
                let k = [S::EeX, S::EeY, S::EeZ]
                    .iter()
                    .position(|x| *x == s.signal.id);
                self.ee.get(s.ee).and_then(|h| h.get(k?).copied())
            }
            _ => None,
        };
        x.unwrap_or(0.0)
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
        self.cfg.n_robots * (3 + MAX_ARMS * JOINTS)
    }

    fn stored_vrs(&self) -> Vec<usize> {
        (0..self.table.vars.len())
            .filter(|&vr| self.stored(self.table.binds[vr]).is_some())
            .collect()
    }
}

impl Model for PlantModel {
    fn table(&self) -> &[Var] {
        &self.table.vars
    }

    fn get_real(&mut self, vr: usize, _t: f64) -> Result<f64, ModelError> {
        let b = self.table.binds[vr];
        if let Some(v) = self.stored(b) {
            return Ok(v);
        }
        match b {
            Bind::Signal(s) => Ok(self.output(&s)),
            _ => Ok(0.0),
        }
    }

    fn set_real(&mut self, vr: usize, v: f64) -> Result<(), ModelError> {
        match self.table.binds[vr] {
            Bind::Param(at) => {
                let old = self.cfg;
                table::write_param(&mut self.cfg, at, v);
                if let Err(e) = self.rebuild() {
                    self.cfg = old;
                    return Err(e);
                }
                Ok(())
            }
            Bind::Signal(s) => {
                *self.command_mut(&s).ok_or(ModelError::NotSettable)? = v;
                Ok(())
            }
            Bind::Substeps | Bind::Sent(_) | Bind::Net(_) => Err(ModelError::NotSettable),
        }
    }

    fn get_integer(&mut self, vr: usize, _t: f64) -> Result<i32, ModelError> {
        match self.table.binds[vr] {
            Bind::Substeps => Ok(self.substeps),
            _ => Err(ModelError::NotInteger),
        }
    }

    fn set_integer(&mut self, vr: usize, v: i32) -> Result<(), ModelError> {
        match self.table.binds[vr] {
            Bind::Substeps if v >= 1 => {
                let old = self.substeps;
                self.substeps = v;
                self.rebuild().inspect_err(|_| self.substeps = old)
            }
            Bind::Substeps => Err(ModelError::Substeps(v)),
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
        let mut v: Vec<f64> = self
            .stored_vrs()
            .into_iter()
            .filter_map(|vr| self.stored(self.table.binds[vr]))
            .collect();
        v.extend(self.state_values());
        pack(&v)
    }

    fn restore(&mut self, bytes: &[u8]) -> Result<(), ModelError> {
        let vrs = self.stored_vrs();
        let vals = unpack(bytes, vrs.len() + self.n_state_values()).ok_or(ModelError::StateSize)?;
        let (cfg, substeps, commands) = (self.cfg, self.substeps, self.commands.clone());
        for (&vr, &v) in vrs.iter().zip(&vals) {
            match self.table.binds[vr] {
                Bind::Substeps => self.substeps = v as i32,
                Bind::Param(at) => table::write_param(&mut self.cfg, at, v),
                Bind::Signal(s) => {
                    if let Some(x) = self.command_mut(&s) {
                        *x = v;
                    }
                }
                Bind::Sent(_) | Bind::Net(_) => {}
            }
        }
        let mut result = self.rebuild();
        let mut it = vals.get(vrs.len()..).unwrap_or(&[]).iter().copied();
        for i in 0..self.cfg.n_robots {
            if result.is_err() {
                break;
            }
            let mut s = RobotState::zero();
            for x in s.pose.iter_mut().chain(s.q.iter_mut().flatten()) {
                *x = it.next().unwrap_or(0.0);
            }
            result = self.plant.set_state(i, s).map_err(ModelError::BadState);
        }
        if result.is_err() {
            (self.cfg, self.substeps, self.commands) = (cfg, substeps, commands);
            let _ = self.rebuild();
        }
        self.refresh_ee();
        result
    }
}

#[cfg(test)]
mod tests;
