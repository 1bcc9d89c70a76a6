//! A small FMI 2.0 Co-Simulation export layer shared by every FMU of the
//! project.
//!
//! An FMU crate provides a variable table (see `model-description`) and an
//! implementation of [`FmuModel`]; `export_fmi2!(MyModel)` then emits all 34
//! FMI 2.0 common and Co-Simulation functions with the exact names and types
//! of the `fmi-sys` (bindgen) bindings. Every entry point that takes an
//! instance goes through one guard (null check, state machine of FMI 2.0
//! §4.2.4, `catch_unwind`); the logger is always called with `"%s"`; there is
//! no global mutable state: everything lives in the instance.

// Code reachable from an exported FMI function must not panic on purpose:
// errors are values (statuses at the edge). Enforced by clippy in CI and by
// crates/fmi2-export/tests/no_panics.rs.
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
// Every unsafe operation in its own block, each with its `// SAFETY:` line.
#![deny(
    clippy::undocumented_unsafe_blocks,
    clippy::multiple_unsafe_ops_per_block
)]

pub mod ffi;
mod guard;
pub mod instance;
pub mod logger;
pub mod model;
pub mod snapshot;
pub mod state;
pub mod uri;
pub mod values;

pub use fmi_sys::fmi2 as sys;
pub use instance::{Experiment, FmiError, Instance, TIME_TOLERANCE, model_step};
pub use logger::{Category, Logger, Status};
pub use model::{FmuModel, ModelError, Setup, StepFailure, StepReport};
pub use state::{Func, Mode};
pub use values::Values;

/// Define `GUID` and `MODEL_DESCRIPTION` in an FMU crate from the files its
/// `build.rs` wrote (`model_description::build::build_fmu`).
#[macro_export]
macro_rules! generated_description {
    () => {
        /// The GUID `build.rs` computed from the generated modelDescription.xml.
        pub const GUID: &str = include_str!(concat!(env!("OUT_DIR"), "/guid.txt"));

        /// The generated modelDescription.xml (as packaged into the FMU).
        pub const MODEL_DESCRIPTION: &str =
            include_str!(concat!(env!("OUT_DIR"), "/modelDescription.xml"));
    };
}

