//! The network model (DESIGN §12.4): between the coordinator and the robots, each
//! robot's formation reference is one message. A message is sent when its sequence
//! number (`sent.robot[i].ref.seq`, ≥ 1) changes at a communication point; it is
//! lost with probability `network.loss`, drawn from `network.seed`, the robot and the
//! sequence number alone ([`lost`]); otherwise it is delivered at its own time stamp
//! (`ref.t`) + `network.delay`, at the first communication point not before that
//! (1 ns tolerance). The outputs hold each robot's newest delivered message (zeros,
//! sequence number 0, before the first). So the result does not depend on the
//! master's step size beyond that rounding up to its communication points.

use crate::error::ModelError;
use crate::model::{pack, unpack, Model, Var};
use crate::table::{self, Bind, NetVar, Table};
use crate::Kind;
use comanip_core::signals::{Kind as SigKind, Scope, SignalId as S};
use comanip_fleet::Fleet;
use std::collections::VecDeque;

/// Tolerance of the delivery time, s (times are sums of steps: rounding).
const TIME_TOLERANCE: f64 = 1e-9;

/// Whether message `seq` of robot `robot` (0-based) is lost with probability `p`
/// under `seed`: `u < p` for `u` the top 53 bits of SplitMix64's output for
/// `x = seed · 0x9E3779B97F4A7C15 ⊕ (robot << 40) ⊕ seq` (wrapping, seed as an
/// unsigned 32-bit number), divided by 2⁵³.
pub fn lost(seed: i32, robot: usize, seq: u32, p: f64) -> bool {
    let x = u64::from(seed as u32).wrapping_mul(0x9E37_79B9_7F4A_7C15)
        ^ ((robot as u64) << 40)
        ^ u64::from(seq);
    let mut z = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    ((z >> 11) as f64) * (1.0 / (1u64 << 53) as f64) < p
}

/// One robot's link: where its message's fields are, and what is in flight.
#[derive(Clone, Debug, PartialEq)]
struct Link {
    /// Positions of the message's fields among the relayed signals.
    fields: Vec<usize>,
    /// Position of the sequence number and of the time stamp within `fields`.
    seq_at: usize,
    t_at: usize,
    /// The last sequence number sent.
    last_seq: u32,
    /// Messages in flight, oldest first (field values).
    queue: VecDeque<Vec<f64>>,
    /// The newest delivered message (field values).
    delivered: Vec<f64>,
}

/// What the network carries from one communication point to the next.
#[derive(Clone, Debug, PartialEq)]
struct Flight {
    links: Vec<Link>,
    sent: u32,
    lost: u32,
}

/// The network FMU's model.
pub struct NetworkModel {
    table: Table,
    /// Position among the relayed signals of each variable bound to one.
    pos: Vec<Option<usize>>,
    /// The `sent.*` inputs, by position.
    inputs: Vec<f64>,
    delay: f64,
    loss: f64,
    seed: i32,
    initial: Flight,
    /// The state at the start of the current communication step.
    committed: Flight,
    /// `Some((t, state))`: `committed` advanced to `t` with the current inputs.
    cache: Option<(f64, Flight)>,
}

impl NetworkModel {
    /// Builds the table and the links of a fleet.
    pub fn new(fleet: &Fleet) -> Result<Self, ModelError> {
        let cfg = &fleet.config;
        let table = table::build(Kind::Network, fleet);
        let mut relayed = Vec::new();
        let mut pos = Vec::new();
        for b in &table.binds {
            pos.push(match b {
                Bind::Sent(s) => {
                    relayed.push(*s);
                    Some(relayed.len() - 1)
                }
                Bind::Signal(s) => relayed.iter().position(|x| x == s),
                _ => None,
            });
        }
        let mut links = Vec::new();
        for i in 0..cfg.n_robots {
            let fields: Vec<usize> = (0..relayed.len())
                .filter(|&k| match relayed[k].signal.scope {
                    Scope::Ee => table::robot_of_ee(cfg, relayed[k].ee) == i,
                    _ => relayed[k].robot == i,
                })
                .collect();
            let at = |id| fields.iter().position(|&k| relayed[k].signal.id == id);
            let (Some(seq_at), Some(t_at)) = (at(S::RefSeq), at(S::RefT)) else {
                return Err(ModelError::NotSettable);
            };
            links.push(Link {
                delivered: vec![0.0; fields.len()],
                fields,
                seq_at,
                t_at,
                last_seq: 0,
                queue: VecDeque::new(),
            });
        }
        let initial = Flight {
            links,
            sent: 0,
            lost: 0,
        };
        Ok(NetworkModel {
            inputs: vec![0.0; relayed.len()],
            table,
            pos,
            delay: 0.0,
            loss: 0.0,
            seed: 1,
            committed: initial.clone(),
            initial,
            cache: None,
        })
    }

