//! Creating an instance: the arguments of `fmi2Instantiate`, the fleet file,
//! and the GUID that selects the model.

use super::access::Access;
use super::state::{emit, fun, Instance, CAT_ERROR, INSTANTIATED};
use super::types::{
    Fmi2CallbackLogger, Fmi2Component, Fmi2ComponentEnvironment, Fmi2Type, CO_SIMULATION, ERROR,
};
use crate::error::ModelError;
use crate::model::LOG_CATEGORIES;
use crate::Kind;
use std::ffi::CString;
use std::fmt;
use std::path::PathBuf;

/// Why `fmi2Instantiate` returns NULL (logged, prefixed with the function name).
#[derive(Debug)]
pub(crate) enum InstantiateError {
    /// NULL or empty `instanceName`.
    Name,
    /// Not `fmi2CoSimulation`.
    NotCoSimulation,
    /// NULL `fmuGUID`.
    NullGuid,
    /// The fleet file cannot be found, read or parsed.
    Fleet(String),
    /// The fleet is refused by a model.
    Model(ModelError),
    /// No model of this binary has the GUID.
    WrongGuid {
        /// The GUID passed.
        guid: String,
        /// The fleet file used.
        fleet: PathBuf,
        /// What each model expects, as `"{guid} (identifier)"`.
        expected: Vec<String>,
    },
}

impl fmt::Display for InstantiateError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        use InstantiateError as E;
        match self {
            E::Name => write!(f, "instanceName must be a non-empty string"),
            E::NotCoSimulation => {
                write!(f, "only Co-Simulation (fmi2CoSimulation) is supported")
            }
            E::NullGuid => write!(f, "fmuGUID is NULL"),
            E::Fleet(e) => write!(f, "{e}"),
            E::Model(e) => write!(f, "{e}"),
            E::WrongGuid {
                guid,
                fleet,
                expected,
            } => write!(
                f,
                "wrong GUID {guid}; this binary with fleet {} expects {}",
                fleet.display(),
                expected.join(" or ")
            ),
        }
    }
}

/// The arguments of `fmi2Instantiate` that decide the instance, as Rust values.
pub(crate) struct Request {
    /// `instanceName` (`None` for NULL).
    pub(crate) name: Option<String>,
    /// `fmuType`.
    pub(crate) fmu_type: Fmi2Type,
    /// `fmuGUID` (`None` for NULL).
    pub(crate) guid: Option<String>,
    /// `fmuResourceLocation` (`None` for NULL).
    pub(crate) location: Option<String>,
    /// The master's logger (non-null).
    pub(crate) logger: Fmi2CallbackLogger,
    /// Passed back to the logger.
    pub(crate) env: Fmi2ComponentEnvironment,
    /// `loggingOn`: every category on, or all off.
    pub(crate) logging_on: bool,
}

/// The instance name as a C string for the logger (NULs become spaces).
fn c_name(name: &str) -> CString {
    CString::new(name.replace('\0', " ")).unwrap_or_default()
}

/// `fmi2Instantiate` after its pointers are read: the new instance, or NULL
/// after logging why.
pub(crate) fn create(r: Request) -> Fmi2Component {
    let (logger, env) = (r.logger, r.env);
    let name = c_name(r.name.as_deref().unwrap_or_default());
    match instance(r) {
        Ok(inst) => Box::into_raw(inst) as Fmi2Component,
        Err(e) => {
            let msg = format!("{}: {e}", fun::fmi2Instantiate.name);
            emit(logger, env, &name, ERROR, CAT_ERROR, &msg);
            std::ptr::null_mut()
        }
    }
}

/// Builds the instance `r` asks for: checks the arguments, loads the fleet and
/// picks the model whose GUID matches.
fn instance(r: Request) -> Result<Box<Instance>, InstantiateError> {
    let name = r
        .name
        .filter(|n| !n.is_empty())
        .ok_or(InstantiateError::Name)?;
    if r.fmu_type != CO_SIMULATION {
        return Err(InstantiateError::NotCoSimulation);
    }
    let guid = r.guid.ok_or(InstantiateError::NullGuid)?;
    let loaded =
        crate::resources::load_fleet(r.location.as_deref()).map_err(InstantiateError::Fleet)?;
    let mut found = None;
    let mut expected = Vec::new();
    for kind in Kind::all(loaded.fleet.config.n_robots) {
        let (model, g) =
            crate::build(kind, &loaded.fleet, &loaded.text).map_err(InstantiateError::Model)?;
        if g == guid {
            found = Some((kind, model));
            break;
        }
        expected.push(format!("{g} ({})", kind.identifier()));
    }
    let Some((kind, model)) = found else {
        return Err(InstantiateError::WrongGuid {
            guid,
            fleet: loaded.path,
            expected,
        });
    };
    let inst = Box::new(Instance {
        name: c_name(&name),
        logger: r.logger,
        env: r.env,
        logging_on: r.logging_on,
        categories: vec![r.logging_on; LOG_CATEGORIES.len()],
        state: INSTANTIATED,
        kind,
        access: model.table().iter().map(Access::of).collect(),
        model,
        time: 0.0,
        start_time: 0.0,
        status_string: CString::default(),
        call: fun::fmi2Instantiate.name,
        states: Vec::new(),
    });
    inst.event(&format!(
        "{}: {} instance from {}",
        fun::fmi2Instantiate.name,
        kind.identifier(),
        loaded.path.display()
    ));
    Ok(inst)
}
