//! The schema's vocabulary: what one row of the parameter table says about a
//! parameter (section, key, shape, unit, default, range, tunability, when it is used,
//! FMU exposure, description), and the `schema!` macro that turns the rows into the
//! configuration structs (DESIGN §6).
//!
//! The rows themselves are in [`crate::config`] — the single source of truth that
//! the fleet-file loader, [`FleetConfig::validate`](crate::FleetConfig::validate), the
//! FMU variable tables, the CSV columns, the C API's structs and the JSON export all
//! derive from. The signals (states, commands, outputs) are in [`crate::signals`].

use crate::fields::{Choices, FieldMut};
use crate::kinds::{Platform, TrajectoryKind};
use crate::scalar::Real;

/// Where a parameter lives: its fleet-file section and configuration struct.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Section {
    /// `[trajectory]` → [`crate::Trajectory`].
    Trajectory,
    /// `[formation]` → [`crate::FormationConfig`].
    Formation,
    /// `[gains]` → [`crate::Gains`].
    Gains,
    /// `[control]` → [`crate::ControlConfig`].
    Control,
    /// `[simulation]` → [`crate::SimulationConfig`].
    Simulation,
    /// `[[robot]]` → [`crate::RobotConfig`], one per robot.
    Robot,
    /// `[[robot.arm]]` → [`crate::ArmConfig`], one per arm.
    Arm,
}

impl Section {
    /// Every section, in fleet-file order.
    pub const ALL: [Section; 7] = [
        Section::Trajectory,
        Section::Formation,
        Section::Gains,
        Section::Control,
        Section::Simulation,
        Section::Robot,
        Section::Arm,
    ];
    /// The fleet-file table name: `trajectory`, …, `robot`, `robot.arm`.
    pub const fn name(self) -> &'static str {
        match self {
            Section::Trajectory => "trajectory",
            Section::Formation => "formation",
            Section::Gains => "gains",
            Section::Control => "control",
            Section::Simulation => "simulation",
            Section::Robot => "robot",
            Section::Arm => "robot.arm",
        }
    }
}

/// How many numbers a parameter holds, and how a fleet file may write them.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Shape {
    /// One number.
    Scalar,
    /// Exactly `n` numbers.
    Array(usize),
    /// One number per ζ component (3M), or one number for all of them.
    PerZeta,
    /// One number per axis x, y, z, or one number for all three.
    PerAxis,
    /// M − 1 triples `(d, θ, φ)`.
    Shapes,
    /// One of the named values (stored as an enum).
    Choice(&'static Choices),
}

/// How many components a parameter has: its [`Shape`] without a choice's names.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Extent {
    /// One component (a number or a choice).
    One,
    /// Exactly `n`.
    Array(usize),
    /// 3M (one per ζ component).
    PerZeta,
    /// 3 (x, y, z).
    PerAxis,
    /// 3 (M − 1) (the formation's shape triples).
    Shapes,
}

impl Extent {
    /// Number of active components in a fleet with `m` end-effectors.
    pub const fn len(self, m: usize) -> usize {
        match self {
            Extent::One => 1,
            Extent::Array(n) => n,
            Extent::PerZeta => 3 * m,
            Extent::PerAxis => 3,
            Extent::Shapes => 3 * m.saturating_sub(1),
        }
    }
}

impl Shape {
    /// How many components the shape has.
    pub const fn extent(self) -> Extent {
        match self {
            Shape::Scalar | Shape::Choice(_) => Extent::One,
            Shape::Array(n) => Extent::Array(n),
            Shape::PerZeta => Extent::PerZeta,
            Shape::PerAxis => Extent::PerAxis,
            Shape::Shapes => Extent::Shapes,
        }
    }
    /// Number of active components in a fleet with `m` end-effectors.
    pub const fn len(self, m: usize) -> usize {
        self.extent().len(m)
    }
    /// True for the shapes a fleet file may also give as one number for every component.
    pub const fn broadcasts(self) -> bool {
        matches!(self, Shape::PerZeta | Shape::PerAxis)
    }
}

