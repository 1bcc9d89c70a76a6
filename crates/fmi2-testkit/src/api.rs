//! The FMI 2.0 API of one FMU as a table of function pointers (with the
//! bindgen types), plus a small safe wrapper for tests.

use std::ffi::{CString, c_char};

use crate::{Host, sys};

/// Every FMI 2.0 Co-Simulation function of one FMU.
#[allow(missing_docs)]
pub struct Api {
    pub get_types_platform: sys::fmi2GetTypesPlatformTYPE,
    pub get_version: sys::fmi2GetVersionTYPE,
    pub set_debug_logging: sys::fmi2SetDebugLoggingTYPE,
    pub instantiate: sys::fmi2InstantiateTYPE,
    pub free_instance: sys::fmi2FreeInstanceTYPE,
    pub setup_experiment: sys::fmi2SetupExperimentTYPE,
    pub enter_initialization_mode: sys::fmi2EnterInitializationModeTYPE,
    pub exit_initialization_mode: sys::fmi2ExitInitializationModeTYPE,
    pub terminate: sys::fmi2TerminateTYPE,
    pub reset: sys::fmi2ResetTYPE,
    pub get_real: sys::fmi2GetRealTYPE,
    pub get_integer: sys::fmi2GetIntegerTYPE,
    pub get_boolean: sys::fmi2GetBooleanTYPE,
    pub get_string: sys::fmi2GetStringTYPE,
    pub set_real: sys::fmi2SetRealTYPE,
    pub set_integer: sys::fmi2SetIntegerTYPE,
    pub set_boolean: sys::fmi2SetBooleanTYPE,
    pub set_string: sys::fmi2SetStringTYPE,
    pub get_fmu_state: sys::fmi2GetFMUstateTYPE,
    pub set_fmu_state: sys::fmi2SetFMUstateTYPE,
    pub free_fmu_state: sys::fmi2FreeFMUstateTYPE,
    pub serialized_fmu_state_size: sys::fmi2SerializedFMUstateSizeTYPE,
    pub serialize_fmu_state: sys::fmi2SerializeFMUstateTYPE,
    pub deserialize_fmu_state: sys::fmi2DeSerializeFMUstateTYPE,
    pub get_directional_derivative: sys::fmi2GetDirectionalDerivativeTYPE,
    pub set_real_input_derivatives: sys::fmi2SetRealInputDerivativesTYPE,
    pub get_real_output_derivatives: sys::fmi2GetRealOutputDerivativesTYPE,
    pub do_step: sys::fmi2DoStepTYPE,
    pub cancel_step: sys::fmi2CancelStepTYPE,
    pub get_status: sys::fmi2GetStatusTYPE,
    pub get_real_status: sys::fmi2GetRealStatusTYPE,
    pub get_integer_status: sys::fmi2GetIntegerStatusTYPE,
    pub get_boolean_status: sys::fmi2GetBooleanStatusTYPE,
    pub get_string_status: sys::fmi2GetStringStatusTYPE,
}

/// Build an [`Api`] from the exported functions of an FMU crate linked as
/// an rlib, e.g. `fmi2_testkit::api!(auv_plant)`.
#[macro_export]
macro_rules! api {
    ($k:ident) => {
        $crate::Api {
            get_types_platform: Some($k::fmi2GetTypesPlatform),
            get_version: Some($k::fmi2GetVersion),
            set_debug_logging: Some($k::fmi2SetDebugLogging),
            instantiate: Some($k::fmi2Instantiate),
            free_instance: Some($k::fmi2FreeInstance),
            setup_experiment: Some($k::fmi2SetupExperiment),
            enter_initialization_mode: Some($k::fmi2EnterInitializationMode),
            exit_initialization_mode: Some($k::fmi2ExitInitializationMode),
            terminate: Some($k::fmi2Terminate),
            reset: Some($k::fmi2Reset),
            get_real: Some($k::fmi2GetReal),
            get_integer: Some($k::fmi2GetInteger),
            get_boolean: Some($k::fmi2GetBoolean),
            get_string: Some($k::fmi2GetString),
            set_real: Some($k::fmi2SetReal),
            set_integer: Some($k::fmi2SetInteger),
            set_boolean: Some($k::fmi2SetBoolean),
            set_string: Some($k::fmi2SetString),
            get_fmu_state: Some($k::fmi2GetFMUstate),
            set_fmu_state: Some($k::fmi2SetFMUstate),
            free_fmu_state: Some($k::fmi2FreeFMUstate),
            serialized_fmu_state_size: Some($k::fmi2SerializedFMUstateSize),
            serialize_fmu_state: Some($k::fmi2SerializeFMUstate),
            deserialize_fmu_state: Some($k::fmi2DeSerializeFMUstate),
            get_directional_derivative: Some($k::fmi2GetDirectionalDerivative),
            set_real_input_derivatives: Some($k::fmi2SetRealInputDerivatives),
            get_real_output_derivatives: Some($k::fmi2GetRealOutputDerivatives),
            do_step: Some($k::fmi2DoStep),
            cancel_step: Some($k::fmi2CancelStep),
            get_status: Some($k::fmi2GetStatus),
            get_real_status: Some($k::fmi2GetRealStatus),
            get_integer_status: Some($k::fmi2GetIntegerStatus),
            get_boolean_status: Some($k::fmi2GetBooleanStatus),
            get_string_status: Some($k::fmi2GetStringStatus),
        }
    };
}

