//! Fleet files (SPEC §6): TOML → the core's fixed-size [`FleetConfig`], with
//! errors that name the key and what is wrong, and the native closed loop
//! (controller + RK4 plant, zero-order hold, SPEC §4 "Sampling").
//!
//! Optional keys and their defaults (beyond SPEC §6):
//!
//! | key | default |
//! |---|---|
//! | `[trajectory] center` | `[0, 0, 0]`; `radius` 1 m; `period` 60 s; `velocity` `[0, 0, 0]` |
//! | `[formation] weighting` | `"midpoint"`; `theta` `"tangent"` |
//! | `[gains] k1, k2, k3, k4` | 0.5, 1.0, 0.5, 1.0 |
//! | `[control] mode` | `"robust"`; robust parameters as [`RobustParams::default`] |
//! | `[control] platform_weight, joint_weight, damping_threshold, damping_max, posture_gain, base_heading_gain, base_reach_gain, max_speed, max_yaw_rate, max_joint_rate` | 5, 1, 0.05, 0.05, 1, 2, 1, 1.5 m/s, 3 rad/s, 3 rad/s |
//! | `[[robot]] name` | `r<i>`; `height` 0 m; `pose` `[0, 0, 0]` |
//! | `[[robot.arm]] mount` | `[0, 0]`; `q` `[0, 0, 0, 0]`; `q_nominal` = `q`; `reach` = horizontal reach at `q_nominal` |
//! | `[simulation] step` | 0.01 s; `duration` 3 laps for circle/figure-eight (at least 60 s), else 60 s |

use comanip_core::{
    robot::arm_reach, ArmConfig, ControlMode, Controller, FleetConfig, Output, Plant, Platform,
    RobotCommand, RobotConfig, RobotState, RobustParams, ThetaMode, Trajectory, Weighting,
    MAX_ARMS, MAX_EE, MAX_ROBOTS, MAX_SHAPES,
};
use std::fmt;
use std::path::Path;
use toml::{Table, Value};

mod reference;
pub use reference::{reference_fleet_path, REFERENCE_FLEETS};

/// A loaded fleet file.
#[derive(Clone, Debug)]
pub struct Fleet {
    /// `name` (default: the file stem, or `"fleet"`).
    pub name: String,
    /// Robot names in file order.
    pub robot_names: Vec<String>,
    /// The core's configuration.
    pub config: FleetConfig<f64>,
    /// Whether `k1` and `k2` were given as 3M lists (else scalars).
    pub gains_are_lists: [bool; 2],
    /// Whether `k3` and `k4` were given as `[x, y, z]` lists (else scalars).
    pub ee_gains_are_lists: [bool; 2],
    /// Non-fatal findings: unknown keys, paths a car-like robot cannot follow.
    pub warnings: Vec<String>,
    /// Control period Δt, s (`[simulation] step`).
    pub step: f64,
    /// Default simulated duration, s (`[simulation] duration`).
    pub duration: f64,
}

/// A fleet file that cannot be used: the key (a TOML path) and what is wrong.
#[derive(Clone, Debug, PartialEq)]
pub struct FleetError {
    /// Offending key, e.g. `robot[2].arm[1].links`; empty for syntax errors.
    pub key: String,
    /// What is wrong.
    pub message: String,
}

impl fmt::Display for FleetError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.key.is_empty() {
            write!(f, "{}", self.message)
        } else {
            write!(f, "{}: {}", self.key, self.message)
        }
    }
}

impl std::error::Error for FleetError {}

fn err<T>(key: &str, message: impl Into<String>) -> Result<T, FleetError> {
    Err(FleetError {
        key: key.to_string(),
        message: message.into(),
    })
}

/// Reads and parses a fleet file; the name defaults to the file stem.
pub fn load(path: &Path) -> Result<Fleet, FleetError> {
    let text = std::fs::read_to_string(path).map_err(|e| FleetError {
        key: String::new(),
        message: format!("cannot read {}: {e}", path.display()),
    })?;
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "fleet".into());
    parse_named(&text, &stem)
}