/// The SI unit of a parameter's or signal's components.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Unit {
    /// The same unit for every component (`"1"`: dimensionless).
    One(&'static str),
    /// ζ-ordered components: `length` for P and d_k, `angle` for θ_k and φ_k.
    Zeta {
        /// Unit of the length components.
        length: &'static str,
        /// Unit of the angle components.
        angle: &'static str,
    },
    /// Component `c` has unit `units[c % units.len()]`.
    Cycle(&'static [&'static str]),
}

/// True when ζ component `c` (0-based) is a length (P or d_k), false for θ_k, φ_k.
pub const fn zeta_is_length(c: usize) -> bool {
    c < 3 || (c - 3) % 3 == 0
}

impl Unit {
    /// Unit of component `c` (0-based).
    pub fn of(self, c: usize) -> &'static str {
        match self {
            Unit::One(u) => u,
            Unit::Zeta { length, angle } => {
                if zeta_is_length(c) {
                    length
                } else {
                    angle
                }
            }
            Unit::Cycle(us) => us.get(c % us.len().max(1)).copied().unwrap_or("1"),
        }
    }
}

/// Where a default comes from when the fleet file omits a key.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum DefaultRule {
    /// No default: the key is required.
    Required,
    /// This number for every component.
    Num(f64),
    /// The choice with this index in the shape's names.
    Choice(usize),
    /// The value of the parameter with this key in the same section (same robot or arm).
    Same(&'static str),
    /// The arm's horizontal reach at its `q_nominal` (DESIGN §4.5).
    Reach,
    /// `laps` laps of a circle or figure-eight, at least `min` s; `min` s otherwise.
    Laps {
        /// Laps.
        laps: f64,
        /// Floor, s.
        min: f64,
    },
}

/// One bound of a [`Range`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Bound {
    /// No bound.
    None,
    /// The value may equal the bound.
    Closed(f64),
    /// The value must differ from the bound.
    Open(f64),
}

/// The values a component may take.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Range {
    /// Lower bound.
    pub min: Bound,
    /// Upper bound.
    pub max: Bound,
    /// Whether ±∞ is allowed (NaN never is).
    pub infinite: bool,
    /// How an error message states the range (e.g. `must be > 0`).
    pub text: &'static str,
}

impl Range {
    /// Any finite number.
    pub const FINITE: Range = Range {
        min: Bound::None,
        max: Bound::None,
        infinite: false,
        text: "must be finite",
    };
    /// `≥ 0`, finite.
    pub const NON_NEGATIVE: Range = Range {
        min: Bound::Closed(0.0),
        max: Bound::None,
        infinite: false,
        text: "must be >= 0",
    };
    /// `> 0`, finite.
    pub const POSITIVE: Range = Range {
        min: Bound::Open(0.0),
        max: Bound::None,
        infinite: false,
        text: "must be > 0",
    };
    /// `> 0`; `+∞` allowed (a limit that is off, a watchdog that is disabled).
    pub const POSITIVE_OR_INF: Range = Range {
        min: Bound::Open(0.0),
        max: Bound::None,
        infinite: true,
        text: "must be > 0 (inf: off)",
    };
    /// Any number or ±∞ (a joint bound that is off), never NaN.
    pub const BOUND: Range = Range {
        min: Bound::None,
        max: Bound::None,
        infinite: true,
        text: "must be a number (-inf/inf: no bound)",
    };
    /// A car's wheelbase, at least 1 mm (below it `ω = u tan δ / L` is lost to
    /// rounding and the yaw-rate limit could not be kept).
    pub const WHEELBASE: Range = Range {
        min: Bound::Closed(1e-3),
        max: Bound::None,
        infinite: false,
        text: "must be >= 0.001 m",
    };
    /// A steering limit in (0, π/2).
    pub const STEER: Range = Range {
        min: Bound::Open(0.0),
        max: Bound::Open(core::f64::consts::FRAC_PI_2),
        infinite: false,
        text: "must be in (0, pi/2) rad",
    };
    /// An elevation in (−π/2, π/2).
    pub const ELEVATION: Range = Range {
        min: Bound::Open(-core::f64::consts::FRAC_PI_2),
        max: Bound::Open(core::f64::consts::FRAC_PI_2),
        infinite: false,
        text: "|phi| must be < pi/2",
    };