/// Export the FMI 2.0 Co-Simulation API for the model type `$model`.
///
/// Emits one `#[unsafe(no_mangle)] pub unsafe extern "C" fn fmi2…` per
/// function, each a one-line call into [`ffi`], and checks at compile time
/// that each has exactly the type of the bindgen binding
/// (`fmi2DoStepTYPE`, …).
#[macro_export]
macro_rules! export_fmi2 {
    ($model:ty) => {
        $crate::export_fmi2!(@fns $model;
            fmi2SetDebugLogging => set_debug_logging(c: $crate::sys::fmi2Component, on: $crate::sys::fmi2Boolean, n: usize, categories: *const $crate::sys::fmi2String) -> $crate::sys::fmi2Status, fmi2SetDebugLoggingTYPE;
            fmi2SetupExperiment => setup_experiment(c: $crate::sys::fmi2Component, tolerance_defined: $crate::sys::fmi2Boolean, tolerance: $crate::sys::fmi2Real, start_time: $crate::sys::fmi2Real, stop_time_defined: $crate::sys::fmi2Boolean, stop_time: $crate::sys::fmi2Real) -> $crate::sys::fmi2Status, fmi2SetupExperimentTYPE;
            fmi2EnterInitializationMode => enter_initialization_mode(c: $crate::sys::fmi2Component) -> $crate::sys::fmi2Status, fmi2EnterInitializationModeTYPE;
            fmi2ExitInitializationMode => exit_initialization_mode(c: $crate::sys::fmi2Component) -> $crate::sys::fmi2Status, fmi2ExitInitializationModeTYPE;
            fmi2Terminate => terminate(c: $crate::sys::fmi2Component) -> $crate::sys::fmi2Status, fmi2TerminateTYPE;
            fmi2Reset => reset(c: $crate::sys::fmi2Component) -> $crate::sys::fmi2Status, fmi2ResetTYPE;
            fmi2GetReal => get_real(c: $crate::sys::fmi2Component, vr: *const $crate::sys::fmi2ValueReference, nvr: usize, value: *mut $crate::sys::fmi2Real) -> $crate::sys::fmi2Status, fmi2GetRealTYPE;
            fmi2GetInteger => get_integer(c: $crate::sys::fmi2Component, vr: *const $crate::sys::fmi2ValueReference, nvr: usize, value: *mut $crate::sys::fmi2Integer) -> $crate::sys::fmi2Status, fmi2GetIntegerTYPE;
            fmi2GetBoolean => get_boolean(c: $crate::sys::fmi2Component, vr: *const $crate::sys::fmi2ValueReference, nvr: usize, value: *mut $crate::sys::fmi2Boolean) -> $crate::sys::fmi2Status, fmi2GetBooleanTYPE;
            fmi2GetString => get_string(c: $crate::sys::fmi2Component, vr: *const $crate::sys::fmi2ValueReference, nvr: usize, value: *mut $crate::sys::fmi2String) -> $crate::sys::fmi2Status, fmi2GetStringTYPE;
            fmi2SetReal => set_real(c: $crate::sys::fmi2Component, vr: *const $crate::sys::fmi2ValueReference, nvr: usize, value: *const $crate::sys::fmi2Real) -> $crate::sys::fmi2Status, fmi2SetRealTYPE;
            fmi2SetInteger => set_integer(c: $crate::sys::fmi2Component, vr: *const $crate::sys::fmi2ValueReference, nvr: usize, value: *const $crate::sys::fmi2Integer) -> $crate::sys::fmi2Status, fmi2SetIntegerTYPE;
            fmi2SetBoolean => set_boolean(c: $crate::sys::fmi2Component, vr: *const $crate::sys::fmi2ValueReference, nvr: usize, value: *const $crate::sys::fmi2Boolean) -> $crate::sys::fmi2Status, fmi2SetBooleanTYPE;
            fmi2SetString => set_string(c: $crate::sys::fmi2Component, vr: *const $crate::sys::fmi2ValueReference, nvr: usize, value: *const $crate::sys::fmi2String) -> $crate::sys::fmi2Status, fmi2SetStringTYPE;
            fmi2GetFMUstate => get_fmu_state(c: $crate::sys::fmi2Component, state: *mut $crate::sys::fmi2FMUstate) -> $crate::sys::fmi2Status, fmi2GetFMUstateTYPE;
            fmi2SetFMUstate => set_fmu_state(c: $crate::sys::fmi2Component, state: $crate::sys::fmi2FMUstate) -> $crate::sys::fmi2Status, fmi2SetFMUstateTYPE;
            fmi2FreeFMUstate => free_fmu_state(c: $crate::sys::fmi2Component, state: *mut $crate::sys::fmi2FMUstate) -> $crate::sys::fmi2Status, fmi2FreeFMUstateTYPE;
            fmi2SerializedFMUstateSize => serialized_fmu_state_size(c: $crate::sys::fmi2Component, state: $crate::sys::fmi2FMUstate, size: *mut usize) -> $crate::sys::fmi2Status, fmi2SerializedFMUstateSizeTYPE;
            fmi2SerializeFMUstate => serialize_fmu_state(c: $crate::sys::fmi2Component, state: $crate::sys::fmi2FMUstate, bytes: *mut $crate::sys::fmi2Byte, size: usize) -> $crate::sys::fmi2Status, fmi2SerializeFMUstateTYPE;
            fmi2DeSerializeFMUstate => deserialize_fmu_state(c: $crate::sys::fmi2Component, bytes: *const $crate::sys::fmi2Byte, size: usize, state: *mut $crate::sys::fmi2FMUstate) -> $crate::sys::fmi2Status, fmi2DeSerializeFMUstateTYPE;
            fmi2GetDirectionalDerivative => get_directional_derivative(c: $crate::sys::fmi2Component, unknown: *const $crate::sys::fmi2ValueReference, n_unknown: usize, known: *const $crate::sys::fmi2ValueReference, n_known: usize, dv_known: *const $crate::sys::fmi2Real, dv_unknown: *mut $crate::sys::fmi2Real) -> $crate::sys::fmi2Status, fmi2GetDirectionalDerivativeTYPE;
            fmi2SetRealInputDerivatives => set_real_input_derivatives(c: $crate::sys::fmi2Component, vr: *const $crate::sys::fmi2ValueReference, nvr: usize, order: *const $crate::sys::fmi2Integer, value: *const $crate::sys::fmi2Real) -> $crate::sys::fmi2Status, fmi2SetRealInputDerivativesTYPE;
            fmi2GetRealOutputDerivatives => get_real_output_derivatives(c: $crate::sys::fmi2Component, vr: *const $crate::sys::fmi2ValueReference, nvr: usize, order: *const $crate::sys::fmi2Integer, value: *mut $crate::sys::fmi2Real) -> $crate::sys::fmi2Status, fmi2GetRealOutputDerivativesTYPE;
            fmi2DoStep => do_step(c: $crate::sys::fmi2Component, current_communication_point: $crate::sys::fmi2Real, communication_step_size: $crate::sys::fmi2Real, no_set_fmu_state_prior: $crate::sys::fmi2Boolean) -> $crate::sys::fmi2Status, fmi2DoStepTYPE;
            fmi2CancelStep => cancel_step(c: $crate::sys::fmi2Component) -> $crate::sys::fmi2Status, fmi2CancelStepTYPE;
            fmi2GetStatus => get_status(c: $crate::sys::fmi2Component, kind: $crate::sys::fmi2StatusKind, value: *mut $crate::sys::fmi2Status) -> $crate::sys::fmi2Status, fmi2GetStatusTYPE;
            fmi2GetRealStatus => get_real_status(c: $crate::sys::fmi2Component, kind: $crate::sys::fmi2StatusKind, value: *mut $crate::sys::fmi2Real) -> $crate::sys::fmi2Status, fmi2GetRealStatusTYPE;
            fmi2GetIntegerStatus => get_integer_status(c: $crate::sys::fmi2Component, kind: $crate::sys::fmi2StatusKind, value: *mut $crate::sys::fmi2Integer) -> $crate::sys::fmi2Status, fmi2GetIntegerStatusTYPE;
            fmi2GetBooleanStatus => get_boolean_status(c: $crate::sys::fmi2Component, kind: $crate::sys::fmi2StatusKind, value: *mut $crate::sys::fmi2Boolean) -> $crate::sys::fmi2Status, fmi2GetBooleanStatusTYPE;
            fmi2GetStringStatus => get_string_status(c: $crate::sys::fmi2Component, kind: $crate::sys::fmi2StatusKind, value: *mut $crate::sys::fmi2String) -> $crate::sys::fmi2Status, fmi2GetStringStatusTYPE;
        );

        /// FMI 2.0 `fmi2GetTypesPlatform`.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2GetTypesPlatform() -> *const ::std::ffi::c_char {
            $crate::ffi::types_platform()
        }
        const _: $crate::sys::fmi2GetTypesPlatformTYPE = Some(fmi2GetTypesPlatform);

        /// FMI 2.0 `fmi2GetVersion`.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2GetVersion() -> *const ::std::ffi::c_char {
            $crate::ffi::version()
        }
        const _: $crate::sys::fmi2GetVersionTYPE = Some(fmi2GetVersion);

        /// FMI 2.0 `fmi2Instantiate`.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2Instantiate(
            instance_name: $crate::sys::fmi2String,
            fmu_type: $crate::sys::fmi2Type,
            fmu_guid: $crate::sys::fmi2String,
            resource_location: $crate::sys::fmi2String,
            functions: *const $crate::sys::fmi2CallbackFunctions,
            visible: $crate::sys::fmi2Boolean,
            logging_on: $crate::sys::fmi2Boolean,
        ) -> $crate::sys::fmi2Component {
            // SAFETY: the host calls with the FMI 2.0 argument contract.
            unsafe {
                $crate::ffi::instantiate::<$model>(
                    instance_name, fmu_type, fmu_guid, resource_location, functions, visible,
                    logging_on,
                )
            }
        }
        const _: $crate::sys::fmi2InstantiateTYPE = Some(fmi2Instantiate);

        /// FMI 2.0 `fmi2FreeInstance`.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2FreeInstance(c: $crate::sys::fmi2Component) {
            // SAFETY: the host calls with the FMI 2.0 argument contract.
            unsafe { $crate::ffi::free_instance::<$model>(c) }
        }
        const _: $crate::sys::fmi2FreeInstanceTYPE = Some(fmi2FreeInstance);
    };
    (@fns $model:ty; $( $cname:ident => $rust:ident ( $($arg:ident : $ty:ty),* ) -> $ret:ty, $check:ident; )* ) => {
        $(
            #[doc = concat!("FMI 2.0 `", stringify!($cname), "`.")]
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn $cname($($arg: $ty),*) -> $ret {
                // SAFETY: the host calls with the FMI 2.0 argument contract.
                unsafe { $crate::ffi::$rust::<$model>($($arg),*) }
            }
            const _: $crate::sys::$check = Some($cname);
        )*
    };
}
