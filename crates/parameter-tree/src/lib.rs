//! One declaration per parameter, for nested parameter structs.
//!
//! A model crate declares each of its parameter sets once, as a *parameter
//! tree*: every field with its Rust documentation, its type, its default
//! and (for a field the FMU exposes) its FMI row. The tree is written once,
//! inside an X-macro of the model crate (`controller_parameter_table!`,
//! ...: `table!(callback, { head })` expands to `callback! { { head } tree
//! }`), and expanded twice:
//!
//! * in the model crate by [`parameter_structs!`]: the structs (one per
//!   `struct` group) and the default constant, with no FMI types;
//! * in the FMU's table (crate `fmu-tables`) by
//!   `model_description::parameter_tree!`: the rows of
//!   `model_description::parameter_table!` (the FMI variables with the
//!   default as start value, their value references, the reader and the
//!   writer), each bound to the field by its path in the tree.
//!
//! Adding a parameter is one row in its group. A type that appears more
//! than once with other defaults and FMI names (a funnel shape, a sensor
//! channel, a sonar beam) is declared in its own module; each use is an
//! *instance group* that gives every field its default and row, and the
//! compiler asks for each (a struct literal), unless the group starts
//! `from` a named constant whose values it takes.
//!
//! # Grammar
//!
//! ```text
//! tree     := #[attr]* pub struct Name { item* }  #[attr]* pub const NAME ;
//! item     := #[attr]* field : Type = default ;                     opaque: no FMI row
//!           | #[attr]* field : Type = default => row ;              a leaf
//!           | #[attr]* field : #[attr]* struct Name { item* }       a struct declared here
//!           | #[attr]* field : Type (from CONST)? { member* }       an instance of Type
//!           | #[attr]* field : [Type; N] { element* }               an array
//!           | #[attr]* field : Type = default => rows table ;       another table's set
//! member   := field (= default)? => row ;                           (no default: from CONST)
//!           | field : Type (from CONST)? { member* }
//!           | field : [Type; N] { element* }
//! element  := [index] = default => row ;                            a scalar element
//!           | [index] (from CONST)? { member* }                     a struct element
//! row      := kind fmi_name (x factor)? "description" (.builder(args))*
//! ```
//!
//! `rows table` includes a parameter set declared by its own X-macro
//! `table` (a path; its tree's default need not be `default`, which this
//! field takes): the struct is that table's, its FMI rows come under this
//! field's path.
//!
//! `row` is a row of `model_description::parameter_table!` without its
//! path (the tree gives it): `kind` is `real`, `boolean` or `integer`. An
//! array's default is built by index (`a[index] = value`), so its elements
//! may come in any order; an element that is missing has no row, which the
//! FMU tables' tests catch (every field changed through the FMI rows).
//! Paths that the FMU side resolves (array indices) must be written with
//! `$crate::` in the X-macro.

// A macro crate: nothing here runs, and what its macros emit (structs and
// constants) cannot panic. Linked into the FMUs all the same, so it carries
// the attribute every such crate carries (crates/fmi2-export/tests/no_panics.rs).
#![no_std]
#![cfg_attr(
    not(test),
    deny(
        clippy::unwrap_used,
        clippy::expect_used,
        clippy::panic,
        clippy::todo,
        clippy::unimplemented,
        clippy::unreachable
    )
)]