    /// True when `x` lies in the range.
    pub fn contains(&self, x: f64) -> bool {
        if x.is_nan() || (!self.infinite && x.is_infinite()) {
            return false;
        }
        let lo = match self.min {
            Bound::None => true,
            Bound::Closed(b) => x >= b,
            Bound::Open(b) => x > b,
        };
        let hi = match self.max {
            Bound::None => true,
            Bound::Closed(b) => x <= b,
            Bound::Open(b) => x < b,
        };
        lo && hi
    }
}

/// When a parameter is used (and therefore read, checked and exposed).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum When {
    /// Always.
    Always,
    /// Only for robots of this platform.
    Platform(Platform),
    /// Only for these trajectory kinds.
    Trajectory(&'static [TrajectoryKind]),
}

impl When {
    /// True for a robot of kind `platform` (`None` outside robot scope) on a
    /// trajectory of kind `trajectory`.
    pub fn holds(self, platform: Option<Platform>, trajectory: TrajectoryKind) -> bool {
        match self {
            When::Always => true,
            When::Platform(p) => platform == Some(p),
            When::Trajectory(kinds) => kinds.contains(&trajectory),
        }
    }
}

/// Which FMUs expose a parameter as an FMI parameter.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Fmu {
    /// Neither (fixed when the FMUs are built, or not an FMU concept).
    None,
    /// The controller (tunable rows are `tunable` there).
    Controller,
    /// The plant, as a `fixed` parameter (set before initialisation).
    Plant,
}

/// One configuration parameter: one row of the schema.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Param {
    /// Section (fleet-file table and configuration struct).
    pub section: Section,
    /// Key within the section (`max_speed`).
    pub key: &'static str,
    /// Name of the field in the section's struct (and in the C API's struct).
    pub field: &'static str,
    /// What it is, with its unit and frame.
    pub desc: &'static str,
    /// Shape.
    pub shape: Shape,
    /// SI unit of the components.
    pub unit: Unit,
    /// Default when the fleet file omits it.
    pub default: DefaultRule,
    /// Valid values per component (component `c` uses `range[c % len]`).
    pub range: &'static [Range],
    /// Tunable while the controller runs (else fixed when built).
    pub tunable: bool,
    /// When the parameter is used.
    pub when: When,
    /// FMU exposure.
    pub fmu: Fmu,
    /// FMU name of the last path segment when it differs from `key` (`q0`), or
    /// comma-separated names of the components (`x0,y0,psi0`).
    pub fmu_key: Option<&'static str>,
}

/// What checking and addressing a value need of its row: the part of a [`Param`]
/// that validation, field access and the tunable copy read. It is a table of its
/// own ([`crate::config::ParamId::rule`]) so that a firmware which validates its configuration does
/// not link the rows' keys and descriptions (DESIGN §6).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rule {
    /// Section (configuration struct).
    pub section: Section,
    /// Number of components.
    pub extent: Extent,
    /// Valid values per component (component `c` uses `range[c % len]`).
    pub range: &'static [Range],
    /// Tunable while the controller runs.
    pub tunable: bool,
    /// When the parameter is used.
    pub when: When,
}

impl Rule {
    /// The rule of [`Param::BASE`] (what the rows omit).
    pub const BASE: Rule = Param::BASE.rule();

    /// The range of component `c`.
    pub fn range_of(&self, c: usize) -> &'static Range {
        self.range
            .get(c % self.range.len().max(1))
            .unwrap_or(&Range::FINITE)
    }
}

