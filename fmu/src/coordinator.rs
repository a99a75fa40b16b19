//! The coordinator model (DESIGN §12.3): the end-effector positions the robots report
//! in; each robot's formation reference (`robot[i].ref.seq`, `robot[i].ref.t`,
//! `ee[e].h_d.*`, `ee[e].hdot_ref.*`) and the formation signals out, computed lazily
//! at `fmi2GetReal` like the controller's; trajectory, formation and K1, K2 tunable.
//! The references of a communication point carry the number of that point (1 at the
//! start, +1 per `fmi2DoStep`) and its time.

use crate::error::ModelError;
use crate::model::{pack, unpack, Causality as C, Model, Var};
use crate::table::{self, param_value, Bind, Table};
use crate::Kind;
use comanip_core::formation::Points;
use comanip_core::signals::{SignalAt, SignalId as S};
use comanip_core::{Coordinator, FleetConfig, Output, Reference, Status, TrajectoryKind, MAX_EE};
use comanip_fleet::Fleet;

/// The coordinator FMU's model.
pub struct CoordinatorModel {
    table: Table,
    initial_cfg: FleetConfig<f64>,
    co: Coordinator<f64>,
    /// Reported end-effector positions (inputs), m.
    h: Points<f64>,
    reference: Reference<f64>,
    out: Output<f64>,
    xdot: Points<f64>,
    status: Status,
    /// `Some((t, result))` while the outputs are valid for the inputs at time `t`.
    cache: Option<(f64, Result<(), ModelError>)>,
    /// Communication steps completed; this point's references are number `steps + 1`.
    steps: u32,
    /// The start values of the stored variables (for reset).
    initial: Vec<f64>,
}

impl CoordinatorModel {
    /// Builds the table and the coordinator from a loaded fleet.
    pub fn new(fleet: &Fleet) -> Result<Self, ModelError> {
        let cfg = fleet.config;
        let co = Coordinator::new(cfg).map_err(ModelError::InvalidFleet)?;
        let mut m = CoordinatorModel {
            table: table::build(Kind::Coordinator, fleet),
            initial_cfg: cfg,
            co,
            h: [[0.0; 3]; MAX_EE],
            reference: Reference::zero(),
            out: Output::zero(),
            xdot: [[0.0; 3]; MAX_EE],
            status: Status::default(),
            cache: None,
            steps: 0,
            initial: Vec::new(),
        };
        let starts: Vec<(Bind, f64)> = m
            .table
            .vars
            .iter()
            .zip(&m.table.binds)
            .filter_map(|(v, b)| Some((*b, v.start?)))
            .filter(|(b, _)| matches!(b, Bind::Signal(_)))
            .collect();
        for (b, v) in starts {
            m.store(b, v)?;
        }
        m.initial = m.stored_values();
        Ok(m)
    }

    fn compute(&mut self, t: f64) -> Result<(), ModelError> {
        if let Some((ct, r)) = self.cache {
            if ct == t {
                return r;
            }
        }
        let reference = match self.co.config().trajectory.kind {
            TrajectoryKind::External => Some(&self.reference),
            _ => None,
        };
        let r = self
            .co
            .step(t, &self.h, reference, &mut self.out, &mut self.xdot)
            .map(|st| self.status = st)
            .map_err(|error| ModelError::Controller { t, error });
        self.cache = Some((t, r));
        r
    }

    fn input_mut(&mut self, s: &SignalAt) -> Option<&mut f64> {
        let c = match s.signal.id {
            S::HX => 0,
            S::HY => 1,
            S::HZ => 2,
            S::RefZetaD => return self.reference.zeta_d.get_mut(s.index),
            S::RefZetaDDot => return self.reference.zeta_d_dot.get_mut(s.index),
            _ => return None,
        };
        self.h.get_mut(s.ee)?.get_mut(c)
    }