    /// `committed` advanced to time `t` with the current inputs: a new message of
    /// each robot sent (or lost), every message due by `t` delivered.
    fn advanced(&self, t: f64) -> Flight {
        let mut f = self.committed.clone();
        let (mut sent, mut lost_n) = (f.sent, f.lost);
        for (robot, l) in f.links.iter_mut().enumerate() {
            let msg: Vec<f64> = l.fields.iter().map(|&k| self.inputs[k]).collect();
            let seq = msg[l.seq_at] as u32;
            if seq >= 1 && seq != l.last_seq {
                l.last_seq = seq;
                sent = sent.saturating_add(1);
                if lost(self.seed, robot, seq, self.loss) {
                    lost_n = lost_n.saturating_add(1);
                } else {
                    l.queue.push_back(msg);
                }
            }
            while let Some(m) = l.queue.front() {
                if m[l.t_at] + self.delay > t + TIME_TOLERANCE {
                    break;
                }
                l.delivered = l.queue.pop_front().unwrap_or_default();
            }
        }
        (f.sent, f.lost) = (sent, lost_n);
        f
    }

    fn at(&mut self, t: f64) -> &Flight {
        if !matches!(&self.cache, Some((ct, _)) if *ct == t) {
            self.cache = Some((t, self.advanced(t)));
        }
        match &self.cache {
            Some((_, f)) => f,
            None => &self.committed,
        }
    }

    /// The delivered value at relayed position `k`.
    fn delivered(f: &Flight, k: usize) -> f64 {
        f.links
            .iter()
            .find_map(|l| {
                let j = l.fields.iter().position(|&x| x == k)?;
                l.delivered.get(j).copied()
            })
            .unwrap_or(0.0)
    }

    fn set(&mut self, vr: usize, v: f64) -> Result<(), ModelError> {
        let out_of_range = |name| Err(ModelError::OutOfRange { name, value: v });
        match self.table.binds[vr] {
            Bind::Sent(s) if s.signal.kind == SigKind::Integer && v < 0.0 => {
                out_of_range("sent sequence number")
            }
            Bind::Sent(_) => {
                let k = self.pos[vr].ok_or(ModelError::NotSettable)?;
                self.inputs[k] = v;
                Ok(())
            }
            Bind::Net(NetVar::Delay) if v >= 0.0 && v.is_finite() => {
                self.delay = v;
                Ok(())
            }
            Bind::Net(NetVar::Delay) => out_of_range("network.delay"),
            Bind::Net(NetVar::Loss) if (0.0..=1.0).contains(&v) => {
                self.loss = v;
                Ok(())
            }
            Bind::Net(NetVar::Loss) => out_of_range("network.loss"),
            _ => Err(ModelError::NotSettable),
        }
        .inspect(|_| self.cache = None)
    }

    fn flight_values(f: &Flight) -> Vec<f64> {
        let mut v = vec![f64::from(f.sent), f64::from(f.lost)];
        for l in &f.links {
            v.push(f64::from(l.last_seq));
            v.extend_from_slice(&l.delivered);
            v.push(l.queue.len() as f64);
            v.extend(l.queue.iter().flatten());
        }
        v
    }

    /// Inverse of [`NetworkModel::flight_values`] for this model's links.
    fn flight_of(&self, v: &[f64]) -> Option<Flight> {
        let mut it = v.iter().copied();
        let count = |it: &mut dyn Iterator<Item = f64>| {
            let x = it.next()?;
            (x >= 0.0 && x <= f64::from(u32::MAX) && x.fract() == 0.0).then_some(x as u32)
        };
        let mut f = self.initial.clone();
        (f.sent, f.lost) = (count(&mut it)?, count(&mut it)?);
        for l in f.links.iter_mut() {
            l.last_seq = count(&mut it)?;
            for x in l.delivered.iter_mut() {
                *x = it.next()?;
            }
            for _ in 0..count(&mut it)? {
                let m: Vec<f64> = it.by_ref().take(l.fields.len()).collect();
                if m.len() != l.fields.len() {
                    return None;
                }
                l.queue.push_back(m);
            }
        }
        it.next().is_none().then_some(f)
    }
}

