//! The model of one robot's controller (DESIGN §12.3): that robot's measured state
//! (the plant's names) and its formation reference in; its commands, status flags,
//! the age of the reference used and its end-effector report out, computed lazily at
//! `fmi2GetReal` like the controller's. Its own rows, k3, k4 and `[control]` are
//! tunable. A reference input is taken when its sequence number is new (and ≥ 1); an
//! older one is ignored; past `[control] reference_timeout` the robot stops (flag 64).

use crate::controller::{command_of, command_values, COMMAND_VALUES};
use crate::error::ModelError;
use crate::model::{pack, unpack, Causality as C, Model, Var};
use crate::table::{self, param_value, Bind, Table};
use crate::Kind;
use comanip_core::signals::{SignalAt, SignalId as S};
use comanip_core::{
    FleetConfig, RobotController, RobotMemory, RobotOutput, RobotReference, RobotState, MAX_ARMS,
};
use comanip_fleet::Fleet;

/// One robot controller FMU's model.
pub struct RobotModel {
    table: Table,
    robot: usize,
    /// Global index of the robot's first end-effector.
    first_ee: usize,
    initial_cfg: FleetConfig<f64>,
    cfg: FleetConfig<f64>,
    /// The controller at the start of the current communication step; every
    /// evaluation at this point starts from it, `doStep` commits the last one.
    committed: RobotController<f64>,
    work: RobotController<f64>,
    state: RobotState<f64>,
    /// The reference inputs.
    reference: RobotReference<f64>,
    out: RobotOutput<f64>,
    cache: Option<(f64, Result<(), ModelError>)>,
}

impl RobotModel {
    /// Builds the table and the controller of robot `robot` (0-based) of a fleet.
    pub fn new(fleet: &Fleet, robot: usize) -> Result<Self, ModelError> {
        let cfg = fleet.config;
        let ctl = RobotController::new(&cfg, robot).map_err(ModelError::InvalidFleet)?;
        let n_arms = ctl.config().n_arms;
        Ok(RobotModel {
            table: table::build(Kind::Robot(robot), fleet),
            robot,
            first_ee: cfg.robots().iter().take(robot).map(|r| r.n_arms).sum(),
            initial_cfg: cfg,
            cfg,
            committed: ctl,
            work: ctl,
            state: RobotState::initial(ctl.config()),
            reference: RobotReference::empty(robot, n_arms),
            out: RobotOutput::zero(),
            cache: None,
        })
    }

    fn compute(&mut self, t: f64) -> Result<(), ModelError> {
        if let Some((ct, r)) = self.cache {
            if ct == t {
                return r;
            }
        }
        self.work = self.committed;
        if self.reference.seq >= 1 {
            // A reference not newer than the current one is ignored (DESIGN §12.2).
            let _ = self.work.accept(&self.reference);
        }
        let r = self
            .work
            .step(t, &self.state, &mut self.out)
            .map(|_| ())
            .map_err(|error| ModelError::Controller { t, error });
        self.cache = Some((t, r));
        r
    }

    /// Value of an input or parameter (no computation); `None` for outputs.
    fn stored(&self, b: Bind) -> Option<f64> {
        let (mut st, mut r) = (self.state, self.reference);
        match b {
            Bind::Param(at) => Some(param_value(&self.cfg, at)),
            Bind::Signal(s) if s.signal.id == S::RefSeq => Some(f64::from(r.seq)),
            Bind::Signal(s) => slot(&mut st, &mut r, self.first_ee, &s).map(|x| *x),
            _ => None,
        }
    }

    fn store(&mut self, b: Bind, v: f64) -> Result<(), ModelError> {
        self.cache = None;
        match b {
            Bind::Signal(s) if s.signal.id == S::RefSeq => {
                if !(0.0..=f64::from(u32::MAX)).contains(&v) || v.fract() != 0.0 {
                    return Err(ModelError::OutOfRange {
                        name: "ref.seq",
                        value: v,
                    });
                }
                self.reference.seq = v as u32;
                Ok(())
            }
            Bind::Signal(s) => {
                let x = slot(&mut self.state, &mut self.reference, self.first_ee, &s);
                *x.ok_or(ModelError::NotSettable)? = v;
                Ok(())
            }
            Bind::Param(at) => {
                let mut cfg = self.cfg;
                table::write_param(&mut cfg, at, v);
                let mut next = self.committed;
                next.retune(&cfg)
                    .map_err(|error| ModelError::Refused { value: v, error })?;
                (self.cfg, self.committed) = (cfg, next);
                Ok(())
            }
            _ => Err(ModelError::NotSettable),
        }
    }