    /// Value of an input or parameter (no computation); `None` for outputs.
    fn stored(&self, b: Bind) -> Option<f64> {
        match b {
            Bind::Param(at) => Some(param_value(self.co.config(), at)),
            Bind::Signal(s) => match s.signal.id {
                S::HX | S::HY | S::HZ => {
                    let c = [S::HX, S::HY, S::HZ]
                        .iter()
                        .position(|x| *x == s.signal.id)?;
                    self.h.get(s.ee)?.get(c).copied()
                }
                S::RefZetaD => self.reference.zeta_d.get(s.index).copied(),
                S::RefZetaDDot => self.reference.zeta_d_dot.get(s.index).copied(),
                _ => None,
            },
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
                let mut cfg = *self.co.config();
                table::write_param(&mut cfg, at, v);
                self.co
                    .retune(&cfg)
                    .map_err(|error| ModelError::Refused { value: v, error })
            }
            _ => Err(ModelError::NotSettable),
        }
    }

    /// An output of the last evaluation at time `t`.
    fn output(&self, s: &SignalAt, t: f64) -> f64 {
        let o = &self.out;
        let z = |v: &[f64]| v.get(s.index).copied();
        let p = |pts: &Points<f64>, c: usize| pts.get(s.ee).map(|h| h[c]);
        let x = match s.signal.id {
            S::Zeta => z(&o.zeta),
            S::ZetaD => z(&o.zeta_d),
            S::Error => z(&o.error),
            S::V => Some(o.lyapunov),
            S::Status => Some(f64::from(self.status.0)),
            S::RefSeq => Some(f64::from(self.steps + 1)),
            S::RefT => Some(t),
            S::HdX => p(&o.ee_d, 0),
            S::HdY => p(&o.ee_d, 1),
            S::HdZ => p(&o.ee_d, 2),
            S::HdotX => p(&self.xdot, 0),
            S::HdotY => p(&self.xdot, 1),
            S::HdotZ => p(&self.xdot, 2),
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

    fn stored_values(&self) -> Vec<f64> {
        self.stored_vrs()
            .map(|vr| self.stored(self.table.binds[vr]).unwrap_or(0.0))
            .collect()
    }

    /// Stores `vals` (one per stored variable); on error nothing changes.
    fn store_all(&mut self, vals: &[f64]) -> Result<(), ModelError> {
        let vrs: Vec<usize> = self.stored_vrs().collect();
        let backup = (self.co, self.h, self.reference);
        for (vr, v) in vrs.iter().zip(vals) {
            if let Err(e) = self.store(self.table.binds[*vr], *v) {
                (self.co, self.h, self.reference) = backup;
                return Err(e);
            }
        }
        Ok(())
    }
}

impl Model for CoordinatorModel {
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
            Bind::Signal(s) => r.map(|_| self.output(&s, t)),
            _ => Err(ModelError::InvalidValueReference(vr)),
        }
    }

    fn set_real(&mut self, vr: usize, v: f64) -> Result<(), ModelError> {
        self.store(self.table.binds[vr], v)
    }

    fn get_integer(&mut self, vr: usize, t: f64) -> Result<i32, ModelError> {
        match self.table.binds[vr] {
            Bind::Signal(s) if s.signal.id == S::RefSeq => Ok(self.output(&s, t) as i32),
            Bind::Signal(s) if s.signal.id == S::Status => {
                self.compute(t)?;
                Ok(self.output(&s, t) as i32)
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

    fn do_step(&mut self, _t: f64, _h: f64) -> Result<(), ModelError> {
        self.steps = self.steps.saturating_add(1);
        self.cache = None;
        Ok(())
    }

    fn reset(&mut self) {
        // The initial configuration was valid when the instance was created.
        if let Ok(c) = Coordinator::new(self.initial_cfg) {
            self.co = c;
        }
        let initial = self.initial.clone();
        let _ = self.store_all(&initial);
        self.steps = 0;
        self.cache = None;
    }

    fn save(&self) -> Vec<u8> {
        let mut vals = self.stored_values();
        vals.push(f64::from(self.steps));
        pack(&vals)
    }

    fn restore(&mut self, bytes: &[u8]) -> Result<(), ModelError> {
        let n = self.stored_vrs().count();
        let vals = unpack(bytes, n + 1).ok_or(ModelError::StateSize)?;
        let steps = vals[n];
        if !(steps >= 0.0 && steps <= f64::from(u32::MAX) && steps.fract() == 0.0) {
            return Err(ModelError::StateSize);
        }
        self.store_all(&vals[..n])?;
        self.steps = steps as u32;
        self.cache = None;
        Ok(())
    }
}