/// fmi2OK
pub const OK: u32 = sys::fmi2Status_fmi2OK;
/// fmi2Warning
pub const WARNING: u32 = sys::fmi2Status_fmi2Warning;
/// fmi2Discard
pub const DISCARD: u32 = sys::fmi2Status_fmi2Discard;
/// fmi2Error
pub const ERROR: u32 = sys::fmi2Status_fmi2Error;

/// A live instance; freed on drop.
pub struct Instance<'a> {
    /// The API.
    pub api: &'a Api,
    /// The component pointer.
    pub c: sys::fmi2Component,
}

fn f<T>(x: Option<T>) -> T {
    x.expect("every FMI function is exported")
}

impl<'a> Instance<'a> {
    /// `fmi2Instantiate` with explicit arguments; `None` if it returned NULL.
    pub fn instantiate_with(
        api: &'a Api,
        name: Option<&str>,
        fmu_type: u32,
        guid: Option<&str>,
        resources: Option<&str>,
        callbacks: Option<&sys::fmi2CallbackFunctions>,
        logging_on: bool,
    ) -> Option<Instance<'a>> {
        let name = name.map(|s| CString::new(s).expect("no NUL"));
        let guid = guid.map(|s| CString::new(s).expect("no NUL"));
        let res = resources.map(|s| CString::new(s).expect("no NUL"));
        let ptr = |s: &Option<CString>| s.as_ref().map_or(std::ptr::null(), |c| c.as_ptr());
        // SAFETY: valid strings or NULL, callbacks valid or NULL.
        let c = unsafe {
            f(api.instantiate)(
                ptr(&name),
                fmu_type,
                ptr(&guid),
                ptr(&res),
                callbacks.map_or(std::ptr::null(), |cb| cb as *const _),
                0,
                i32::from(logging_on),
            )
        };
        (!c.is_null()).then_some(Instance { api, c })
    }

    /// `fmi2Instantiate` with raw byte strings (a NUL is appended to each;
    /// `None` passes NULL), for names and URIs that are not UTF-8.
    pub fn instantiate_bytes(
        api: &'a Api,
        name: Option<&[u8]>,
        guid: Option<&[u8]>,
        resources: Option<&[u8]>,
        callbacks: &sys::fmi2CallbackFunctions,
    ) -> Option<Instance<'a>> {
        let own = |b: Option<&[u8]>| b.map(|b| [b, &[0u8]].concat());
        let (name, guid, res) = (own(name), own(guid), own(resources));
        let ptr = |b: &Option<Vec<u8>>| b.as_ref().map_or(std::ptr::null(), |v| v.as_ptr().cast());
        // SAFETY: NUL-terminated byte strings or NULL, valid callbacks.
        let c = unsafe {
            f(api.instantiate)(
                ptr(&name),
                sys::fmi2Type_fmi2CoSimulation,
                ptr(&guid),
                ptr(&res),
                callbacks,
                0,
                1,
            )
        };
        (!c.is_null()).then_some(Instance { api, c })
    }

    /// A Co-Simulation instance with the right GUID, logging on.
    pub fn new(api: &'a Api, host: &Host, name: &str, guid: &str) -> Instance<'a> {
        Self::instantiate_with(
            api,
            Some(name),
            sys::fmi2Type_fmi2CoSimulation,
            Some(guid),
            Some("file:///tmp/resources"),
            Some(&host.callbacks()),
            true,
        )
        .expect("instantiate succeeds")
    }

    /// Setup (start 0, no stop), enter and exit initialisation; panics unless all OK.
    pub fn initialize(&self) {
        assert_eq!(self.setup(0.0, None), OK);
        assert_eq!(self.enter_init(), OK);
        assert_eq!(self.exit_init(), OK);
    }

    /// `fmi2SetupExperiment`.
    pub fn setup(&self, start: f64, stop: Option<f64>) -> u32 {
        // SAFETY: live instance.
        unsafe {
            f(self.api.setup_experiment)(
                self.c,
                0,
                0.0,
                start,
                i32::from(stop.is_some()),
                stop.unwrap_or(0.0),
            )
        }
    }

    /// `fmi2EnterInitializationMode`.
    pub fn enter_init(&self) -> u32 {
        // SAFETY: live instance.
        unsafe { f(self.api.enter_initialization_mode)(self.c) }
    }

    /// `fmi2ExitInitializationMode`.
    pub fn exit_init(&self) -> u32 {
        // SAFETY: live instance.
        unsafe { f(self.api.exit_initialization_mode)(self.c) }
    }

    /// `fmi2Terminate`.
    pub fn terminate(&self) -> u32 {
        // SAFETY: live instance.
        unsafe { f(self.api.terminate)(self.c) }
    }

    /// `fmi2Reset`.
    pub fn reset(&self) -> u32 {
        // SAFETY: live instance.
        unsafe { f(self.api.reset)(self.c) }
    }

    /// `fmi2DoStep`.
    pub fn do_step(&self, t: f64, h: f64) -> u32 {
        // SAFETY: live instance.
        unsafe { f(self.api.do_step)(self.c, t, h, 1) }
    }

    /// `fmi2SetReal`.
    pub fn set_real(&self, vrs: &[u32], values: &[f64]) -> u32 {
        assert_eq!(vrs.len(), values.len());
        // SAFETY: arrays of equal length.
        unsafe { f(self.api.set_real)(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr()) }
    }

    /// `fmi2GetReal`.
    pub fn get_real(&self, vrs: &[u32]) -> (u32, Vec<f64>) {
        let mut out = vec![f64::NAN; vrs.len()];
        // SAFETY: arrays of equal length.
        let s = unsafe { f(self.api.get_real)(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) };
        (s, out)
    }

    /// `fmi2GetReal` into `out` (as long as `vrs`), without allocating.
    pub fn get_real_into(&self, vrs: &[u32], out: &mut [f64]) -> u32 {
        assert_eq!(vrs.len(), out.len());
        // SAFETY: arrays of equal length.
        unsafe { f(self.api.get_real)(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) }
    }

    /// `fmi2GetInteger` into `out` (as long as `vrs`).
    pub fn get_integer_into(&self, vrs: &[u32], out: &mut [i32]) -> u32 {
        assert_eq!(vrs.len(), out.len());
        // SAFETY: arrays of equal length.
        unsafe { f(self.api.get_integer)(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) }
    }

    /// `fmi2GetBoolean` into `out` (as long as `vrs`).
    pub fn get_boolean_into(&self, vrs: &[u32], out: &mut [i32]) -> u32 {
        assert_eq!(vrs.len(), out.len());
        // SAFETY: arrays of equal length.
        unsafe { f(self.api.get_boolean)(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) }
    }

    /// `fmi2SetInteger`.
    pub fn set_integer(&self, vrs: &[u32], values: &[i32]) -> u32 {
        // SAFETY: arrays of equal length.
        unsafe { f(self.api.set_integer)(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr()) }
    }

    /// `fmi2GetInteger`.
    pub fn get_integer(&self, vrs: &[u32]) -> (u32, Vec<i32>) {
        let mut out = vec![i32::MIN; vrs.len()];
        // SAFETY: arrays of equal length.
        let s =
            unsafe { f(self.api.get_integer)(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) };
        (s, out)
    }

    /// `fmi2SetBoolean`.
    pub fn set_boolean(&self, vrs: &[u32], values: &[i32]) -> u32 {
        // SAFETY: arrays of equal length.
        unsafe { f(self.api.set_boolean)(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr()) }
    }

    /// `fmi2GetBoolean`.
    pub fn get_boolean(&self, vrs: &[u32]) -> (u32, Vec<i32>) {
        let mut out = vec![-7; vrs.len()];
        // SAFETY: arrays of equal length.
        let s =
            unsafe { f(self.api.get_boolean)(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) };
        (s, out)
    }

    /// `fmi2SetString` (the strings must hold no NUL).
    pub fn set_string(&self, vrs: &[u32], values: &[&str]) -> u32 {
        assert_eq!(vrs.len(), values.len());
        let owned: Vec<CString> = values
            .iter()
            .map(|v| CString::new(*v).expect("no NUL"))
            .collect();
        let pointers: Vec<*const c_char> = owned.iter().map(|c| c.as_ptr()).collect();
        // SAFETY: arrays of equal length; the strings live until the return.
        unsafe { f(self.api.set_string)(self.c, vrs.as_ptr(), vrs.len(), pointers.as_ptr()) }
    }

    /// `fmi2GetString`, the values copied at once (they are the FMU's until
    /// the next call).
    pub fn get_string(&self, vrs: &[u32]) -> (u32, Vec<Option<String>>) {
        let mut out: Vec<*const c_char> = vec![std::ptr::null(); vrs.len()];
        // SAFETY: arrays of equal length.
        let s =
            unsafe { f(self.api.get_string)(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) };
        let texts = out
            .iter()
            .map(|&p| {
                // SAFETY: NULL or a NUL-terminated string the FMU keeps
                // until the next call on the instance.
                (!p.is_null()).then(|| {
                    unsafe { std::ffi::CStr::from_ptr(p) }
                        .to_string_lossy()
                        .into_owned()
                })
            })
            .collect();
        (s, texts)
    }

    /// `fmi2SetDebugLogging`.
    pub fn set_debug_logging(&self, on: bool, categories: &[&str]) -> u32 {
        let owned: Vec<CString> = categories
            .iter()
            .map(|c| CString::new(*c).expect("no NUL"))
            .collect();
        let ptrs: Vec<*const c_char> = owned.iter().map(|c| c.as_ptr()).collect();
        // SAFETY: `ptrs` holds `owned.len()` valid strings.
        unsafe { f(self.api.set_debug_logging)(self.c, i32::from(on), ptrs.len(), ptrs.as_ptr()) }
    }

    /// `fmi2GetRealStatus(fmi2LastSuccessfulTime)`.
    pub fn last_successful_time(&self) -> (u32, f64) {
        let mut t = f64::NAN;
        // SAFETY: valid out pointer.
        let s = unsafe {
            f(self.api.get_real_status)(self.c, sys::fmi2StatusKind_fmi2LastSuccessfulTime, &mut t)
        };
        (s, t)
    }

    /// `fmi2GetBooleanStatus(fmi2Terminated)`.
    pub fn terminated(&self) -> (u32, i32) {
        let mut b = -7;
        // SAFETY: valid out pointer.
        let s = unsafe {
            f(self.api.get_boolean_status)(self.c, sys::fmi2StatusKind_fmi2Terminated, &mut b)
        };
        (s, b)
    }
}