    /// An output of the last evaluation.
    fn output(&self, s: &SignalAt) -> f64 {
        let c = &self.out.command;
        let a = s.ee.wrapping_sub(self.first_ee);
        let h = |k: usize| self.out.ee.get(a).map(|p| p[k]);
        let x = match s.signal.id {
            S::U => Some(c.u),
            S::Omega => Some(c.omega),
            S::ULat => Some(c.u_lat),
            S::Delta => Some(c.delta),
            S::Dq => c.dq.get(s.arm).and_then(|q| q.get(s.index).copied()),
            S::RobotStatus => Some(f64::from(self.out.status.0)),
            S::RefAge => Some(self.out.reference_age),
            S::HX => h(0),
            S::HY => h(1),
            S::HZ => h(2),
            _ => None,
        };
        x.unwrap_or(0.0)
    }

    fn stored_vrs(&self) -> Vec<usize> {
        (0..self.table.vars.len())
            .filter(|&vr| self.table.vars[vr].causality != C::Output)
            .collect()
    }
}

/// The input a signal is bound to (state or reference; not `ref.seq`).
fn slot<'a>(
    st: &'a mut RobotState<f64>,
    r: &'a mut RobotReference<f64>,
    first_ee: usize,
    s: &SignalAt,
) -> Option<&'a mut f64> {
    let a = s.ee.wrapping_sub(first_ee);
    let c = match s.signal.id {
        S::X => return Some(&mut st.pose[0]),
        S::Y => return Some(&mut st.pose[1]),
        S::Psi => return Some(&mut st.pose[2]),
        S::Q => return st.q.get_mut(s.arm)?.get_mut(s.index),
        S::RefT => return Some(&mut r.t),
        S::HdX | S::HdotX => 0,
        S::HdY | S::HdotY => 1,
        S::HdZ | S::HdotZ => 2,
        _ => return None,
    };
    let p = match s.signal.id {
        S::HdX | S::HdY | S::HdZ => &mut r.h_d,
        _ => &mut r.hdot_ref,
    };
    p.get_mut(a)?.get_mut(c)
}

/// Numbers in a saved [`RobotMemory`]: reference present, seq, t, h_d and ḣ_ref per
/// arm; the rate per arm; the last command; the last time (NaN: none).
const MEMORY_VALUES: usize = 3 + 9 * MAX_ARMS + COMMAND_VALUES + 1;

fn memory_values(m: &RobotMemory<f64>) -> Vec<f64> {
    let r = m.reference;
    let mut v = vec![
        f64::from(u8::from(r.is_some())),
        r.map_or(0.0, |r| f64::from(r.seq)),
        r.map_or(0.0, |r| r.t),
    ];
    for p in r.iter().flat_map(|r| r.h_d.iter().chain(&r.hdot_ref)) {
        v.extend_from_slice(p);
    }
    v.resize(3 + 6 * MAX_ARMS, 0.0);
    v.extend(m.rate.iter().flatten());
    v.extend(command_values(&m.prev));
    v.push(m.last_t.unwrap_or(f64::NAN));
    v
}

fn memory_of(v: &[f64], robot: usize, n_arms: usize) -> Option<RobotMemory<f64>> {
    let mut it = v.iter().copied();
    let (present, seq, t) = (it.next()?, it.next()?, it.next()?);
    let mut r = RobotReference::empty(robot, n_arms);
    (r.seq, r.t) = (seq as u32, t);
    for p in r.h_d.iter_mut().chain(r.hdot_ref.iter_mut()).flatten() {
        *p = it.next()?;
    }
    let mut rate = [[0.0; 3]; MAX_ARMS];
    for x in rate.iter_mut().flatten() {
        *x = it.next()?;
    }
    let prev = command_of(&mut it);
    let last_t = it.next().filter(|t| !t.is_nan());
    Some(RobotMemory {
        reference: (present == 1.0).then_some(r),
        rate,
        prev,
        last_t,
    })
}