/// Parses fleet-file text.
pub fn parse(text: &str) -> Result<Fleet, FleetError> {
    parse_named(text, "fleet")
}

struct Reader<'a> {
    table: &'a Table,
    path: String,
    used: Vec<&'static str>,
}

impl<'a> Reader<'a> {
    fn new(table: &'a Table, path: impl Into<String>) -> Self {
        Reader {
            table,
            path: path.into(),
            used: Vec::new(),
        }
    }
    fn key(&self, k: &str) -> String {
        if self.path.is_empty() {
            k.to_string()
        } else {
            format!("{}.{}", self.path, k)
        }
    }
    fn get(&mut self, k: &'static str) -> Option<&'a Value> {
        self.used.push(k);
        self.table.get(k)
    }
    fn number_value(&self, k: &str, v: &Value) -> Result<f64, FleetError> {
        let x = match v {
            Value::Float(x) => *x,
            Value::Integer(i) => *i as f64,
            other => {
                return err(
                    &self.key(k),
                    format!("expected a number, got {}", other.type_str()),
                )
            }
        };
        if !x.is_finite() {
            return err(&self.key(k), "must be finite");
        }
        Ok(x)
    }
    fn number(&mut self, k: &'static str, default: Option<f64>) -> Result<f64, FleetError> {
        match self.get(k) {
            Some(v) => self.number_value(k, v),
            None => default.map_or_else(|| err(&self.key(k), "missing"), Ok),
        }
    }
    fn list_value(&self, k: &str, v: &Value, n: Option<usize>) -> Result<Vec<f64>, FleetError> {
        let Value::Array(a) = v else {
            return err(
                &self.key(k),
                format!("expected a list of numbers, got {}", v.type_str()),
            );
        };
        if let Some(n) = n {
            if a.len() != n {
                return err(
                    &self.key(k),
                    format!("expected {n} numbers, got {}", a.len()),
                );
            }
        }
        a.iter()
            .enumerate()
            .map(|(i, x)| self.number_value(&format!("{k}[{}]", i + 1), x))
            .collect()
    }
    fn list<const N: usize>(
        &mut self,
        k: &'static str,
        default: Option<[f64; N]>,
    ) -> Result<[f64; N], FleetError> {
        match self.get(k) {
            Some(v) => {
                let l = self.list_value(k, v, Some(N))?;
                let mut o = [0.0; N];
                o.copy_from_slice(&l);
                Ok(o)
            }
            None => default.map_or_else(|| err(&self.key(k), "missing"), Ok),
        }
    }
    fn string(&mut self, k: &'static str) -> Result<Option<&'a str>, FleetError> {
        match self.get(k) {
            None => Ok(None),
            Some(Value::String(s)) => Ok(Some(s.as_str())),
            Some(v) => err(
                &self.key(k),
                format!("expected a string, got {}", v.type_str()),
            ),
        }
    }
    fn choice<T: Copy>(
        &mut self,
        k: &'static str,
        options: &[(&str, T)],
        default: T,
    ) -> Result<T, FleetError> {
        let Some(s) = self.string(k)? else {
            return Ok(default);
        };
        options
            .iter()
            .find(|(n, _)| *n == s)
            .map(|(_, t)| *t)
            .map_or_else(
                || {
                    let names: Vec<&str> = options.iter().map(|(n, _)| *n).collect();
                    err(
                        &self.key(k),
                        format!(
                            "unknown value \"{s}\" (expected one of: {})",
                            names.join(", ")
                        ),
                    )
                },
                Ok,
            )
    }
    fn sub(&mut self, k: &'static str) -> Result<Option<&'a Table>, FleetError> {
        match self.get(k) {
            None => Ok(None),
            Some(Value::Table(t)) => Ok(Some(t)),
            Some(v) => err(
                &self.key(k),
                format!("expected a table, got {}", v.type_str()),
            ),
        }
    }
    fn unknown(&self, warnings: &mut Vec<String>) {
        for k in self.table.keys() {
            if !self.used.iter().any(|u| u == k) {
                warnings.push(format!("{}: unknown key (ignored)", self.key(k)));
            }
        }
    }
}

/// Positive-number check with the key in the message.
fn positive(key: &str, x: f64) -> Result<f64, FleetError> {
    if x > 0.0 {
        Ok(x)
    } else {
        err(key, format!("must be > 0, got {x}"))
    }
}
fn non_negative(key: &str, x: f64) -> Result<f64, FleetError> {
    if x >= 0.0 {
        Ok(x)
    } else {
        err(key, format!("must be >= 0, got {x}"))
    }
}

fn parse_named(text: &str, default_name: &str) -> Result<Fleet, FleetError> {
    let root: Table = text.parse().map_err(|e: toml::de::Error| FleetError {
        key: String::new(),
        message: format!("TOML syntax: {}", e.message()),
    })?;
    let mut warnings = Vec::new();
    let mut top = Reader::new(&root, "");
    let name = top.string("name")?.unwrap_or(default_name).to_string();
    let mut cfg = FleetConfig::<f64>::empty();

    // [[robot]]
    let robots = match top.get("robot") {
        Some(Value::Array(a)) => a,
        Some(v) => {
            return err(
                "robot",
                format!("expected [[robot]] tables, got {}", v.type_str()),
            )
        }
        None => return err("robot", "missing: at least one [[robot]] is required"),
    };
    if robots.len() > MAX_ROBOTS {
        return err(
            "robot",
            format!(
                "{} robots exceed the capacity of {MAX_ROBOTS}",
                robots.len()
            ),
        );
    }
    let mut robot_names = Vec::new();
    for (i, rv) in robots.iter().enumerate() {
        let path = format!("robot[{}]", i + 1);
        let Value::Table(rt) = rv else {
            return err(&path, "expected a table");
        };
        let mut r = Reader::new(rt, path.clone());
        robot_names.push(
            r.string("name")?
                .map_or_else(|| format!("r{}", i + 1), str::to_string),
        );
        let platform = match r.string("platform")? {
            Some("unicycle") => Platform::Unicycle,
            Some("car-like") => Platform::CarLike,
            Some("omnidirectional") => Platform::Omnidirectional,
            Some(other) => {
                return err(
                    &r.key("platform"),
                    format!(
                    "unknown platform \"{other}\" (expected unicycle, car-like or omnidirectional)"
                ),
                )
            }
            None => return err(&r.key("platform"), "missing"),
        };
        let height = non_negative(&r.key("height"), r.number("height", Some(0.0))?)?;
        let pose0 = r.list::<3>("pose", Some([0.0; 3]))?;
        let mut robot = RobotConfig::new(platform, height, pose0, ArmConfig::default());
        if platform == Platform::CarLike {
            robot.wheelbase = positive(&r.key("wheelbase"), r.number("wheelbase", None)?)?;
            let ms = r.number("max_steer", None)?;
            if !(ms > 0.0 && ms < std::f64::consts::FRAC_PI_2) {
                return err(
                    &r.key("max_steer"),
                    format!("must be in (0, pi/2) rad, got {ms}"),
                );
            }
            robot.max_steer = ms;
        } else {
            for k in ["wheelbase", "max_steer"] {
                if rt.contains_key(k) {
                    warnings.push(format!(
                        "{}: only used by car-like robots (ignored)",
                        r.key(k)
                    ));
                }
            }
            r.used.extend(["wheelbase", "max_steer"]);
        }
        let arms = match r.get("arm") {
            Some(Value::Array(a)) => a,
            Some(v) => {
                return err(
                    &r.key("arm"),
                    format!("expected [[robot.arm]] tables, got {}", v.type_str()),
                )
            }
            None => {
                return err(
                    &r.key("arm"),
                    "missing: every robot needs 1 or 2 [[robot.arm]]",
                )
            }
        };
        if arms.is_empty() || arms.len() > MAX_ARMS {
            return err(
                &r.key("arm"),
                format!("{} arms: a robot carries 1 or 2", arms.len()),
            );
        }
        robot.n_arms = arms.len();
        for (j, av) in arms.iter().enumerate() {
            let apath = format!("{path}.arm[{}]", j + 1);
            let Value::Table(at) = av else {
                return err(&apath, "expected a table");
            };
            let mut a = Reader::new(at, apath);
            let mount = a.list::<2>("mount", Some([0.0; 2]))?;
            let links = a.list::<4>("links", None)?;
            for (k, l) in links.iter().enumerate() {
                non_negative(&format!("{}[{}]", a.key("links"), k + 1), *l)?;
            }
            if links[1] + links[2] + links[3] <= 0.0 {
                return err(&a.key("links"), "l2 + l3 + l4 must be > 0");
            }
            let q0 = a.list::<4>("q", Some([0.0; 4]))?;
            let q_nominal = a.list::<4>("q_nominal", Some(q0))?;
            let reach_default = arm_reach(&links, &q_nominal);
            let reach = non_negative(&a.key("reach"), a.number("reach", Some(reach_default))?)?;
            robot.arms[j] = ArmConfig {
                mount,
                links,
                q0,
                q_nominal,
                reach,
            };
            a.unknown(&mut warnings);
        }
        r.unknown(&mut warnings);
        cfg.push_robot(robot).map_err(|_| FleetError {
            key: path.clone(),
            message: format!("more than {MAX_ROBOTS} robots"),
        })?;
    }
    let m = cfg.n_ee();
    if m > MAX_EE {
        return err(
            "robot",
            format!("{m} end-effectors exceed the capacity of {MAX_EE}"),
        );
    }
    if m < 2 {
        return err("robot", "the fleet needs at least 2 end-effectors (arms)");
    }

    // [trajectory]
    let empty = Table::new();
    let tt = top.sub("trajectory")?.unwrap_or(&empty);
    let mut t = Reader::new(tt, "trajectory");
    let kind = t.string("kind")?.unwrap_or("hold");
    let center = t.list::<3>("center", Some([0.0; 3]))?;
    let mut laps = None;
    cfg.trajectory = match kind {
        "hold" => Trajectory::Hold { center },
        "line" => Trajectory::Line {
            center,
            velocity: t.list::<3>("velocity", Some([0.0; 3]))?,
        },
        "circle" | "figure-eight" => {
            let radius = non_negative(&t.key("radius"), t.number("radius", Some(1.0))?)?;
            let period = positive(&t.key("period"), t.number("period", Some(60.0))?)?;
            laps = Some(period);
            if kind == "circle" {
                Trajectory::Circle {
                    center,
                    radius,
                    period,
                }
            } else {
                Trajectory::FigureEight {
                    center,
                    radius,
                    period,
                }
            }
        }
        "external" => Trajectory::External,
        other => {
            return err(
                "trajectory.kind",
                format!(
                "unknown kind \"{other}\" (expected hold, line, circle, figure-eight or external)"
            ),
            )
        }
    };
    t.used.extend(["radius", "period", "velocity"]);
    t.unknown(&mut warnings);

    // [formation]
    let ft = top.sub("formation")?.unwrap_or(&empty);
    let mut f = Reader::new(ft, "formation");
    cfg.formation.weighting = f.choice(
        "weighting",
        &[
            ("midpoint", Weighting::Midpoint),
            ("centroid", Weighting::Centroid),
        ],
        Weighting::Midpoint,
    )?;
    cfg.formation.theta = f.choice(
        "theta",
        &[("fixed", ThetaMode::Fixed), ("tangent", ThetaMode::Tangent)],
        ThetaMode::Tangent,
    )?;
    let shapes = match f.get("shape") {
        Some(Value::Array(a)) => a,
        Some(v) => {
            return err(
                "formation.shape",
                format!("expected a list of [d, theta, phi], got {}", v.type_str()),
            )
        }
        None => {
            return err(
                "formation.shape",
                format!("missing: {} shape triples required", m - 1),
            )
        }
    };
    if shapes.len() != m - 1 {
        return err(
            "formation.shape",
            format!(
                "{} triples given, the fleet's M = {m} end-effectors need M - 1 = {}",
                shapes.len(),
                m - 1
            ),
        );
    }
    for (k, sv) in shapes.iter().enumerate().take(MAX_SHAPES) {
        let key = format!("shape[{}]", k + 1);
        let s = f.list_value(&key, sv, Some(3))?;
        let full = f.key(&key);
        positive(&format!("{full} (d)"), s[0])?;
        if s[2].abs() >= std::f64::consts::FRAC_PI_2 {
            return err(&full, format!("|phi| must be < pi/2, got {}", s[2]));
        }
        cfg.formation.shape[k] = [s[0], s[1], s[2]];
    }
    f.unknown(&mut warnings);

    // [gains]
    let gt = top.sub("gains")?.unwrap_or(&empty);
    let mut g = Reader::new(gt, "gains");
    let mut gains_are_lists = [false; 2];
    let mut ee_gains_are_lists = [false; 2];
    for (idx, (k, def)) in [("k1", 0.5), ("k2", 1.0)].into_iter().enumerate() {
        let dst = if idx == 0 {
            &mut cfg.gains.k1
        } else {
            &mut cfg.gains.k2
        };
        match g.get(k) {
            None => dst.fill(def),
            Some(v @ Value::Array(_)) => {
                let l = g.list_value(k, v, Some(3 * m))?;
                for (i, x) in l.iter().enumerate() {
                    dst[i] = non_negative(&format!("gains.{k}[{}]", i + 1), *x)?;
                }
                gains_are_lists[idx] = true;
            }
            Some(v) => dst.fill(non_negative(&g.key(k), g.number_value(k, v)?)?),
        }
    }
    for (idx, (k, def)) in [("k3", 0.5), ("k4", 1.0)].into_iter().enumerate() {
        let dst = if idx == 0 {
            &mut cfg.gains.k3
        } else {
            &mut cfg.gains.k4
        };
        match g.get(k) {
            None => dst.fill(def),
            Some(v @ Value::Array(_)) => {
                let l = g.list_value(k, v, Some(3))?;
                for (i, x) in l.iter().enumerate() {
                    dst[i] = non_negative(&format!("gains.{k}[{}]", i + 1), *x)?;
                }
                ee_gains_are_lists[idx] = true;
            }
            Some(v) => dst.fill(non_negative(&g.key(k), g.number_value(k, v)?)?),
        }
    }
    g.unknown(&mut warnings);

    // [control]
    let ct = top.sub("control")?.unwrap_or(&empty);
    let mut c = Reader::new(ct, "control");
    cfg.mode = c.choice(
        "mode",
        &[
            ("robust", ControlMode::Robust),
            ("paper", ControlMode::Paper),
        ],
        ControlMode::Robust,
    )?;
    let d = RobustParams::<f64>::default();
    let p = &mut cfg.robust;
    p.platform_weight = positive(
        "control.platform_weight",
        c.number("platform_weight", Some(d.platform_weight))?,
    )?;
    p.joint_weight = positive(
        "control.joint_weight",
        c.number("joint_weight", Some(d.joint_weight))?,
    )?;
    p.damping_threshold = positive(
        "control.damping_threshold",
        c.number("damping_threshold", Some(d.damping_threshold))?,
    )?;
    p.damping_max = non_negative(
        "control.damping_max",
        c.number("damping_max", Some(d.damping_max))?,
    )?;
    p.posture_gain = non_negative(
        "control.posture_gain",
        c.number("posture_gain", Some(d.posture_gain))?,
    )?;
    p.base_heading_gain = non_negative(
        "control.base_heading_gain",
        c.number("base_heading_gain", Some(d.base_heading_gain))?,
    )?;
    p.base_reach_gain = non_negative(
        "control.base_reach_gain",
        c.number("base_reach_gain", Some(d.base_reach_gain))?,
    )?;
    p.max_speed = positive(
        "control.max_speed",
        c.number("max_speed", Some(d.max_speed))?,
    )?;
    p.max_yaw_rate = positive(
        "control.max_yaw_rate",
        c.number("max_yaw_rate", Some(d.max_yaw_rate))?,
    )?;
    p.max_joint_rate = positive(
        "control.max_joint_rate",
        c.number("max_joint_rate", Some(d.max_joint_rate))?,
    )?;
    c.unknown(&mut warnings);

    // [simulation]
    let st = top.sub("simulation")?.unwrap_or(&empty);
    let mut s = Reader::new(st, "simulation");
    let step = positive("simulation.step", s.number("step", Some(0.01))?)?;
    let default_duration = laps.map_or(60.0, |period| (3.0 * period).max(60.0));
    let duration = positive(
        "simulation.duration",
        s.number("duration", Some(default_duration))?,
    )?;
    s.unknown(&mut warnings);
    top.unknown(&mut warnings);

    cfg.validate().map_err(|e| FleetError {
        key: String::new(),
        message: e.to_string(),
    })?;
    curvature_warnings(&cfg, &robot_names, &mut warnings);
    Ok(Fleet {
        name,
        robot_names,
        config: cfg,
        gains_are_lists,
        ee_gains_are_lists,
        warnings,
        step,
        duration,
    })
}

/// SPEC §6: warn when a car-like robot's end-effector path is tighter than the
/// platform can turn (tan δmax / L) beyond what its arm can absorb.
fn curvature_warnings(cfg: &FleetConfig<f64>, names: &[String], warnings: &mut Vec<String>) {
    let (radius, eight) = match cfg.trajectory {
        Trajectory::Circle { radius, .. } => (radius, false),
        Trajectory::FigureEight { radius, .. } => (radius, true),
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
            let mut zeta = [0.0; comanip_core::MAX_ZETA];
            for k in 1..m {
                zeta[3 * k..3 * k + 3].copy_from_slice(&cfg.formation.shape[k - 1]);
            }
            comanip_core::formation::Formation {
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

/// One sample of a closed-loop run, at time `t` before the commands are applied.
#[derive(Clone, Debug)]
pub struct Sample {
    /// Time, s.
    pub t: f64,
    /// Measured states (one per robot).
    pub states: Vec<RobotState<f64>>,
    /// The controller's output at `t` (commands, ee, ζ, ζ_d, errors, V, status).
    pub output: Output<f64>,
}

/// A closed-loop failure: when, and the core's error.
#[derive(Clone, Debug, PartialEq)]
pub struct SimError {
    /// Time of the failing step, s.
    pub t: f64,
    /// The core's error.
    pub error: comanip_core::Error,
}

impl fmt::Display for SimError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "t = {:.3} s: {}", self.t, self.error)
    }
}

/// Runs the native closed loop (SPEC §4 sampling): at `t_k = k·step` the controller
/// reads the plant state, its commands are held while the plant integrates RK4 over
/// the step. Returns samples at every `t_k` for `k = 0..=duration/step`.
pub fn simulate(fleet: &Fleet, step: f64, duration: f64) -> Result<Vec<Sample>, SimError> {
    simulate_config::<f64>(&fleet.config, step, duration).map(|v| {
        v.into_iter()
            .map(|(t, states, output)| Sample { t, states, output })
            .collect()
    })
}

/// The native closed loop in any scalar type; returns `(t, states, output)` per step.
#[allow(clippy::type_complexity)]
pub fn simulate_config<T: comanip_core::Real>(
    cfg: &FleetConfig<f64>,
    step: f64,
    duration: f64,
) -> Result<Vec<(f64, Vec<RobotState<T>>, Output<T>)>, SimError> {
    let cfg_t: FleetConfig<T> = cfg.cast();
    let fail = |t: f64, error| SimError { t, error };
    let ctl = Controller::new(cfg_t).map_err(|_| fail(0.0, comanip_core::Error::NonFinite))?;
    let mut plant = Plant::new(cfg_t, 1).map_err(|_| fail(0.0, comanip_core::Error::NonFinite))?;
    let n = (duration / step).round() as usize;
    let dt = T::of(step);
    let mut out = Output::zero();
    let mut samples = Vec::with_capacity(n + 1);
    for k in 0..=n {
        let tf = k as f64 * step;
        let t = T::of(tf);
        ctl.step(t, plant.states(), None, &mut out)
            .map_err(|e| fail(tf, e))?;
        samples.push((tf, plant.states().to_vec(), out));
        if k < n {
            let cmds: Vec<RobotCommand<T>> = out.commands.to_vec();
            plant.step(&cmds, dt).map_err(|e| fail(tf, e))?;
        }
    }
    Ok(samples)
}

/// Column names of a closed-loop CSV, in the FMU variable names of SPEC §7
/// (`time`, states, commands, end-effectors, ζ, ζ_d, ζ̃, V, status).
pub fn csv_header(cfg: &FleetConfig<f64>) -> Vec<String> {
    let mut h = vec!["time".to_string()];
    for (i, r) in cfg.robots().iter().enumerate() {
        let i = i + 1;
        for v in ["x", "y", "psi"] {
            h.push(format!("robot[{i}].{v}"));
        }
        for j in 1..=r.n_arms {
            for k in 1..=4 {
                h.push(format!("robot[{i}].arm[{j}].q[{k}]"));
            }
        }
    }
    for (i, r) in cfg.robots().iter().enumerate() {
        let i = i + 1;
        h.push(format!("robot[{i}].u"));
        h.push(format!("robot[{i}].omega"));
        match r.platform {
            Platform::Omnidirectional => h.push(format!("robot[{i}].u_lat")),
            Platform::CarLike => h.push(format!("robot[{i}].delta")),
            Platform::Unicycle => {}
        }
        for j in 1..=r.n_arms {
            for k in 1..=4 {
                h.push(format!("robot[{i}].arm[{j}].dq[{k}]"));
            }
        }
    }
    for e in 1..=cfg.n_ee() {
        for v in ["x", "y", "z"] {
            h.push(format!("ee[{e}].{v}"));
        }
    }
    for name in ["zeta", "zeta_d", "error"] {
        for m in 1..=cfg.n_zeta() {
            h.push(format!("formation.{name}[{m}]"));
        }
    }
    h.push("formation.V".into());
    h.push("status".into());
    h
}

/// One CSV row matching [`csv_header`].
pub fn csv_row(cfg: &FleetConfig<f64>, s: &Sample) -> Vec<f64> {
    let mut row = vec![s.t];
    for (r, st) in cfg.robots().iter().zip(&s.states) {
        row.extend(st.pose);
        for q in st.q.iter().take(r.n_arms) {
            row.extend(q);
        }
    }
    for (r, c) in cfg.robots().iter().zip(&s.output.commands) {
        row.push(c.u);
        row.push(c.omega);
        match r.platform {
            Platform::Omnidirectional => row.push(c.u_lat),
            Platform::CarLike => row.push(c.delta),
            Platform::Unicycle => {}
        }
        for dq in c.dq.iter().take(r.n_arms) {
            row.extend(dq);
        }
    }
    for h in s.output.ee.iter().take(cfg.n_ee()) {
        row.extend(h);
    }
    let n = cfg.n_zeta();
    for v in [&s.output.zeta, &s.output.zeta_d, &s.output.error] {
        row.extend(&v[..n]);
    }
    row.push(s.output.lyapunov);
    row.push(f64::from(s.output.status.0));
    row
}

/// Writes a closed-loop run as CSV (header + one row per sample, full precision).
pub fn write_csv(
    cfg: &FleetConfig<f64>,
    samples: &[Sample],
    mut w: impl std::io::Write,
) -> std::io::Result<()> {
    writeln!(w, "{}", csv_header(cfg).join(","))?;
    for s in samples {
        let row: Vec<String> = csv_row(cfg, s).iter().map(|x| format!("{x:e}")).collect();
        writeln!(w, "{}", row.join(","))?;
    }
    Ok(())
}
