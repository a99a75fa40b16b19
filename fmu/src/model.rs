//! The generic side of the export layer: the variable table that drives both the
//! C functions and the generated `modelDescription.xml`, and the [`Model`] trait
//! the two models implement.

use crate::error::ModelError;
use std::fmt::Write as _;

/// Base type of a variable.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Ty {
    /// `fmi2Real`.
    Real,
    /// `fmi2Integer`.
    Integer,
}

/// FMI 2.0 causality.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Causality {
    /// A parameter (settable before/while initialising, or tunable).
    Parameter,
    /// An input.
    Input,
    /// An output.
    Output,
}

/// FMI 2.0 variability.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Variability {
    /// Fixed after initialisation.
    Fixed,
    /// Changeable at communication points.
    Tunable,
    /// Continuous in time.
    Continuous,
    /// Changes only at communication points (integers).
    Discrete,
}

/// One scalar variable. Its value reference is its position in the table, so
/// its 1-based ModelStructure index is `vr + 1`.
#[derive(Clone, Debug, PartialEq)]
pub struct Var {
    /// Dotted name (DESIGN §7).
    pub name: String,
    /// Base type.
    pub ty: Ty,
    /// Causality.
    pub causality: Causality,
    /// Variability.
    pub variability: Variability,
    /// Start value (inputs and parameters; outputs are `calculated`, no start).
    pub start: Option<f64>,
    /// SI unit, declared in `UnitDefinitions`.
    pub unit: Option<&'static str>,
    /// Type from `TypeDefinitions` ([`TYPES`]), set from the unit by [`Var::real`].
    pub declared_type: Option<&'static str>,
    /// Smallest allowed value (`min`), where the model rejects smaller ones.
    pub min: Option<f64>,
    /// Largest allowed value (`max`), where the model rejects larger ones.
    pub max: Option<f64>,
    /// Human-readable description.
    pub description: String,
    /// Outputs only: value references this output depends on at communication
    /// points (`dependencies` of ModelStructure/Outputs).
    pub deps: Vec<usize>,
    /// Outputs only: value references this output depends on during initialisation
    /// (`dependencies` of ModelStructure/InitialUnknowns).
    pub init_deps: Vec<usize>,
}

impl Var {
    /// A real variable; its declared type follows from the unit ([`type_of_unit`]).
    pub fn real(
        name: String,
        causality: Causality,
        variability: Variability,
        start: Option<f64>,
        unit: Option<&'static str>,
        description: String,
    ) -> Var {
        Var {
            name,
            ty: Ty::Real,
            causality,
            variability,
            start,
            unit,
            declared_type: type_of_unit(unit),
            min: None,
            max: None,
            description,
            deps: Vec::new(),
            init_deps: Vec::new(),
        }
    }
    /// The FMI `initial` attribute implied by causality and variability.
    pub fn initial(&self) -> &'static str {
        match self.causality {
            Causality::Output => "calculated",
            Causality::Parameter => "exact",
            Causality::Input => "",
        }
    }
}