impl Model for RobotModel {
    fn table(&self) -> &[Var] {
        &self.table.vars
    }

    fn get_real(&mut self, vr: usize, t: f64) -> Result<f64, ModelError> {
        let b = self.table.binds[vr];
        if let Some(v) = self.stored(b) {
            return Ok(v);
        }
        let r = self.compute(t);
        match b {
            Bind::Signal(s) => r.map(|_| self.output(&s)),
            _ => Err(ModelError::InvalidValueReference(vr)),
        }
    }

    fn set_real(&mut self, vr: usize, v: f64) -> Result<(), ModelError> {
        self.store(self.table.binds[vr], v)
    }

    fn get_integer(&mut self, vr: usize, t: f64) -> Result<i32, ModelError> {
        match self.table.binds[vr] {
            Bind::Signal(s) if s.signal.id == S::RefSeq => Ok(self.reference.seq as i32),
            Bind::Signal(s) if s.signal.id == S::RobotStatus => {
                self.compute(t)?;
                Ok(self.output(&s) as i32)
            }
            _ => Err(ModelError::NotInteger),
        }
    }

    fn set_integer(&mut self, vr: usize, v: i32) -> Result<(), ModelError> {
        match self.table.binds[vr] {
            b @ Bind::Signal(s) if s.signal.id == S::RefSeq => self.store(b, f64::from(v)),
            _ => Err(ModelError::NotSettable),
        }
    }

    fn exit_initialization(&mut self, _t: f64) -> Result<(), ModelError> {
        self.cache = None;
        Ok(())
    }

    fn do_step(&mut self, t: f64, _h: f64) -> Result<(), ModelError> {
        // This point's command holds over the step; the next point's limits act on
        // its change (an error here already made it zero).
        let _ = self.compute(t);
        self.committed = self.work;
        self.cache = None;
        Ok(())
    }

    fn reset(&mut self) {
        // The initial configuration was valid when the instance was created.
        if let Ok(ctl) = RobotController::new(&self.initial_cfg, self.robot) {
            (self.committed, self.work, self.cfg) = (ctl, ctl, self.initial_cfg);
            self.state = RobotState::initial(ctl.config());
            self.reference = RobotReference::empty(self.robot, ctl.config().n_arms);
            self.out = RobotOutput::zero();
        }
        self.cache = None;
    }

    fn save(&self) -> Vec<u8> {
        let mut vals: Vec<f64> = self
            .stored_vrs()
            .into_iter()
            .map(|vr| self.stored(self.table.binds[vr]).unwrap_or(0.0))
            .collect();
        vals.extend(memory_values(&self.committed.memory()));
        pack(&vals)
    }

    fn restore(&mut self, bytes: &[u8]) -> Result<(), ModelError> {
        let vrs = self.stored_vrs();
        let vals = unpack(bytes, vrs.len() + MEMORY_VALUES).ok_or(ModelError::StateSize)?;
        let n_arms = self.committed.config().n_arms;
        let memory =
            memory_of(&vals[vrs.len()..], self.robot, n_arms).ok_or(ModelError::StateSize)?;
        let backup = (self.cfg, self.committed, self.state, self.reference);
        let mut result = Ok(());
        for (vr, v) in vrs.iter().zip(&vals) {
            result = result.and_then(|_| self.store(self.table.binds[*vr], *v));
        }
        result = result.and_then(|_| {
            self.committed
                .set_memory(&memory)
                .map_err(|_| ModelError::StateSize)
        });
        if let Err(e) = result {
            (self.cfg, self.committed, self.state, self.reference) = backup;
            self.cache = None;
            return Err(e);
        }
        self.work = self.committed;
        self.cache = None;
        Ok(())
    }
}
