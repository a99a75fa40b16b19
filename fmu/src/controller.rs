//! The controller model (DESIGN §7): measured states in, commands and formation
//! signals out (direct feedthrough, computed lazily at `fmi2GetReal`), the
//! schema's tunable parameters (gains, trajectory, shape, robust mode) tunable.

use crate::error::ModelError;
use crate::model::{pack, unpack, Causality as C, Model, Var};
use crate::table::{self, param_value, Bind, Table};
use crate::Kind;
use comanip_core::signals::{SignalAt, SignalId as S};
use comanip_core::{
    Controller, FleetConfig, History, Output, Reference, RobotCommand, RobotState, TrajectoryKind,
    JOINTS, MAX_ARMS, MAX_ROBOTS,
};
use comanip_fleet::Fleet;

/// The controller FMU's model.
pub struct ControllerModel {
    table: Table,
    initial_cfg: FleetConfig<f64>,
    ctl: Controller<f64>,
    states: Vec<RobotState<f64>>,
    reference: Reference<f64>,
    initial_reference: Reference<f64>,
    out: Output<f64>,
    /// `Some((t, result))` while `out` is valid for the current inputs at time `t`.
    cache: Option<(f64, Result<(), ModelError>)>,
    /// The controller's memory at the start of the current communication step (the
    /// last step's commands): every evaluation at this point starts from it, `doStep`
    /// commits the evaluation it ends with.
    committed: History<f64>,
}

impl ControllerModel {
    /// Builds the table and the controller from a loaded fleet.
    pub fn new(fleet: &Fleet) -> Result<Self, ModelError> {
        let cfg = fleet.config;
        let ctl = Controller::new(cfg).map_err(ModelError::InvalidFleet)?;
        let table = table::build(Kind::Controller, fleet);
        let mut initial_reference = Reference::zero();
        for (v, b) in table.vars.iter().zip(&table.binds) {
            if let Bind::Signal(s) = b {
                if let (S::RefZetaD, Some(x)) = (s.signal.id, v.start) {
                    if let Some(z) = initial_reference.zeta_d.get_mut(s.index) {
                        *z = x;
                    }
                }
            }
        }
        Ok(ControllerModel {
            table,
            initial_cfg: cfg,
            ctl,
            states: cfg.robots().iter().map(RobotState::initial).collect(),
            reference: initial_reference,
            initial_reference,
            out: Output::zero(),
            cache: None,
            committed: History::rest(),
        })
    }

    fn compute(&mut self, t: f64) -> Result<(), ModelError> {
        if let Some((ct, r)) = self.cache {
            if ct == t {
                return r;
            }
        }
        let reference = match self.ctl.config().trajectory.kind {
            TrajectoryKind::External => Some(&self.reference),
            _ => None,
        };
        self.ctl.set_history(self.committed);
        let r = self
            .ctl
            .step(t, &self.states, reference, &mut self.out)
            .map(|_| ())
            .map_err(|error| ModelError::Controller { t, error });
        self.cache = Some((t, r));
        r
    }

    /// Value of an input or parameter (no computation); `None` for outputs.
    fn stored(&self, b: Bind) -> Option<f64> {
        match b {
            Bind::Param(at) => Some(param_value(self.ctl.config(), at)),
            Bind::Signal(s) => self.input(&s),
            Bind::Substeps | Bind::Sent(_) | Bind::Net(_) => None,
        }
    }

    fn input(&self, s: &SignalAt) -> Option<f64> {
        let st = self.states.get(s.robot);
        match s.signal.id {
            S::X => st.map(|x| x.pose[0]),
            S::Y => st.map(|x| x.pose[1]),
            S::Psi => st.map(|x| x.pose[2]),
            S::Q => st.and_then(|x| x.q.get(s.arm)?.get(s.index).copied()),
            S::RefZetaD => self.reference.zeta_d.get(s.index).copied(),
            S::RefZetaDDot => self.reference.zeta_d_dot.get(s.index).copied(),
            _ => None,
        }
    }

