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
    /// Per value reference, where its number lives (from `table.binds`).
    slots: Vec<Slot>,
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
    /// The controller's memory is known to equal `committed` (no step since the
    /// last commit): the first evaluation of a point then need not copy it back.
    memory_committed: bool,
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
            slots: table.binds.iter().map(Slot::of).collect(),
            table,
            initial_cfg: cfg,
            ctl,
            states: cfg.robots().iter().map(RobotState::initial).collect(),
            reference: initial_reference,
            initial_reference,
            out: Output::zero(),
            cache: None,
            committed: History::rest(),
            memory_committed: true,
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
        if !self.memory_committed {
            self.ctl.set_history(self.committed);
        }
        self.memory_committed = false;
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
        match s.signal.id {
            S::X | S::Y | S::Psi | S::Q => state_index(s).and_then(|(r, k)| self.state(r, k)),
            S::RefZetaD => self.reference.zeta_d.get(s.index).copied(),
            S::RefZetaDDot => self.reference.zeta_d_dot.get(s.index).copied(),
            _ => None,
        }
    }

    fn input_mut(&mut self, s: &SignalAt) -> Option<&mut f64> {
        match s.signal.id {
            S::X | S::Y | S::Psi | S::Q => state_index(s).and_then(|(r, k)| self.state_mut(r, k)),
            S::RefZetaD => self.reference.zeta_d.get_mut(s.index),
            S::RefZetaDDot => self.reference.zeta_d_dot.get_mut(s.index),
            _ => None,
        }
    }

    /// Component `k` of robot `robot`'s measured state (order of [`state_index`]).
    fn state(&self, robot: usize, k: usize) -> Option<f64> {
        let s = self.states.get(robot)?;
        match k.checked_sub(3) {
            None => s.pose.get(k).copied(),
            Some(j) => s.q.get(j / JOINTS)?.get(j % JOINTS).copied(),
        }
    }

    /// [`Self::state`], writable.
    fn state_mut(&mut self, robot: usize, k: usize) -> Option<&mut f64> {
        let s = self.states.get_mut(robot)?;
        match k.checked_sub(3) {
            None => s.pose.get_mut(k),
            Some(j) => s.q.get_mut(j / JOINTS)?.get_mut(j % JOINTS),
        }
    }

    /// Component `k` of robot `robot`'s command in the last step's output (order of
    /// [`command_values`]).
    fn command(&self, robot: usize, k: usize) -> Option<f64> {
        command_component(self.out.commands.get(robot)?, k)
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
        let o = &self.out;
        let z = |v: &[f64]| v.get(s.index).copied();
        let x = match s.signal.id {
            S::U | S::Omega | S::ULat | S::Delta | S::Dq => {
                command_index(s).and_then(|(r, k)| self.command(r, k))
            }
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

    /// Runs the step of this communication point unless `step` already holds its
    /// result; true if it succeeded. Inlined: the command loop calls it per value.
    #[inline(always)]
    fn step_once(&mut self, step: &mut Option<Result<(), ModelError>>, t: f64) -> bool {
        match step {
            Some(r) => r.is_ok(),
            None => {
                let r = self.compute(t);
                *step = Some(r);
                r.is_ok()
            }
        }
    }

    /// The value of a variable that has no [`Slot`]: a stored input or parameter,
    /// or an output of the step (run through `step` at most once per call).
    fn general_value(
        &mut self,
        vr: usize,
        step: &mut Option<Result<(), ModelError>>,
        t: f64,
    ) -> Option<f64> {
        let b = *self.table.binds.get(vr)?;
        if let Some(v) = self.stored(b) {
            return Some(v);
        }
        let ok = self.step_once(step, t);
        match b {
            Bind::Signal(s) => Some(self.output(&s, ok)),
            _ => None,
        }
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

/// Component `k` of a command: u, u_lat, ω, δ, then the joint rates arm by arm
/// (`None` past [`COMMAND_VALUES`]).
fn command_component(c: &RobotCommand<f64>, k: usize) -> Option<f64> {
    match k {
        0 => Some(c.u),
        1 => Some(c.u_lat),
        2 => Some(c.omega),
        3 => Some(c.delta),
        _ => c.dq.get((k - 4) / JOINTS)?.get((k - 4) % JOINTS).copied(),
    }
}

/// [`command_component`], writable.
fn command_component_mut(c: &mut RobotCommand<f64>, k: usize) -> Option<&mut f64> {
    match k {
        0 => Some(&mut c.u),
        1 => Some(&mut c.u_lat),
        2 => Some(&mut c.omega),
        3 => Some(&mut c.delta),
        _ => c.dq.get_mut((k - 4) / JOINTS)?.get_mut((k - 4) % JOINTS),
    }
}

/// A command as [`COMMAND_VALUES`] numbers.
pub(crate) fn command_values(c: &RobotCommand<f64>) -> impl Iterator<Item = f64> + '_ {
    (0..COMMAND_VALUES).map(|k| command_component(c, k).unwrap_or(0.0))
}

/// Inverse of [`command_values`] (missing numbers are 0).
pub(crate) fn command_of(it: &mut impl Iterator<Item = f64>) -> RobotCommand<f64> {
    let mut c = RobotCommand::zero();
    for k in 0..COMMAND_VALUES {
        if let Some(x) = command_component_mut(&mut c, k) {
            *x = it.next().unwrap_or(0.0);
        }
    }
    c
}

/// The robot and component ([`ControllerModel::state`]) of a state signal: x, y, ψ,
/// then the joints arm by arm.
fn state_index(s: &SignalAt) -> Option<(usize, usize)> {
    let k = match s.signal.id {
        S::X => 0,
        S::Y => 1,
        S::Psi => 2,
        S::Q => 3 + s.arm * JOINTS + s.index,
        _ => return None,
    };
    Some((s.robot, k))
}

/// The robot and component ([`command_component`]) of a command signal.
fn command_index(s: &SignalAt) -> Option<(usize, usize)> {
    let k = match s.signal.id {
        S::U => 0,
        S::ULat => 1,
        S::Omega => 2,
        S::Delta => 3,
        S::Dq => 4 + s.arm * JOINTS + s.index,
        _ => return None,
    };
    Some((s.robot, k))
}

/// Where a variable's number lives, resolved once from its binding: the
/// per-value loops of `fmi2GetReal` and `fmi2SetReal` index with it instead of
/// matching every value's signal.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Slot {
    /// Component `k` of robot `robot`'s measured state ([`state_index`]).
    State { robot: usize, k: usize },
    /// Component `k` of robot `robot`'s command ([`command_index`]).
    Command { robot: usize, k: usize },
    /// Anything else: the binding's general path.
    Other,
}

impl Slot {
    fn of(b: &Bind) -> Slot {
        let Bind::Signal(s) = b else {
            return Slot::Other;
        };
        if let Some((robot, k)) = state_index(s) {
            Slot::State { robot, k }
        } else if let Some((robot, k)) = command_index(s) {
            Slot::Command { robot, k }
        } else {
            Slot::Other
        }
    }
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
            let vr = vr as usize;
            *o = match self.slots.get(vr) {
                Some(&Slot::State { robot, k }) => self.state(robot, k),
                Some(&Slot::Command { robot, k }) => {
                    self.step_once(&mut step, t);
                    self.command(robot, k)
                }
                _ => self.general_value(vr, &mut step, t),
            }
            .unwrap_or(0.0);
        }
        step.unwrap_or(Ok(()))
    }

    fn set_reals(&mut self, vrs: &[u32], vals: &[f64]) -> Result<(), (usize, ModelError)> {
        self.cache = None;
        for (i, (&vr, &v)) in vrs.iter().zip(vals).enumerate() {
            let vr = vr as usize;
            let slot = match self.slots.get(vr) {
                Some(&Slot::State { robot, k }) => self.state_mut(robot, k),
                _ => None,
            };
            match slot {
                Some(x) => *x = v,
                None => self.set_real(vr, v).map_err(|e| (i, e))?,
            }
        }
        Ok(())
    }

    fn set_real(&mut self, vr: usize, v: f64) -> Result<(), ModelError> {
        let b = *self
            .table
            .binds
            .get(vr)
            .ok_or(ModelError::InvalidValueReference(vr))?;
        self.store(b, v)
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
        // Only the fleet's robots have commands: the rest of the memory stays as it
        // was (at rest), and copying the fleet's part spares a 1.5 KB copy per step.
        let _ = self.compute(t);
        let h = self.ctl.history();
        let n = self.states.len();
        for (c, new) in self.committed.commands.iter_mut().zip(&h.commands).take(n) {
            *c = *new;
        }
        self.committed.t = h.t;
        self.memory_committed = true;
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
        self.memory_committed = false;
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
        self.memory_committed = false;
        self.cache = None;
        Ok(())
    }
}
