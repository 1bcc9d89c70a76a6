//! Parameter tables: one row per FMI parameter, bound to the model field it
//! sets, from which [`parameter_table!`](crate::parameter_table) emits the
//! variables (with the model's own default as start value), their value
//! references (resolved at compile time: a name that is not in the FMU's
//! table fails the build), and the reader and writer between the FMU's
//! value store and the model's parameter struct.

/// Read access to an FMU's value store by value reference (implemented by
/// the export layer's store; the tables need no FMI types).
pub trait ValueSource {
    /// The Real at `vr`.
    fn real(&self, vr: u32) -> f64;
    /// The Integer at `vr`.
    fn integer(&self, vr: u32) -> i32;
    /// The Boolean at `vr`.
    fn boolean(&self, vr: u32) -> bool;
}

/// Write access to an FMU's value store by value reference.
pub trait ValueSink {
    /// Set the Real at `vr`.
    fn set_real(&mut self, vr: u32, value: f64);
    /// Set the Integer at `vr`.
    fn set_integer(&mut self, vr: u32, value: i32);
    /// Set the Boolean at `vr`.
    fn set_boolean(&mut self, vr: u32, value: bool);
}

/// A table without one of the parameters a reader needs (an FMU built
/// wrongly).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MissingParameter(pub &'static str);

impl std::fmt::Display for MissingParameter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "table has no Real parameter '{}'", self.0)
    }
}

impl std::error::Error for MissingParameter {}

/// One table of fixed parameters bound to the fields of a parameter struct.
///
/// ```text
/// parameter_table! {
///     params ControllerParams = D, in VARIABLES;
///     rows TAIL, vr pvr, read read_params, write write_params;
///     real k_u [speed.k] "Speed reaching gain (eq. 39)" .min(0.0);
///     boolean compensate_drift [compensate_drift] "Feed the disturbances forward";
///     integer reaching_law [law] "0 = paper, 1 = robust" .int_range(0, 1);
/// }
/// ```
///
/// Each row is `kind name [field path] "description" builder calls;`: the
/// FMI name (an identifier), the place in the struct (`D.path` is the
/// default, `p.path` what the reader sets and the writer reads) and the
/// description, then any `Variable` builder calls (`.unit("m")`,
/// `.range(0.0, 1.0)`). A Real the FMU shows in another unit than the
/// model keeps gives the factor after the path: `real rpm_max [n_max] x
/// 60.0 ...` (FMI value = field x 60; the reader divides). Kinds: `real` (`f64`), `boolean` (`bool`) and
/// `integer` (an `i32`, or a field-less enum: the default is `D.path as
/// i32`, the reader converts with `From<i32>`). The macro emits
///
/// * `const rows: &[Variable]`, the variables in row order;
/// * `mod vr` with one `u32` constant per name, resolved in the FMU's full
///   table `in` at compile time;
/// * `fn read(src: &impl ValueSource, p: &mut Params)` and
///   `fn write(p: &Params, dst: &mut impl ValueSink)`.
///
/// A field is named once per row, so a row cannot set another row's field;
/// a mistyped field or name does not compile.
#[macro_export]
macro_rules! parameter_table {
    (
        params $params:ty = $d:ident, in $table:ident;
        rows $rows:ident, vr $vr:ident, read $read:ident, write $write:ident;
        $( $kind:ident $name:ident [$($path:tt)+] $(x $factor:literal)? $desc:literal
            $(. $method:ident ( $($arg:expr),* ))* ; )*
    ) => {
        /// The parameters of this table, in modelDescription order.
        const $rows: &[$crate::Variable] = &[
            $( $crate::parameter_table!(@variable $kind $name, $d.$($path)+ $(* $factor)?, $desc)
                $(. $method($($arg),*))* ),*
        ];

        /// Value references of this table's parameters.
        #[allow(non_upper_case_globals, missing_docs)]
        pub mod $vr {
            $( pub const $name: u32 = $crate::vr_of(
                super::$table,
                stringify!($name),
                $crate::parameter_table!(@base $kind),
            ); )*
        }

        /// Set each field of `p` that this table declares from `src`.
        pub fn $read(src: &impl $crate::ValueSource, p: &mut $params) {
            $( p.$($path)+ = $crate::parameter_table!(@read $kind src, $vr::$name) $(/ $factor)?; )*
        }

        /// Write each field of `p` that this table declares to `dst`.
        pub fn $write(p: &$params, dst: &mut impl $crate::ValueSink) {
            $( $crate::parameter_table!(@write $kind dst, $vr::$name, p.$($path)+ $(* $factor)?); )*
        }
    };
    (@variable real $name:ident, $default:expr, $desc:literal) => {
        $crate::Variable::real_parameter(stringify!($name), $default, $desc)
    };
    (@variable boolean $name:ident, $default:expr, $desc:literal) => {
        $crate::Variable::boolean_parameter(stringify!($name), $default, $desc)
    };
    (@variable integer $name:ident, $default:expr, $desc:literal) => {
        $crate::Variable::integer_parameter(stringify!($name), $default as i32, $desc)
    };
    (@base real) => { $crate::BaseType::Real };
    (@base boolean) => { $crate::BaseType::Boolean };
    (@base integer) => { $crate::BaseType::Integer };
    (@read real $src:ident, $vr:path) => { $src.real($vr) };
    (@read boolean $src:ident, $vr:path) => { $src.boolean($vr) };
    (@read integer $src:ident, $vr:path) => { ::core::convert::From::from($src.integer($vr)) };
    (@write real $dst:ident, $vr:path, $value:expr) => { $dst.set_real($vr, $value) };
    (@write boolean $dst:ident, $vr:path, $value:expr) => { $dst.set_boolean($vr, $value) };
    (@write integer $dst:ident, $vr:path, $value:expr) => { $dst.set_integer($vr, $value as i32) };
}