/// An FMU state handle of an instance (freed by [`Instance::free_state`]).
pub type State = sys::fmi2FMUstate;

// The test host passes handles through unchecked on purpose: validating a
// NULL, freed or foreign handle is the FMU's job, and the tests check it.
#[allow(clippy::not_unsafe_ptr_arg_deref)]
impl Instance<'_> {
    /// `fmi2GetFMUstate` into a new handle.
    pub fn get_state(&self) -> (u32, State) {
        let mut s: State = std::ptr::null_mut();
        // SAFETY: valid out pointer.
        let r = unsafe { f(self.api.get_fmu_state)(self.c, &mut s) };
        (r, s)
    }

    /// `fmi2GetFMUstate` into an existing handle.
    pub fn get_state_into(&self, s: &mut State) -> u32 {
        // SAFETY: valid out pointer holding a handle of this FMU.
        unsafe { f(self.api.get_fmu_state)(self.c, s) }
    }

    /// `fmi2SetFMUstate`.
    pub fn set_state(&self, s: State) -> u32 {
        // SAFETY: a handle of this FMU (or NULL, which must be refused).
        unsafe { f(self.api.set_fmu_state)(self.c, s) }
    }

    /// `fmi2FreeFMUstate`; sets `*s` to NULL.
    pub fn free_state(&self, s: &mut State) -> u32 {
        // SAFETY: valid pointer to a handle or NULL.
        unsafe { f(self.api.free_fmu_state)(self.c, s) }
    }

    /// `fmi2SerializedFMUstateSize` then `fmi2SerializeFMUstate`.
    pub fn serialize(&self, s: State) -> (u32, Vec<u8>) {
        let mut size = 0usize;
        // SAFETY: valid out pointer.
        let r = unsafe { f(self.api.serialized_fmu_state_size)(self.c, s, &mut size) };
        if r != OK {
            return (r, Vec::new());
        }
        let mut buf = vec![0u8; size];
        // SAFETY: buffer of `size` bytes.
        let r = unsafe {
            f(self.api.serialize_fmu_state)(self.c, s, buf.as_mut_ptr() as *mut sys::fmi2Byte, size)
        };
        (r, buf)
    }

    /// `fmi2DeSerializeFMUstate` into a new handle.
    pub fn deserialize(&self, bytes: &[u8]) -> (u32, State) {
        let mut s: State = std::ptr::null_mut();
        // SAFETY: `bytes.len()` readable bytes, valid out pointer.
        let r = unsafe {
            f(self.api.deserialize_fmu_state)(
                self.c,
                bytes.as_ptr() as *const sys::fmi2Byte,
                bytes.len(),
                &mut s,
            )
        };
        (r, s)
    }
}

impl Drop for Instance<'_> {
    fn drop(&mut self) {
        // SAFETY: the instance is live and freed once.
        unsafe { f(self.api.free_instance)(self.c) }
    }
}