/// The rules of `rows`, in order (`N` = `rows.len()`; entries past the rows are
/// [`Rule::BASE`]). Evaluated when the crate is compiled ([`ParamId::rule`]'s table).
///
/// [`ParamId::rule`]: crate::ParamId::rule
// Both indices are below the loop's bounds (`i < N`, `i < rows.len()`), and a const
// context has no `get_mut`.
#[allow(clippy::indexing_slicing)]
pub(crate) const fn rules<const N: usize>(rows: &[Param]) -> [Rule; N] {
    let mut out = [Rule::BASE; N];
    let mut i = 0;
    while i < N && i < rows.len() {
        out[i] = rows[i].rule();
        i += 1;
    }
    out
}

impl Param {
    /// What the schema rows omit.
    pub const BASE: Param = Param {
        section: Section::Trajectory,
        key: "",
        field: "",
        desc: "",
        shape: Shape::Scalar,
        unit: Unit::One("1"),
        default: DefaultRule::Required,
        range: &[Range::FINITE],
        tunable: false,
        when: When::Always,
        fmu: Fmu::None,
        fmu_key: None,
    };

    /// This row's [`Rule`].
    pub const fn rule(&self) -> Rule {
        Rule {
            section: self.section,
            extent: self.shape.extent(),
            range: self.range,
            tunable: self.tunable,
            when: self.when,
        }
    }

    /// Names of a choice's values (empty for numbers).
    pub fn choices(&self) -> &'static [&'static str] {
        match self.shape {
            Shape::Choice(c) => c.names,
            _ => &[],
        }
    }
}