/// Units used by the models (every `Var::unit` must be listed here).
pub const UNITS: &[(&str, &str)] = &[
    ("1", ""),
    ("m", r#"<BaseUnit m="1"/>"#),
    ("rad", r#"<BaseUnit rad="1"/>"#),
    ("s", r#"<BaseUnit s="1"/>"#),
    ("m/s", r#"<BaseUnit m="1" s="-1"/>"#),
    ("rad/s", r#"<BaseUnit s="-1" rad="1"/>"#),
    ("1/m", r#"<BaseUnit m="-1"/>"#),
    ("1/rad", r#"<BaseUnit rad="-1"/>"#),
    ("1/s", r#"<BaseUnit s="-1"/>"#),
    ("m/s2", r#"<BaseUnit m="1" s="-2"/>"#),
    ("rad/s2", r#"<BaseUnit s="-2" rad="1"/>"#),
];

/// `TypeDefinitions` (name, quantity, unit, display unit): the Modelica SI names
/// for lengths and positions, angles (shown in degrees), linear and angular velocities.
pub const TYPES: &[(&str, &str, &str, Option<&str>)] = &[
    ("Length", "Length", "m", None),
    ("Angle", "Angle", "rad", Some("deg")),
    ("Velocity", "Velocity", "m/s", None),
    ("AngularVelocity", "AngularVelocity", "rad/s", None),
];

/// Display units (name, unit they convert, factor: display = factor · value).
pub const DISPLAY_UNITS: &[(&str, &str, f64)] = &[("deg", "rad", 180.0 / std::f64::consts::PI)];

/// The declared type of a variable of `unit` (the [`TYPES`] entry with that unit).
pub fn type_of_unit(unit: Option<&str>) -> Option<&'static str> {
    let u = unit?;
    TYPES.iter().find(|t| t.2 == u).map(|t| t.0)
}

/// `author` of both model descriptions.
pub const AUTHOR: &str = "comanip contributors";
/// `copyright` of both model descriptions.
pub const COPYRIGHT: &str = "Copyright (c) comanip contributors";

/// Log categories of both models (index = bit in the instance's category mask).
pub const LOG_CATEGORIES: &[(&str, &str)] = &[
    (
        "logStatusError",
        "Errors: illegal calls, invalid arguments, model errors",
    ),
    ("logStatusWarning", "Warnings"),
    ("logEvents", "State transitions of the FMI state machine"),
    ("logCalls", "Every FMI function call"),
];

/// A model behind the generic layer. Value references passed to the methods are
/// already checked against the table (range, type, causality/state rules) and
/// real values are finite.
pub trait Model: Send {
    /// The variable table (value reference = index).
    fn table(&self) -> &[Var];
    /// Reads a real value at communication time `t` (outputs may be computed lazily).
    fn get_real(&mut self, vr: usize, t: f64) -> Result<f64, ModelError>;
    /// Writes a real input or parameter; on error the value is not stored.
    fn set_real(&mut self, vr: usize, v: f64) -> Result<(), ModelError>;
    /// Reads several reals (checked value references) at time `t`: every entry of
    /// `out` is written (0 where it failed) and the first error is returned. One
    /// dynamic call per `fmi2GetReal`; models may override it to compute once.
    fn get_reals(&mut self, vrs: &[u32], out: &mut [f64], t: f64) -> Result<(), ModelError> {
        let mut first = Ok(());
        for (&vr, o) in vrs.iter().zip(out.iter_mut()) {
            match self.get_real(vr as usize, t) {
                Ok(v) => *o = v,
                Err(e) => {
                    *o = 0.0;
                    if first.is_ok() {
                        first = Err(e);
                    }
                }
            }
        }
        first
    }
    /// Writes several reals (checked value references, finite values) in order; on
    /// an error, returns the position in `vrs` of the value it refused, which is not
    /// stored, nor are the values after it. One dynamic call per `fmi2SetReal`.
    fn set_reals(&mut self, vrs: &[u32], vals: &[f64]) -> Result<(), (usize, ModelError)> {
        for (i, (&vr, &v)) in vrs.iter().zip(vals).enumerate() {
            self.set_real(vr as usize, v).map_err(|e| (i, e))?;
        }
        Ok(())
    }
    /// `fmi2SetReal`'s fast path, before any check: if every `vrs[i]` is a Real input
    /// the model stores in place (settable in every state `fmi2SetReal` is allowed in)
    /// and every value is finite, stores them all and returns true; otherwise stores
    /// nothing and returns false, and the checked path runs. The default has no such
    /// inputs.
    fn set_reals_in_place(&mut self, _vrs: &[u32], _vals: &[f64]) -> bool {
        false
    }
    /// `fmi2GetReal`'s fast path, before any check: if every `vrs[i]` is a Real the
    /// model keeps in place, reads them all at time `t` (outputs computed at most once)
    /// and returns the first error as [`Model::get_reals`] does; `None` sends the call
    /// to the checked path, which writes every value again. The default keeps none.
    fn get_reals_in_place(
        &mut self,
        _vrs: &[u32],
        _out: &mut [f64],
        _t: f64,
    ) -> Option<Result<(), ModelError>> {
        None
    }
    /// Reads an integer at communication time `t` (outputs may be computed lazily).
    fn get_integer(&mut self, vr: usize, t: f64) -> Result<i32, ModelError>;
    /// Writes an integer parameter.
    fn set_integer(&mut self, vr: usize, v: i32) -> Result<(), ModelError>;
    /// Leaves initialisation mode at time `t` (start time).
    fn exit_initialization(&mut self, t: f64) -> Result<(), ModelError>;
    /// Advances from `t` by `h` (> 0).
    fn do_step(&mut self, t: f64, h: f64) -> Result<(), ModelError>;
    /// Back to the state right after instantiation (start values).
    fn reset(&mut self);
    /// Everything needed to restore the model later, as bytes.
    fn save(&self) -> Vec<u8>;
    /// Restores what [`Model::save`] produced.
    fn restore(&mut self, bytes: &[u8]) -> Result<(), ModelError>;
}

/// Little-endian f64 packing used by the models' `save`/`restore`.
pub fn pack(values: &[f64]) -> Vec<u8> {
    values.iter().flat_map(|v| v.to_le_bytes()).collect()
}

/// Inverse of [`pack`]; `None` unless exactly `n` values are present.
pub fn unpack(bytes: &[u8], n: usize) -> Option<Vec<f64>> {
    if bytes.len() != 8 * n {
        return None;
    }
    Some(
        bytes
            .chunks_exact(8)
            .map(|c| {
                let mut b = [0u8; 8];
                b.copy_from_slice(c);
                f64::from_le_bytes(b)
            })
            .collect(),
    )
}

/// `s` escaped for XML (and HTML) text and attribute values.
pub fn esc(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            '\'' => o.push_str("&apos;"),
            c => o.push(c),
        }
    }
    o
}

/// Shortest round-trip formatting of a real start value.
fn num(v: f64) -> String {
    // xs:double spells the infinities INF and -INF (limits that are off).
    match v {
        f64::INFINITY => "INF".into(),
        f64::NEG_INFINITY => "-INF".into(),
        _ => format!("{v:?}"),
    }
}

/// `declaredType`, `unit`, `min` and `max` of a real variable, as attributes.
fn real_attributes(v: &Var) -> String {
    let mut a = String::new();
    if let Some(t) = v.declared_type {
        let _ = write!(a, r#" declaredType="{}""#, esc(t));
    }
    if let Some(u) = v.unit {
        let _ = write!(a, r#" unit="{}""#, esc(u));
    }
    for (name, bound) in [("min", v.min), ("max", v.max)] {
        if let Some(b) = bound {
            let _ = write!(a, r#" {name}="{}""#, num(b));
        }
    }
    a
}

/// The `Unit`s the table uses (directly or through a declared type), each with
/// the display units defined on it.
fn write_units(x: &mut String, table: &[Var]) {
    let used_types: Vec<_> = TYPES
        .iter()
        .filter(|t| table.iter().any(|v| v.declared_type == Some(t.0)))
        .collect();
    for (u, b) in UNITS {
        let direct = table.iter().any(|v| v.unit == Some(*u));
        if !direct && !used_types.iter().any(|t| t.2 == *u) {
            continue;
        }
        let shown: Vec<_> = DISPLAY_UNITS
            .iter()
            .filter(|d| d.1 == *u && used_types.iter().any(|t| t.2 == *u && t.3 == Some(d.0)))
            .collect();
        if shown.is_empty() {
            let _ = writeln!(x, r#"    <Unit name="{}">{}</Unit>"#, esc(u), b);
            continue;
        }
        let _ = writeln!(x, r#"    <Unit name="{}">{}"#, esc(u), b);
        for (name, _, factor) in shown {
            let _ = writeln!(
                x,
                r#"      <DisplayUnit name="{}" factor="{}"/>"#,
                esc(name),
                num(*factor)
            );
        }
        let _ = writeln!(x, "    </Unit>");
    }
}

/// `TypeDefinitions` with the [`TYPES`] the table uses (none: no element).
fn write_types(x: &mut String, table: &[Var]) {
    let used: Vec<_> = TYPES
        .iter()
        .filter(|t| table.iter().any(|v| v.declared_type == Some(t.0)))
        .collect();
    if used.is_empty() {
        return;
    }
    let _ = writeln!(x, "  <TypeDefinitions>");
    for (name, quantity, unit, display) in used {
        let display = display
            .map(|d| format!(r#" displayUnit="{}""#, esc(d)))
            .unwrap_or_default();
        let _ = writeln!(
            x,
            r#"    <SimpleType name="{}"><Real quantity="{}" unit="{}"{display}/></SimpleType>"#,
            esc(name),
            esc(quantity),
            esc(unit)
        );
    }
    let _ = writeln!(x, "  </TypeDefinitions>");
}

fn deps_attr(d: &[usize]) -> String {
    d.iter()
        .map(|i| (i + 1).to_string())
        .collect::<Vec<_>>()
        .join(" ")
}

/// What identifies a model description besides its table.
#[derive(Clone, Copy, Debug)]
pub struct Header<'a> {
    /// `modelIdentifier` (= `modelName`).
    pub model_identifier: &'a str,
    /// Description of the model.
    pub description: &'a str,
    /// `DefaultExperiment` `stopTime`, s (the fleet's `[simulation] duration`).
    pub stop_time: f64,
    /// `DefaultExperiment` `stepSize`, s (the fleet's `[simulation] step`).
    pub step_size: f64,
    /// `generationDateAndTime` (ISO 8601), when the FMU is packaged; not part of
    /// the GUID, so the binary recomputes the GUID without knowing it.
    pub generated: Option<&'a str>,
}

/// The `modelDescription.xml` of a table, with `guid` written in.
pub fn model_description(h: &Header<'_>, table: &[Var], guid: &str) -> String {
    let mut x = String::new();
    let _ = writeln!(x, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
    let _ = writeln!(
        x,
        r#"<fmiModelDescription fmiVersion="2.0" modelName="{id}" guid="{guid}" description="{d}" author="{AUTHOR}" version="{v}" copyright="{COPYRIGHT}" license="{lic}" generationTool="comanip-fmu {v}"{date} variableNamingConvention="structured" numberOfEventIndicators="0">"#,
        id = esc(h.model_identifier),
        d = esc(h.description),
        v = env!("CARGO_PKG_VERSION"),
        lic = esc(env!("CARGO_PKG_LICENSE")),
        date = h
            .generated
            .map(|g| format!(r#" generationDateAndTime="{}""#, esc(g)))
            .unwrap_or_default(),
    );
    let _ = writeln!(
        x,
        r#"  <CoSimulation modelIdentifier="{}" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>"#,
        esc(h.model_identifier)
    );
    let _ = writeln!(x, "  <UnitDefinitions>");
    write_units(&mut x, table);
    let _ = writeln!(x, "  </UnitDefinitions>");
    write_types(&mut x, table);
    let _ = writeln!(x, "  <LogCategories>");
    for (n, d) in LOG_CATEGORIES {
        let _ = writeln!(x, r#"    <Category name="{n}" description="{}"/>"#, esc(d));
    }
    let _ = writeln!(x, "  </LogCategories>");
    let _ = writeln!(
        x,
        r#"  <DefaultExperiment startTime="0.0" stopTime="{}" stepSize="{}"/>"#,
        num(h.stop_time),
        num(h.step_size)
    );
    let _ = writeln!(x, "  <ModelVariables>");
    for (vr, v) in table.iter().enumerate() {
        scalar_variable(&mut x, vr, v);
    }
    let _ = writeln!(x, "  </ModelVariables>");
    let _ = writeln!(x, "  <ModelStructure>");
    unknowns(&mut x, "Outputs", table, |v| &v.deps);
    unknowns(&mut x, "InitialUnknowns", table, |v| &v.init_deps);
    let _ = writeln!(x, "  </ModelStructure>");
    let _ = writeln!(x, "</fmiModelDescription>");
    x
}

/// One `ScalarVariable` element (value reference `vr`).
fn scalar_variable(x: &mut String, vr: usize, v: &Var) {
    let caus = match v.causality {
        Causality::Parameter => "parameter",
        Causality::Input => "input",
        Causality::Output => "output",
    };
    let var = match v.variability {
        Variability::Fixed => "fixed",
        Variability::Tunable => "tunable",
        Variability::Continuous => match v.ty {
            Ty::Real => "continuous",
            Ty::Integer => "discrete",
        },
        Variability::Discrete => "discrete",
    };
    let init = match v.initial() {
        "" => String::new(),
        i => format!(r#" initial="{i}""#),
    };
    let _ = writeln!(
        x,
        r#"    <!-- {idx} --><ScalarVariable name="{n}" valueReference="{vr}" description="{d}" causality="{caus}" variability="{var}"{init}>"#,
        idx = vr + 1,
        n = esc(&v.name),
        d = esc(&v.description),
    );
    let start = v.start.map(|s| match v.ty {
        Ty::Real => format!(r#" start="{}""#, num(s)),
        Ty::Integer => format!(r#" start="{}""#, s as i64),
    });
    let start = start.unwrap_or_default();
    match v.ty {
        Ty::Real => {
            let _ = writeln!(x, "      <Real{}{start}/>", real_attributes(v));
        }
        Ty::Integer => {
            let _ = writeln!(x, r#"      <Integer{start}/>"#);
        }
    }
    let _ = writeln!(x, "    </ScalarVariable>");
}

/// The `Unknown` list `element` of ModelStructure: every output with the
/// dependencies `deps` gives (1-based variable indices).
fn unknowns(x: &mut String, element: &str, table: &[Var], deps: impl Fn(&Var) -> &[usize]) {
    let _ = writeln!(x, "    <{element}>");
    for (vr, v) in table.iter().enumerate() {
        if v.causality == Causality::Output {
            let _ = writeln!(
                x,
                r#"      <Unknown index="{}" dependencies="{}"/>"#,
                vr + 1,
                deps_attr(deps(v))
            );
        }
    }
    let _ = writeln!(x, "    </{element}>");
}

/// 64-bit FNV-1a.
fn fnv1a(seed: u64, data: &[u8]) -> u64 {
    let mut h = seed;
    for &b in data {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// The GUID of a model: a 128-bit content hash (two FNV-1a passes) of the model
/// description written with an empty GUID and of the fleet file text.
pub fn guid(h: &Header<'_>, table: &[Var], fleet_text: &str) -> String {
    let undated = Header {
        generated: None,
        ..*h
    };
    let md = model_description(&undated, table, "");
    let mut data = md.into_bytes();
    data.push(0);
    data.extend_from_slice(fleet_text.as_bytes());
    let a = fnv1a(0xcbf2_9ce4_8422_2325, &data);
    let b = fnv1a(0x8422_2325_cbf2_9ce4, &data);
    format!(
        "{{{:08x}-{:04x}-{:04x}-{:04x}-{:012x}}}",
        a >> 32,
        (a >> 16) & 0xffff,
        a & 0xffff,
        b >> 48,
        b & 0xffff_ffff_ffff
    )
}