    fn input_mut(&mut self, s: &SignalAt) -> Option<&mut f64> {
        let st = self.states.get_mut(s.robot);
        match s.signal.id {
            S::X => st.map(|x| &mut x.pose[0]),
            S::Y => st.map(|x| &mut x.pose[1]),
            S::Psi => st.map(|x| &mut x.pose[2]),
            S::Q => st.and_then(|x| x.q.get_mut(s.arm)?.get_mut(s.index)),
            S::RefZetaD => self.reference.zeta_d.get_mut(s.index),
            S::RefZetaDDot => self.reference.zeta_d_dot.get_mut(s.index),
            _ => None,
        }
    }

    fn store(&mut self, b: Bind, v: f64) -> Result<(), ModelError> {
        self.cache = None;
        match b {
            Bind::Signal(s) => {
                *self.input_mut(&s).ok_or(ModelError::NotSettable)? = v;
                Ok(())
            }
            Bind::Param(at) => {
                let mut cfg = *self.ctl.config();
                table::write_param(&mut cfg, at, v);
                self.ctl
                    .retune(&cfg)
                    .map_err(|error| ModelError::Refused { value: v, error })
            }
            Bind::Substeps | Bind::Sent(_) | Bind::Net(_) => Err(ModelError::NotSettable),
        }
    }

    /// An output of the last step (`ok`: the step succeeded; after a failure only
    /// the zero commands are meaningful).
    fn output(&self, s: &SignalAt, ok: bool) -> f64 {
        let c = self.out.commands.get(s.robot);
        let o = &self.out;
        let z = |v: &[f64]| v.get(s.index).copied();
        let x = match s.signal.id {
            S::U => c.map(|c| c.u),
            S::Omega => c.map(|c| c.omega),
            S::ULat => c.map(|c| c.u_lat),
            S::Delta => c.map(|c| c.delta),
            S::Dq => c.and_then(|c| c.dq.get(s.arm)?.get(s.index).copied()),
            _ if !ok => None,
            S::EeX | S::EeY | S::EeZ => {
                let k = [S::EeX, S::EeY, S::EeZ]
                    .iter()
                    .position(|x| *x == s.signal.id);
                o.ee.get(s.ee).and_then(|h| h.get(k?).copied())
            }
            S::Zeta => z(&o.zeta),
            S::ZetaD => z(&o.zeta_d),
            S::Error => z(&o.error),
            S::V => Some(o.lyapunov),
            S::Status => Some(f64::from(o.status.0)),
            S::RobotStatus => o.robot_status.get(s.robot).map(|x| f64::from(x.0)),
            _ => None,
        };
        x.unwrap_or(0.0)
    }

    fn stored_vrs(&self) -> impl Iterator<Item = usize> + '_ {
        self.table
            .vars
            .iter()
            .enumerate()
            .filter(|(_, v)| v.causality != C::Output)
            .map(|(i, _)| i)
    }
}

/// Numbers in a saved command: u, u_lat, ω, δ and the joint rates.
pub(crate) const COMMAND_VALUES: usize = 4 + MAX_ARMS * JOINTS;

/// Numbers in a saved [`History`]: every robot's command, then the time (NaN: none).
const HISTORY_VALUES: usize = MAX_ROBOTS * COMMAND_VALUES + 1;

/// A command as [`COMMAND_VALUES`] numbers.
pub(crate) fn command_values(c: &RobotCommand<f64>) -> impl Iterator<Item = f64> + '_ {
    [c.u, c.u_lat, c.omega, c.delta]
        .into_iter()
        .chain(c.dq.iter().flatten().copied())
}

/// Inverse of [`command_values`] (missing numbers are 0).
pub(crate) fn command_of(it: &mut impl Iterator<Item = f64>) -> RobotCommand<f64> {
    let mut c = RobotCommand::zero();
    for x in [&mut c.u, &mut c.u_lat, &mut c.omega, &mut c.delta]
        .into_iter()
        .chain(c.dq.iter_mut().flatten())
    {
        *x = it.next().unwrap_or(0.0);
    }
    c
}

fn history_values(h: &History<f64>) -> Vec<f64> {
    let mut v: Vec<f64> = h.commands.iter().flat_map(command_values).collect();
    v.push(h.t.unwrap_or(f64::NAN));
    v
}

