//! Per-value-reference checks (base type; settability in the current state) and
//! the loops of `fmi2Get*`/`fmi2Set*` over the model. Every check that fails
//! logs, puts the instance in the error state and returns `fmi2Error`; the
//! message is built on a cold path.

use super::state::{state_name, Instance, INITIALIZATION_MODE, INSTANTIATED};
use super::types::{Fmi2Integer, Fmi2Real, Fmi2Status, Fmi2ValueReference, OK};
use crate::error::ModelError;
use crate::model::{Causality, Ty, Var, Variability};

/// Compact per-variable facts for the get/set checks.
#[derive(Clone, Copy, PartialEq, Eq)]
pub(crate) struct Access {
    ty: Ty,
    settable: Settable,
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Settable {
    /// Inputs and tunable parameters.
    Always,
    /// Fixed parameters: only before initialisation ends.
    BeforeInit,
    /// Outputs.
    Never,
}

impl Access {
    /// The facts of one variable of the model's table.
    pub(crate) fn of(v: &Var) -> Access {
        let settable = match (v.causality, v.variability) {
            (Causality::Output, _) => Settable::Never,
            (Causality::Parameter, Variability::Fixed) => Settable::BeforeInit,
            _ => Settable::Always,
        };
        Access { ty: v.ty, settable }
    }
}

/// What every get/set logs for a NULL array with `nvr > 0`.
const NULL_ARRAYS: &str = "vr or value is NULL with nvr > 0";

impl Instance {
    /// Index of `vr` if it is a variable of base type `ty`.
    #[inline]
    fn check_vr(&mut self, vr: Fmi2ValueReference, ty: Ty) -> Result<usize, Fmi2Status> {
        let idx = vr as usize;
        match self.access.get(idx) {
            Some(a) if a.ty == ty => Ok(idx),
            _ => Err(self.invalid_vr(vr, ty)),
        }
    }

    #[cold]
    fn invalid_vr(&mut self, vr: Fmi2ValueReference, ty: Ty) -> Fmi2Status {
        self.fail(format_args!("invalid {ty:?} value reference {vr}"))
    }

    /// Index of `vr` if it is a variable of type `ty` that may be set in the
    /// current state.
    #[inline]
    fn check_settable(&mut self, vr: Fmi2ValueReference, ty: Ty) -> Result<usize, Fmi2Status> {
        let idx = vr as usize;
        let Some(a) = self.access.get(idx).filter(|a| a.ty == ty) else {
            return Err(self.invalid_vr(vr, ty));
        };
        let ok = match a.settable {
            Settable::Always => true,
            Settable::BeforeInit => self.state & (INSTANTIATED | INITIALIZATION_MODE) != 0,
            Settable::Never => false,
        };
        if ok {
            Ok(idx)
        } else {
            Err(self.not_settable(idx))
        }
    }

    #[cold]
    fn not_settable(&mut self, idx: usize) -> Fmi2Status {
        let msg = match self.model.table().get(idx) {
            Some(v) => format!(
                "variable {} ({:?}, {:?}) cannot be set in state {}",
                v.name,
                v.causality,
                v.variability,
                state_name(self.state)
            ),
            None => format!("invalid value reference {idx}"),
        };
        self.fail(msg)
    }

    #[cold]
    fn non_finite(&mut self, idx: usize, v: f64) -> Fmi2Status {
        let msg = format!(
            "non-finite value {v} for {} refused (not stored)",
            self.model.table()[idx].name
        );
        self.fail(msg)
    }

    #[cold]
    fn set_refused(&mut self, idx: usize, e: ModelError) -> Fmi2Status {
        let msg = format!("{}: {e}", self.model.table()[idx].name);
        self.fail(msg)
    }

    /// `fmi2GetReal`: the model's fast path
    /// ([`crate::model::Model::get_reals_in_place`]), else checks every reference, then
    /// reads them in one model call (outputs of the controller are computed from the
    /// current inputs).
    #[inline(always)]
    pub(crate) fn get_reals(
        &mut self,
        vrs: Option<&[Fmi2ValueReference]>,
        vals: Option<&mut [Fmi2Real]>,
    ) -> Fmi2Status {
        let (Some(vrs), Some(vals)) = (vrs, vals) else {
            return self.fail(NULL_ARRAYS);
        };
        match self.model.get_reals_in_place(vrs, vals, self.time) {
            Some(Ok(())) => OK,
            Some(Err(e)) => self.fail(e),
            None => self.get_reals_checked(vrs, vals),
        }
    }

