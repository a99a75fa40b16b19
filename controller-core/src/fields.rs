//! Storage of configuration fields: the [`Field`] trait through which generic code
//! (the fleet loader, validation, the FMU tables) reads and writes a parameter by its
//! id, whatever its type, and the `choice!` macro that declares the enums chosen by
//! name in a fleet file (DESIGN §6).

use crate::scalar::Real;

/// The values of an enum chosen by name: fleet-file names and descriptions, in index
/// order (the index is the value's number in the C API).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Choices {
    /// Rust type name of the enum (`Platform`).
    pub type_name: &'static str,
    /// Fleet-file spellings.
    pub names: &'static [&'static str],
    /// One-line descriptions.
    pub docs: &'static [&'static str],
}

/// What a configuration slot holds: numbers, or the index of a choice.
#[derive(Debug)]
pub enum FieldRef<'a, T> {
    /// The components (all of them, active or not).
    Reals(&'a [T]),
    /// The index of the chosen value in the row's names.
    Choice(usize),
}

/// Mutable access to a configuration slot.
pub enum FieldMut<'a, T> {
    /// The components.
    Reals(&'a mut [T]),
    /// A choice, set by index.
    Choice(&'a mut dyn ChoiceSlot),
}

/// An enum stored in the configuration and set by the index of its name.
pub trait ChoiceSlot {
    /// Index of the current value.
    fn index(&self) -> usize;
    /// Sets the value by index; false (unchanged) when out of range.
    fn set_index(&mut self, i: usize) -> bool;
}

/// The storage types the schema's struct fields may have.
pub trait Field<T> {
    /// Read access.
    fn get(&self) -> FieldRef<'_, T>;
    /// Write access.
    fn get_mut(&mut self) -> FieldMut<'_, T>;
    /// All zeros (or the first choice), before defaults are applied.
    fn zero() -> Self;
}

impl<T: Real> Field<T> for T {
    fn get(&self) -> FieldRef<'_, T> {
        FieldRef::Reals(core::slice::from_ref(self))
    }
    fn get_mut(&mut self) -> FieldMut<'_, T> {
        FieldMut::Reals(core::slice::from_mut(self))
    }
    fn zero() -> Self {
        T::ZERO
    }
}

impl<T: Real, const N: usize> Field<T> for [T; N] {
    fn get(&self) -> FieldRef<'_, T> {
        FieldRef::Reals(self)
    }
    fn get_mut(&mut self) -> FieldMut<'_, T> {
        FieldMut::Reals(self)
    }
    fn zero() -> Self {
        [T::ZERO; N]
    }
}

impl<T: Real, const N: usize> Field<T> for [[T; 3]; N] {
    fn get(&self) -> FieldRef<'_, T> {
        FieldRef::Reals(self.as_flattened())
    }
    fn get_mut(&mut self) -> FieldMut<'_, T> {
        FieldMut::Reals(self.as_flattened_mut())
    }
    fn zero() -> Self {
        [[T::ZERO; 3]; N]
    }
}

/// Declares a fieldless enum stored in the configuration and chosen by name in the
/// fleet file: the enum, its names in index order and its [`Field`] impl.
macro_rules! choice {
    (
        $(#[$meta:meta])*
        pub enum $E:ident {
            $(#[doc = $doc0:literal])* $V0:ident = $name0:literal
            $(, $(#[doc = $doc:literal])* $V:ident = $name:literal )* $(,)?
        }
    ) => {
        $(#[$meta])*
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
        #[repr(u8)]
        pub enum $E { $(#[doc = $doc0])* $V0, $( $(#[doc = $doc])* $V ),* }

        impl $E {
            /// Every value, in index order (the index is the C API's number).
            pub const ALL: &'static [$E] = &[$E::$V0, $($E::$V),*];
            /// The fleet-file spellings, in index order.
            pub const NAMES: &'static [&'static str] = &[$name0, $($name),*];
            /// Names and descriptions for the schema.
            pub const CHOICES: $crate::fields::Choices = $crate::fields::Choices {
                type_name: stringify!($E),
                names: $E::NAMES,
                docs: &[concat!($($doc0),*), $(concat!($($doc),*)),*],
            };
            /// The fleet-file spelling.
            pub fn name(self) -> &'static str {
                $E::NAMES.get(self as usize).copied().unwrap_or("")
            }
            /// The value with index `i`.
            pub fn from_index(i: usize) -> Option<$E> {
                $E::ALL.get(i).copied()
            }
        }

        impl $crate::fields::ChoiceSlot for $E {
            fn index(&self) -> usize {
                *self as usize
            }
            fn set_index(&mut self, i: usize) -> bool {
                match $E::from_index(i) {
                    Some(v) => {
                        *self = v;
                        true
                    }
                    None => false,
                }
            }
        }

        impl<T> $crate::fields::Field<T> for $E {
            fn get(&self) -> $crate::fields::FieldRef<'_, T> {
                $crate::fields::FieldRef::Choice(*self as usize)
            }
            fn get_mut(&mut self) -> $crate::fields::FieldMut<'_, T> {
                $crate::fields::FieldMut::Choice(self)
            }
            fn zero() -> Self {
                $E::$V0
            }
        }
    };
}
pub(crate) use choice;