fn history_of(v: &[f64]) -> History<f64> {
    let mut h = History::rest();
    let mut it = v.iter().copied();
    for c in h.commands.iter_mut() {
        *c = command_of(&mut it);
    }
    h.t = it.next().filter(|t| !t.is_nan());
    h
}

impl Model for ControllerModel {
    fn table(&self) -> &[Var] {
        &self.table.vars
    }

    fn get_real(&mut self, vr: usize, t: f64) -> Result<f64, ModelError> {
        let mut v = [0.0];
        let vr = u32::try_from(vr).map_err(|_| ModelError::InvalidValueReference(vr))?;
        self.get_reals(&[vr], &mut v, t).map(|_| v[0])
    }

    fn get_reals(&mut self, vrs: &[u32], out: &mut [f64], t: f64) -> Result<(), ModelError> {
        // Inputs and parameters are stored values; outputs come from the step at
        // this communication point, computed (or taken from the cache) once per call.
        let mut step: Option<Result<(), ModelError>> = None;
        for (&vr, o) in vrs.iter().zip(out.iter_mut()) {
            let b = self.table.binds[vr as usize];
            if let Some(v) = self.stored(b) {
                *o = v;
                continue;
            }
            let ok = match &step {
                Some(r) => r.is_ok(),
                None => {
                    let r = self.compute(t);
                    let ok = r.is_ok();
                    step = Some(r);
                    ok
                }
            };
            if let Bind::Signal(s) = b {
                *o = self.output(&s, ok);
            }
        }
        step.unwrap_or(Ok(()))
    }

    fn set_real(&mut self, vr: usize, v: f64) -> Result<(), ModelError> {
        self.store(self.table.binds[vr], v)
    }

    fn get_integer(&mut self, vr: usize, t: f64) -> Result<i32, ModelError> {
        match self.table.binds[vr] {
            Bind::Signal(s) if matches!(s.signal.id, S::Status | S::RobotStatus) => {
                self.compute(t)?;
                Ok(self.output(&s, true) as i32)
            }
            _ => Err(ModelError::NotInteger),
        }
    }

    fn set_integer(&mut self, _vr: usize, _v: i32) -> Result<(), ModelError> {
        Err(ModelError::NotSettable)
    }

    fn exit_initialization(&mut self, _t: f64) -> Result<(), ModelError> {
        self.cache = None;
        Ok(())
    }

    fn do_step(&mut self, t: f64, _h: f64) -> Result<(), ModelError> {
        // The commands of this communication point hold over the step: the next
        // point's limits act on their change (an error here already set them to 0).
        let _ = self.compute(t);
        self.committed = *self.ctl.history();
        self.cache = None;
        Ok(())
    }

    fn reset(&mut self) {
        // The initial configuration was valid when the instance was created.
        if let Ok(c) = Controller::new(self.initial_cfg) {
            self.ctl = c;
        }
        self.states = self
            .initial_cfg
            .robots()
            .iter()
            .map(RobotState::initial)
            .collect();
        self.reference = self.initial_reference;
        self.cache = None;
        self.committed = History::rest();
    }

    fn save(&self) -> Vec<u8> {
        let mut vals: Vec<f64> = self
            .stored_vrs()
            .map(|vr| self.stored(self.table.binds[vr]).unwrap_or(0.0))
            .collect();
        vals.extend(history_values(&self.committed));
        pack(&vals)
    }

    fn restore(&mut self, bytes: &[u8]) -> Result<(), ModelError> {
        let vrs: Vec<usize> = self.stored_vrs().collect();
        let vals = unpack(bytes, vrs.len() + HISTORY_VALUES).ok_or(ModelError::StateSize)?;
        let backup = (self.ctl, self.states.clone(), self.reference);
        for (vr, v) in vrs.iter().zip(&vals) {
            if let Err(e) = self.store(self.table.binds[*vr], *v) {
                (self.ctl, self.states, self.reference) = backup;
                return Err(e);
            }
        }
        self.committed = history_of(vals.get(vrs.len()..).unwrap_or(&[]));
        self.cache = None;
        Ok(())
    }
}