    /// [`Self::get_reals`] past the model's fast path (out of line: the fast path's
    /// caller keeps a small frame).
    #[inline(never)]
    fn get_reals_checked(
        &mut self,
        vrs: &[Fmi2ValueReference],
        vals: &mut [Fmi2Real],
    ) -> Fmi2Status {
        for r in vrs {
            if let Err(s) = self.check_vr(*r, Ty::Real) {
                return s;
            }
        }
        match self.model.get_reals(vrs, vals, self.time) {
            Ok(()) => OK,
            Err(e) => self.fail(e),
        }
    }

    /// `fmi2GetInteger`.
    pub(crate) fn get_integers(
        &mut self,
        vrs: Option<&[Fmi2ValueReference]>,
        vals: Option<&mut [Fmi2Integer]>,
    ) -> Fmi2Status {
        let (Some(vrs), Some(vals)) = (vrs, vals) else {
            return self.fail(NULL_ARRAYS);
        };
        for (r, out) in vrs.iter().zip(vals.iter_mut()) {
            let idx = match self.check_vr(*r, Ty::Integer) {
                Ok(i) => i,
                Err(s) => return s,
            };
            match self.model.get_integer(idx, self.time) {
                Ok(v) => *out = v,
                Err(e) => return self.fail(e),
            }
        }
        OK
    }

    /// `fmi2SetReal`: inputs, tunable parameters, fixed parameters before the end
    /// of initialisation. A call with a NaN/Inf or a reference that is not settable
    /// stores nothing. The model's fast path
    /// ([`crate::model::Model::set_reals_in_place`]) takes the calls that only write
    /// finite values to inputs it stores in place (it puts back what it stored when it
    /// declines); [`Self::set_reals_checked`] checks every reference and value of the
    /// others before it stores any.
    #[inline(always)]
    pub(crate) fn set_reals(
        &mut self,
        vrs: Option<&[Fmi2ValueReference]>,
        vals: Option<&[Fmi2Real]>,
    ) -> Fmi2Status {
        let (Some(vrs), Some(vals)) = (vrs, vals) else {
            return self.fail(NULL_ARRAYS);
        };
        if self.model.set_reals_in_place(vrs, vals) {
            return OK;
        }
        self.set_reals_checked(vrs, vals)
    }

    /// [`Self::set_reals`] past the model's fast path (out of line, as
    /// [`Self::get_reals_checked`]).
    #[inline(never)]
    fn set_reals_checked(&mut self, vrs: &[Fmi2ValueReference], vals: &[Fmi2Real]) -> Fmi2Status {
        for (r, &v) in vrs.iter().zip(vals) {
            let idx = match self.check_settable(*r, Ty::Real) {
                Ok(i) => i,
                Err(s) => return s,
            };
            if !v.is_finite() {
                return self.non_finite(idx, v);
            }
        }
        match self.model.set_reals(vrs, vals) {
            Ok(()) => OK,
            Err((i, e)) => self.set_refused(vrs.get(i).map_or(0, |&r| r as usize), e),
        }
    }

    /// `fmi2SetInteger` (the plant's `substeps`).
    pub(crate) fn set_integers(
        &mut self,
        vrs: Option<&[Fmi2ValueReference]>,
        vals: Option<&[Fmi2Integer]>,
    ) -> Fmi2Status {
        let (Some(vrs), Some(vals)) = (vrs, vals) else {
            return self.fail(NULL_ARRAYS);
        };
        for (r, &v) in vrs.iter().zip(vals) {
            let idx = match self.check_settable(*r, Ty::Integer) {
                Ok(i) => i,
                Err(s) => return s,
            };
            if let Err(e) = self.model.set_integer(idx, v) {
                return self.fail(e);
            }
        }
        OK
    }

    /// Get/set of a type the models have no variable of (boolean, string): only
    /// `nvr == 0` succeeds.
    pub(crate) fn no_vars(&mut self, nvr: usize, vr_null: bool, val_null: bool) -> Fmi2Status {
        if nvr == 0 {
            OK
        } else if vr_null || val_null {
            self.fail(NULL_ARRAYS)
        } else {
            self.fail("the model has no variable of this type (invalid value reference)")
        }
    }
}