impl Model for NetworkModel {
    fn table(&self) -> &[Var] {
        &self.table.vars
    }

    fn get_real(&mut self, vr: usize, t: f64) -> Result<f64, ModelError> {
        match self.table.binds[vr] {
            Bind::Sent(_) => Ok(self.pos[vr].map_or(0.0, |k| self.inputs[k])),
            Bind::Net(NetVar::Delay) => Ok(self.delay),
            Bind::Net(NetVar::Loss) => Ok(self.loss),
            Bind::Signal(_) => {
                let k = self.pos[vr].ok_or(ModelError::InvalidValueReference(vr))?;
                Ok(Self::delivered(self.at(t), k))
            }
            _ => Err(ModelError::InvalidValueReference(vr)),
        }
    }

    fn set_real(&mut self, vr: usize, v: f64) -> Result<(), ModelError> {
        self.set(vr, v)
    }

    fn get_integer(&mut self, vr: usize, t: f64) -> Result<i32, ModelError> {
        let clip = |x: u32| i32::try_from(x).unwrap_or(i32::MAX);
        match self.table.binds[vr] {
            Bind::Net(NetVar::Seed) => Ok(self.seed),
            Bind::Net(NetVar::Sent) => Ok(clip(self.at(t).sent)),
            Bind::Net(NetVar::Lost) => Ok(clip(self.at(t).lost)),
            Bind::Sent(s) | Bind::Signal(s) if s.signal.kind == SigKind::Integer => {
                self.get_real(vr, t).map(|x| x as i32)
            }
            _ => Err(ModelError::NotInteger),
        }
    }

    fn set_integer(&mut self, vr: usize, v: i32) -> Result<(), ModelError> {
        match self.table.binds[vr] {
            Bind::Net(NetVar::Seed) => {
                self.seed = v;
                self.cache = None;
                Ok(())
            }
            Bind::Sent(s) if s.signal.kind == SigKind::Integer => self.set(vr, f64::from(v)),
            Bind::Sent(_) | Bind::Signal(_) | Bind::Net(_) => Err(ModelError::NotSettable),
            _ => Err(ModelError::NotInteger),
        }
    }

    fn exit_initialization(&mut self, _t: f64) -> Result<(), ModelError> {
        self.cache = None;
        Ok(())
    }

    fn do_step(&mut self, t: f64, _h: f64) -> Result<(), ModelError> {
        self.committed = self.at(t).clone();
        self.cache = None;
        Ok(())
    }

    fn reset(&mut self) {
        self.inputs.fill(0.0);
        (self.delay, self.loss, self.seed) = (0.0, 0.0, 1);
        self.committed = self.initial.clone();
        self.cache = None;
    }

    fn save(&self) -> Vec<u8> {
        let mut v = self.inputs.clone();
        v.extend([self.delay, self.loss, f64::from(self.seed)]);
        v.extend(Self::flight_values(&self.committed));
        pack(&v)
    }

    fn restore(&mut self, bytes: &[u8]) -> Result<(), ModelError> {
        if bytes.len() % 8 != 0 {
            return Err(ModelError::StateSize);
        }
        let v = unpack(bytes, bytes.len() / 8).ok_or(ModelError::StateSize)?;
        let n = self.inputs.len();
        let (head, rest) = v.split_at_checked(n + 3).ok_or(ModelError::StateSize)?;
        let (delay, loss, seed) = (head[n], head[n + 1], head[n + 2]);
        let ok = delay >= 0.0
            && delay.is_finite()
            && (0.0..=1.0).contains(&loss)
            && seed.fract() == 0.0
            && (f64::from(i32::MIN)..=f64::from(i32::MAX)).contains(&seed);
        let flight = self
            .flight_of(rest)
            .filter(|_| ok)
            .ok_or(ModelError::StateSize)?;
        self.inputs.copy_from_slice(&head[..n]);
        (self.delay, self.loss, self.seed) = (delay, loss, seed as i32);
        self.committed = flight;
        self.cache = None;
        Ok(())
    }
}