/// [`parameter_table!`](crate::parameter_table) from a parameter tree (the
/// grammar of the `parameter-tree` crate): the callback of a model crate's
/// X-macro, which passes the table's head first.
///
/// ```text
/// auv_control::controller_parameter_table!(parameter_tree, {
///     params ControllerParams = D, in VARIABLES;
///     rows TAIL, vr param_vr, read read_params, write write_params;
/// });
/// ```
///
/// Each row of the tree becomes a row of `parameter_table!` whose path is
/// the row's place in the tree (`speed.funnel.gamma0`,
/// `estimator.channels[0].sigma`), in the tree's order; opaque fields (no
/// row) are left out; a field `=> rows table` walks that table's tree
/// under its path. The walk keeps a stack of the groups it is inside.
#[macro_export]
macro_rules! parameter_tree {
    // --- back from an included table (below), then the entry ----------------
    ({ @resume $head:tt $rows:tt $stack:tt $prefix:tt }
        $(#[$sattr:meta])* pub struct $name:ident { $($items:tt)* }
        $(#[$cattr:meta])* pub const $default:ident;
    ) => {
        $crate::parameter_tree!(@walk $head $rows $stack $prefix $($items)*);
    };
    ({ $($head:tt)* }
        $(#[$sattr:meta])* pub struct $name:ident { $($items:tt)* }
        $(#[$cattr:meta])* pub const $default:ident;
    ) => {
        $crate::parameter_tree!(@walk { $($head)* } [] [] [] $($items)*);
    };

    // --- the end: every group walked ----------------------------------------
    (@walk { $($head:tt)* } [$($rows:tt)*] [] [$($prefix:tt)*]) => {
        $crate::parameter_table! { $($head)* $($rows)* }
    };
    // the end of a group: back to the one that holds it
    (@walk $head:tt $rows:tt [[{$($outer:tt)*} {$($rest:tt)*}] $($stack:tt)*] [$($prefix:tt)*]) => {
        $crate::parameter_tree!(@walk $head $rows [$($stack)*] [$($outer)*] $($rest)*);
    };

    // --- groups: walk their items under the longer path --------------------
    (@walk $head:tt $rows:tt [$($stack:tt)*] [$($prefix:tt)*]
        $(#[$fattr:meta])* $field:ident : $(#[$nattr:meta])* struct $inner:ident { $($items:tt)* }
        $($rest:tt)*
    ) => {
        $crate::parameter_tree!(@walk $head $rows [[{$($prefix)*} {$($rest)*}] $($stack)*]
            [$($prefix)* $field .] $($items)*);
    };
    (@walk $head:tt $rows:tt [$($stack:tt)*] [$($prefix:tt)*]
        $(#[$fattr:meta])* $field:ident : $ty:ident $(from $base:path)? { $($members:tt)* }
        $($rest:tt)*
    ) => {
        $crate::parameter_tree!(@walk $head $rows [[{$($prefix)*} {$($rest)*}] $($stack)*]
            [$($prefix)* $field .] $($members)*);
    };
    (@walk $head:tt $rows:tt [$($stack:tt)*] [$($prefix:tt)*]
        $(#[$fattr:meta])* $field:ident : [$ty:ident; $n:expr] { $($elements:tt)* }
        $($rest:tt)*
    ) => {
        $crate::parameter_tree!(@walk $head $rows [[{$($prefix)*} {$($rest)*}] $($stack)*]
            [$($prefix)* $field] $($elements)*);
    };
    (@walk $head:tt $rows:tt [$($stack:tt)*] [$($prefix:tt)*]
        [$index:expr] $(from $base:path)? { $($members:tt)* }
        $($rest:tt)*
    ) => {
        $crate::parameter_tree!(@walk $head $rows [[{$($prefix)*} {$($rest)*}] $($stack)*]
            [$($prefix)* [$index] .] $($members)*);
    };

    // a parameter set of its own table: walk that table's tree under this
    // field (its X-macro calls back with the walk's state as its head)
    (@walk $head:tt $rows:tt [$($stack:tt)*] [$($prefix:tt)*]
        $(#[$fattr:meta])* $field:ident : $ty:ty = $value:expr => rows $table:path ;
        $($rest:tt)*
    ) => {
        $table!($crate::parameter_tree, { @resume $head $rows
            [[{$($prefix)*} {$($rest)*}] $($stack)*] [$($prefix)* $field .] });
    };

    // --- rows ------------------------------------------------------------------
    (@walk $head:tt [$($rows:tt)*] $stack:tt [$($prefix:tt)*]
        $(#[$fattr:meta])* $field:ident : $ty:ty = $value:expr
            => $kind:ident $fmi:ident $(x $factor:literal)? $desc:literal $(. $method:ident ($($arg:tt)*))* ;
        $($rest:tt)*
    ) => {
        $crate::parameter_tree!(@walk $head [$($rows)*
            $kind $fmi [$($prefix)* $field] $(x $factor)? $desc $(. $method ($($arg)*))* ;] $stack [$($prefix)*] $($rest)*);
    };
    (@walk $head:tt $rows:tt $stack:tt [$($prefix:tt)*]
        $(#[$fattr:meta])* $field:ident : $ty:ty = $value:expr ;
        $($rest:tt)*
    ) => {
        $crate::parameter_tree!(@walk $head $rows $stack [$($prefix)*] $($rest)*);
    };
    (@walk $head:tt [$($rows:tt)*] $stack:tt [$($prefix:tt)*]
        $field:ident $(= $value:expr)?
            => $kind:ident $fmi:ident $(x $factor:literal)? $desc:literal $(. $method:ident ($($arg:tt)*))* ;
        $($rest:tt)*
    ) => {
        $crate::parameter_tree!(@walk $head [$($rows)*
            $kind $fmi [$($prefix)* $field] $(x $factor)? $desc $(. $method ($($arg)*))* ;] $stack [$($prefix)*] $($rest)*);
    };
    (@walk $head:tt [$($rows:tt)*] $stack:tt [$($prefix:tt)*]
        [$index:expr] = $value:expr
            => $kind:ident $fmi:ident $(x $factor:literal)? $desc:literal $(. $method:ident ($($arg:tt)*))* ;
        $($rest:tt)*
    ) => {
        $crate::parameter_tree!(@walk $head [$($rows)*
            $kind $fmi [$($prefix)* [$index]] $(x $factor)? $desc $(. $method ($($arg)*))* ;] $stack [$($prefix)*] $($rest)*);
    };
}