/// Emits the structs and the default constant of a parameter tree (see
/// the [crate] documentation for the grammar).
///
/// ```
/// #[derive(Clone, Copy, Debug, PartialEq)]
/// pub struct Shape { pub gamma0: f64, pub a0: f64 }
///
/// parameter_tree::parameter_structs! {
///     /// The settings.
///     #[derive(Clone, Copy, Debug, PartialEq)]
///     pub struct Settings {
///         /// A gain.
///         k: f64 = 0.5 => real k "A gain" .min(0.0);
///         /// A loop.
///         inner: #[derive(Clone, Copy, Debug, PartialEq)] struct Inner {
///             /// Its rate.
///             rate: f64 = 2.0 => real rate "Its rate" .unit("1/s");
///         }
///         /// A funnel.
///         funnel: Shape {
///             gamma0 = 1.0 => real gamma0 "Width";
///             a0 = 0.1 => real a0 "Decay";
///         }
///         /// Three weights.
///         weights: [f64; 3] {
///             [0] = 1.0 => real w0 "First";
///             [2] = 3.0 => real w2 "Third";
///             [1] = 2.0 => real w1 "Second";
///         }
///         /// Not an FMI parameter.
///         tag: u8 = 7;
///     }
///     /// The defaults.
///     pub const DEFAULT;
/// }
///
/// let d = Settings::DEFAULT;
/// assert_eq!((d.k, d.inner.rate, d.funnel.a0, d.weights, d.tag), (0.5, 2.0, 0.1, [1.0, 2.0, 3.0], 7));
/// ```
#[macro_export]
macro_rules! parameter_structs {
    // --- entry: the tree (an X-macro passes its head `{ ... }` first) ------
    ({ $($head:tt)* } $($tree:tt)*) => { $crate::parameter_structs!($($tree)*); };
    (
        $(#[$sattr:meta])* pub struct $name:ident { $($items:tt)* }
        $(#[$cattr:meta])* pub const $default:ident;
    ) => {
        $crate::parameter_structs!(@struct [$(#[$sattr])*] $name [] $($items)*);
        impl $name {
            $(#[$cattr])*
            pub const $default: $name = $crate::parameter_structs!(@value $name [] [] $($items)*);
        }
    };

    // --- @struct: the struct declarations ---------------------------------
    (@struct [$($sattr:tt)*] $name:ident [$($fields:tt)*]) => {
        $($sattr)*
        pub struct $name { $($fields)* }
    };
    // a struct declared here: its own declaration, and a field of its type
    (@struct $sattr:tt $name:ident [$($fields:tt)*]
        $(#[$fattr:meta])* $field:ident : $(#[$nattr:meta])* struct $inner:ident { $($items:tt)* }
        $($rest:tt)*
    ) => {
        $crate::parameter_structs!(@struct [$(#[$nattr])*] $inner [] $($items)*);
        $crate::parameter_structs!(@struct $sattr $name [$($fields)* $(#[$fattr])* pub $field: $inner,] $($rest)*);
    };
    // an instance of a type declared elsewhere
    (@struct $sattr:tt $name:ident [$($fields:tt)*]
        $(#[$fattr:meta])* $field:ident : $ty:ident $(from $base:path)? { $($members:tt)* }
        $($rest:tt)*
    ) => {
        $crate::parameter_structs!(@struct $sattr $name [$($fields)* $(#[$fattr])* pub $field: $ty,] $($rest)*);
    };
    // an array
    (@struct $sattr:tt $name:ident [$($fields:tt)*]
        $(#[$fattr:meta])* $field:ident : [$ty:ident; $n:expr] { $($elements:tt)* }
        $($rest:tt)*
    ) => {
        $crate::parameter_structs!(@struct $sattr $name [$($fields)* $(#[$fattr])* pub $field: [$ty; $n],] $($rest)*);
    };
    // a parameter set of its own table
    (@struct $sattr:tt $name:ident [$($fields:tt)*]
        $(#[$fattr:meta])* $field:ident : $ty:ty = $value:expr => rows $table:path ;
        $($rest:tt)*
    ) => {
        $crate::parameter_structs!(@struct $sattr $name [$($fields)* $(#[$fattr])* pub $field: $ty,] $($rest)*);
    };
    // a leaf
    (@struct $sattr:tt $name:ident [$($fields:tt)*]
        $(#[$fattr:meta])* $field:ident : $ty:ty = $value:expr
            => $kind:ident $fmi:ident $(x $factor:literal)? $desc:literal $(. $method:ident ($($arg:tt)*))* ;
        $($rest:tt)*
    ) => {
        $crate::parameter_structs!(@struct $sattr $name [$($fields)* $(#[$fattr])* pub $field: $ty,] $($rest)*);
    };
    // an opaque field
    (@struct $sattr:tt $name:ident [$($fields:tt)*]
        $(#[$fattr:meta])* $field:ident : $ty:ty = $value:expr ;
        $($rest:tt)*
    ) => {
        $crate::parameter_structs!(@struct $sattr $name [$($fields)* $(#[$fattr])* pub $field: $ty,] $($rest)*);
    };

    // --- @value: the default, a struct literal ------------------------------
    // `@value Type [field inits] [base] items`
    (@value $name:ident [$($inits:tt)*] []) => { $name { $($inits)* } };
    (@value $name:ident [$($inits:tt)*] [$base:path]) => { $name { $($inits)* ..$base } };
    (@value $name:ident [$($inits:tt)*] $base:tt
        $(#[$fattr:meta])* $field:ident : $(#[$nattr:meta])* struct $inner:ident { $($items:tt)* }
        $($rest:tt)*
    ) => {
        $crate::parameter_structs!(@value $name [$($inits)*
            $field: $crate::parameter_structs!(@value $inner [] [] $($items)*),] $base $($rest)*)
    };
    (@value $name:ident [$($inits:tt)*] $base:tt
        $(#[$fattr:meta])* $field:ident : $ty:ident $(from $ibase:path)? { $($members:tt)* }
        $($rest:tt)*
    ) => {
        $crate::parameter_structs!(@value $name [$($inits)*
            $field: $crate::parameter_structs!(@value $ty [] [$($ibase)?] $($members)*),] $base $($rest)*)
    };
    (@value $name:ident [$($inits:tt)*] $base:tt
        $(#[$fattr:meta])* $field:ident : [$ty:ident; $n:expr] { $($elements:tt)* }
        $($rest:tt)*
    ) => {
        $crate::parameter_structs!(@value $name [$($inits)*
            $field: $crate::parameter_structs!(@array $ty, $n, [] $($elements)*),] $base $($rest)*)
    };
    // a parameter set of its own table: its named default
    (@value $name:ident [$($inits:tt)*] $base:tt
        $(#[$fattr:meta])* $field:ident : $ty:ty = $value:expr => rows $table:path ;
        $($rest:tt)*
    ) => {
        $crate::parameter_structs!(@value $name [$($inits)* $field: $value,] $base $($rest)*)
    };
    // a typed leaf or opaque field (a struct declared here)
    (@value $name:ident [$($inits:tt)*] $base:tt
        $(#[$fattr:meta])* $field:ident : $ty:ty = $value:expr
            $(=> $kind:ident $fmi:ident $(x $factor:literal)? $desc:literal $(. $method:ident ($($arg:tt)*))*)? ;
        $($rest:tt)*
    ) => {
        $crate::parameter_structs!(@value $name [$($inits)* $field: $value,] $base $($rest)*)
    };
    // an instance member with its default
    (@value $name:ident [$($inits:tt)*] $base:tt
        $field:ident = $value:expr
            => $kind:ident $fmi:ident $(x $factor:literal)? $desc:literal $(. $method:ident ($($arg:tt)*))* ;
        $($rest:tt)*
    ) => {
        $crate::parameter_structs!(@value $name [$($inits)* $field: $value,] $base $($rest)*)
    };
    // an instance member that keeps its base's value
    (@value $name:ident [$($inits:tt)*] $base:tt
        $field:ident
            => $kind:ident $fmi:ident $(x $factor:literal)? $desc:literal $(. $method:ident ($($arg:tt)*))* ;
        $($rest:tt)*
    ) => {
        $crate::parameter_structs!(@value $name [$($inits)*] $base $($rest)*)
    };

    // --- @array: the default of an array, element by element --------------
    // `@array Type, N, [(index) (value) ...] elements`
    (@array $ty:ident, $n:expr, [($i0:expr) ($v0:expr) $(($i:expr) ($v:expr))*]) => {{
        let mut a: [$ty; $n] = [$v0; $n];
        $(a[$i] = $v;)*
        a
    }};
    (@array $ty:ident, $n:expr, [$($done:tt)*]
        [$index:expr] = $value:expr
            => $kind:ident $fmi:ident $(x $factor:literal)? $desc:literal $(. $method:ident ($($arg:tt)*))* ;
        $($rest:tt)*
    ) => {
        $crate::parameter_structs!(@array $ty, $n, [$($done)* ($index) ($value)] $($rest)*)
    };
    (@array $ty:ident, $n:expr, [$($done:tt)*]
        [$index:expr] $(from $ebase:path)? { $($members:tt)* }
        $($rest:tt)*
    ) => {
        $crate::parameter_structs!(@array $ty, $n, [$($done)*
            ($index) ($crate::parameter_structs!(@value $ty [] [$($ebase)?] $($members)*))] $($rest)*)
    };
}