/// Declares the configuration structs from the schema rows (see [`crate::config`]):
/// per section a struct whose fields are the rows (doc = description + fleet key),
/// plus hand-declared `extra` fields; the `ParamId` enum and the `PARAMS` table;
/// `Default` from the rows' defaults; `field`/`field_mut` access by id.
macro_rules! schema {
    (
        $(
            $(#[doc = $sdoc:literal])*
            section $S:ident ($sec:ident) {
                $( $field:ident : $fty:ty => $Id:ident { key: $key:literal, desc: $desc:literal $(, $prop:ident : $val:expr)* $(,)? } ),* $(,)?
            }
            extra { $( $(#[doc = $edoc:literal])* $efield:ident : $efty:ty = $edefault:expr ),* $(,)? }
        )*
    ) => {
        /// Every configuration parameter (one row of [`PARAMS`] each, same order).
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
        pub enum ParamId { $($( #[doc = $desc] $Id, )*)* }

        impl ParamId {
            /// Every id, in row order.
            pub const ALL: &'static [ParamId] = &[$($( ParamId::$Id, )*)*];
            /// The row of this parameter.
            pub fn row(self) -> &'static $crate::schema::Param {
                match PARAMS.get(self as usize) {
                    Some(p) => p,
                    None => &$crate::schema::Param::BASE,
                }
            }
            /// The rule of this parameter (its row's section, shape, ranges,
            /// tunability and use, without its texts).
            pub fn rule(self) -> &'static $crate::schema::Rule {
                match RULES.get(self as usize) {
                    Some(r) => r,
                    None => &$crate::schema::Rule::BASE,
                }
            }
        }

        /// The rows' rules, indexed by [`ParamId`]: what validation reads.
        pub static RULES: [$crate::schema::Rule; PARAMS.len()] = $crate::schema::rules(PARAMS);

        /// The parameter rows, indexed by [`ParamId`].
        pub const PARAMS: &[$crate::schema::Param] = &[
            $($( $crate::schema::Param {
                section: $crate::schema::Section::$sec,
                key: $key,
                field: stringify!($field),
                desc: $desc,
                $($prop: $val,)*
                ..$crate::schema::Param::BASE
            }, )*)*
        ];

        $(
            $(#[doc = $sdoc])*
            #[derive(Clone, Copy, Debug, PartialEq)]
            pub struct $S<T> {
                $( #[doc = $desc] #[doc = ""] #[doc = concat!("Fleet-file key `", $key, "`.")] pub $field: $fty, )*
                $( $(#[doc = $edoc])* pub $efield: $efty, )*
            }

            impl<T: Real> $S<T> {
                /// The slot of parameter `id` if it belongs to this section.
                pub fn field(&self, id: ParamId) -> Option<$crate::fields::FieldRef<'_, T>> {
                    match id {
                        $( ParamId::$Id => Some($crate::fields::Field::<T>::get(&self.$field)), )*
                        #[allow(unreachable_patterns)]
                        _ => None,
                    }
                }
                /// Mutable slot of parameter `id` if it belongs to this section.
                pub fn field_mut(&mut self, id: ParamId) -> Option<$crate::fields::FieldMut<'_, T>> {
                    match id {
                        $( ParamId::$Id => Some($crate::fields::Field::<T>::get_mut(&mut self.$field)), )*
                        #[allow(unreachable_patterns)]
                        _ => None,
                    }
                }
            }

            impl<T: Real> ::core::default::Default for $S<T> {
                /// Every row's numeric or choice default, then the `Same` defaults
                /// (copies of earlier rows of the section); the other derived
                /// defaults (reach, laps) are left at 0 or their floor.
                fn default() -> Self {
                    let mut s = $S {
                        $( $field: $crate::fields::Field::<T>::zero(), )*
                        $( $efield: $edefault, )*
                    };
                    for &id in ParamId::ALL {
                        if let Some(slot) = s.field_mut(id) {
                            $crate::schema::apply_default(id.row(), slot);
                        }
                    }
                    for &id in ParamId::ALL {
                        let $crate::schema::DefaultRule::Same(key) = id.row().default else {
                            continue;
                        };
                        let section = id.row().section;
                        let source = ParamId::ALL
                            .iter()
                            .find(|p| p.row().section == section && p.row().key == key);
                        let mut buf = [T::ZERO; $crate::config::MAX_ZETA];
                        let n = match source.and_then(|&p| s.field(p)) {
                            Some($crate::fields::FieldRef::Reals(v)) => {
                                buf.iter_mut().zip(v).map(|(b, x)| *b = *x).count()
                            }
                            _ => 0,
                        };
                        if let Some($crate::fields::FieldMut::Reals(d)) = s.field_mut(id) {
                            d.iter_mut().zip(buf.iter().take(n)).for_each(|(d, x)| *d = *x);
                        }
                    }
                    s
                }
            }
        )*
    };
}
pub(crate) use schema;

/// Writes a row's constant default (a number or a choice; for [`DefaultRule::Laps`]
/// its floor, the value for paths that are not periodic) into its slot.
pub fn apply_default<T: Real>(p: &Param, slot: FieldMut<'_, T>) {
    match (p.default, slot) {
        (DefaultRule::Num(x) | DefaultRule::Laps { min: x, .. }, FieldMut::Reals(v)) => {
            v.fill(T::of(x))
        }
        (DefaultRule::Choice(i), FieldMut::Choice(c)) => {
            c.set_index(i);
        }
        _ => {}
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Component counts for M end-effectors, written out: 3M per ζ, 3 (M − 1) shape
    /// numbers, 3 per axis, n for an array, 1 for a number or a choice.
    #[test]
    fn extents_count_the_components() {
        for (m, zeta, shapes) in [(2, 6, 3), (4, 12, 9), (16, 48, 45)] {
            assert_eq!(Extent::PerZeta.len(m), zeta);
            assert_eq!(Extent::Shapes.len(m), shapes);
            assert_eq!(Extent::PerAxis.len(m), 3);
            assert_eq!(Extent::Array(4).len(m), 4);
            assert_eq!(Extent::One.len(m), 1);
        }
        assert_eq!(Extent::Shapes.len(0), 0);
        assert_eq!(Shape::Shapes.extent(), Extent::Shapes);
        assert_eq!(Shape::Scalar.extent(), Extent::One);
    }
}
