//! The C boundary: one generic function per FMI 2.0 entry point. The
//! [`crate::export_fmi2!`] macro emits the `#[unsafe(no_mangle)] extern "C"` shims
//! that call these for a concrete model. Raw pointers are turned into
//! slices and strings here (NULL with n > 0 is an error, n = 0 never touches
//! the pointer); everything else happens in [`Instance`].

use std::ffi::{CStr, c_char};
use std::panic::{AssertUnwindSafe, catch_unwind};

use fmi_sys::fmi2 as sys;

use crate::guard::{guard, instance_mut};
use crate::instance::{FmiError, Instance};
use crate::logger::{Logger, Status};
use crate::model::FmuModel;
use crate::snapshot::{Snapshot, StateHandle, decode, encode, handle_magic};
use crate::state::Func;
use crate::uri::resource_directory;

/// `fmi2TypesPlatform` ("default").
pub fn types_platform() -> *const c_char {
    sys::fmi2TypesPlatform.as_ptr() as *const c_char
}

/// `fmi2Version` ("2.0").
pub fn version() -> *const c_char {
    sys::fmi2Version.as_ptr() as *const c_char
}

/// An input array of `n` elements.
///
/// # Safety
/// If non-null, `ptr` must point to `n` readable elements.
#[inline]
unsafe fn input<'a, T>(ptr: *const T, n: usize, what: &str) -> Result<&'a [T], FmiError> {
    if n == 0 {
        return Ok(&[]);
    }
    check_array(ptr, n, what)?;
    // SAFETY: non-null, aligned, size checked; the caller provides n elements.
    Ok(unsafe { std::slice::from_raw_parts(ptr, n) })
}

/// An output array of `n` elements.
///
/// # Safety
/// If non-null, `ptr` must point to `n` writable elements.
#[inline]
unsafe fn output<'a, T>(ptr: *mut T, n: usize, what: &str) -> Result<&'a mut [T], FmiError> {
    if n == 0 {
        return Ok(&mut []);
    }
    check_array(ptr, n, what)?;
    // SAFETY: as for `input`.
    Ok(unsafe { std::slice::from_raw_parts_mut(ptr, n) })
}

#[inline]
fn check_array<T>(ptr: *const T, n: usize, what: &str) -> Result<(), FmiError> {
    let too_large = n
        .checked_mul(size_of::<T>())
        .is_none_or(|b| b > isize::MAX as usize);
    if ptr.is_null() || too_large || !ptr.is_aligned() {
        return Err(bad_array(ptr.is_null(), too_large, n, what));
    }
    Ok(())
}

/// The message for an array [`check_array`] refuses (out of the hot path).
#[cold]
#[inline(never)]
fn bad_array(null: bool, too_large: bool, n: usize, what: &str) -> FmiError {
    FmiError::error(if null {
        format!("{what} is NULL but its length is {n}")
    } else if too_large {
        format!("{what}: length {n} is too large")
    } else {
        format!("{what} is not aligned")
    })
}

/// A scalar output pointer.
///
/// # Safety
/// If non-null and aligned, `ptr` must point to a writable `T` that nothing
/// else accesses for `'a`.
unsafe fn out_ptr<'a, T>(ptr: *mut T, what: &str) -> Result<&'a mut T, FmiError> {
    if ptr.is_null() || !ptr.is_aligned() {
        return Err(FmiError::error(format!("{what} is NULL or misaligned")));
    }
    // SAFETY: non-null and aligned; the caller provides a writable T.
    Ok(unsafe { &mut *ptr })
}

/// A C string argument, if non-null.
///
/// # Safety
/// If non-null, `p` must be a NUL-terminated string.
unsafe fn c_str<'a>(p: sys::fmi2String) -> Option<&'a CStr> {
    // SAFETY: per contract.
    (!p.is_null()).then(|| unsafe { CStr::from_ptr(p) })
}

/// `fmi2Instantiate`.
///
/// # Safety
/// Arguments as in FMI 2.0 §2.1.5: strings NULL or NUL-terminated,
/// `functions` NULL or a valid `fmi2CallbackFunctions`.
pub unsafe fn instantiate<M: FmuModel>(
    instance_name: sys::fmi2String,
    fmu_type: sys::fmi2Type,
    fmu_guid: sys::fmi2String,
    resource_location: sys::fmi2String,
    functions: *const sys::fmi2CallbackFunctions,
    _visible: sys::fmi2Boolean,
    logging_on: sys::fmi2Boolean,
) -> sys::fmi2Component {
    let outcome = catch_unwind(AssertUnwindSafe(|| {
        if functions.is_null() || !functions.is_aligned() {
            return std::ptr::null_mut();
        }
        // SAFETY: non-null, aligned; copied because the host's struct is only
        // valid during this call.
        let callbacks = unsafe { *functions };
        // SAFETY: per contract.
        let name = unsafe { c_str(instance_name) };
        let owned_name = name.map_or_else(|| c"<NULL>".to_owned(), CStr::to_owned);
        let logger = Logger::new(
            callbacks.logger,
            callbacks.componentEnvironment,
            owned_name.clone(),
            logging_on != 0,
        );
        let fail = |message: String| {
            logger.status(Status::Error, &format!("fmi2Instantiate: {message}"));
            std::ptr::null_mut()
        };
        if name.is_none_or(|n| n.to_bytes().iter().all(u8::is_ascii_whitespace)) {
            return fail("instanceName must be a non-empty string".into());
        }
        #[cfg(feature = "fault-injection")]
        if owned_name.as_c_str() == c"panic@fmi2Instantiate" {
            #[allow(clippy::panic)] // test-only fault injection
            {
                panic!("injected panic in fmi2Instantiate");
            }
        }
        if fmu_type != sys::fmi2Type_fmi2CoSimulation {
            return fail(format!(
                "fmuType = {} requested, but {} supports only fmi2CoSimulation (1)",
                // fmi2Type is a C enum (an int): show what the host passed.
                fmu_type as i32,
                M::INFO.model_identifier
            ));
        }
        // SAFETY: per contract.
        match unsafe { c_str(fmu_guid) } {
            None => return fail("fmuGUID is NULL".into()),
            Some(g) if g.to_bytes() != M::GUID.as_bytes() => {
                return fail(format!(
                    "fmuGUID '{}' does not match this binary's GUID '{}' (modelDescription.xml \
                     and binary come from different builds)",
                    g.to_string_lossy(),
                    M::GUID
                ));
            }
            Some(_) => {}
        }
        // SAFETY: per contract.
        let resource_dir = match unsafe { c_str(resource_location) } {
            None => None,
            Some(loc) if loc.is_empty() => None,
            Some(loc) => {
                let parsed = match loc.to_str() {
                    Ok(text) => resource_directory(text).map_err(|e| e.to_string()),
                    Err(_) => Err(format!(
                        "'{}' is not UTF-8",
                        loc.to_string_lossy().escape_debug()
                    )),
                };
                match parsed {
                    Ok(dir) => Some(dir),
                    Err(e) => {
                        logger.status(
                            Status::Warning,
                            &format!(
                                "fmi2Instantiate: fmuResourceLocation ignored: {e} (this FMU \
                                 needs no resources)"
                            ),
                        );
                        None
                    }
                }
            }
        };
        logger.event(&format!(
            "fmi2Instantiate: {} instance '{}' created",
            M::INFO.model_identifier,
            owned_name.to_string_lossy()
        ));
        let instance = Box::new(Instance::<M>::new(logger, resource_dir));
        Box::into_raw(instance) as sys::fmi2Component
    }));
    outcome.unwrap_or(std::ptr::null_mut())
}

/// `fmi2FreeInstance`: NULL is a no-op; any state is accepted.
///
/// # Safety
/// `c` is NULL or a live instance of this FMU.
pub unsafe fn free_instance<M: FmuModel>(c: sys::fmi2Component) {
    // SAFETY: forwarded contract.
    let Some(inst) = (unsafe { instance_mut::<M>(c) }) else {
        return;
    };
    inst.logger.event("fmi2FreeInstance: instance freed");
    inst.magic = 0;
    // SAFETY: `c` came from Box::into_raw in instantiate; ownership returns
    // here exactly once (the magic is cleared above).
    let owned = unsafe { Box::from_raw(c as *mut Instance<M>) };
    let _ = catch_unwind(AssertUnwindSafe(move || {
        #[cfg(feature = "fault-injection")]
        if owned.inject_panic_in == Some(Func::FreeInstance) {
            #[allow(clippy::panic)] // test-only fault injection
            {
                panic!("injected panic in fmi2FreeInstance");
            }
        }
        drop(owned);
    }));
}

/// `fmi2SetDebugLogging`.
///
/// # Safety
/// `categories` is NULL or points to `n` strings.
pub unsafe fn set_debug_logging<M: FmuModel>(
    c: sys::fmi2Component,
    on: sys::fmi2Boolean,
    n: usize,
    categories: *const sys::fmi2String,
) -> sys::fmi2Status {
    let body = |inst: &mut Instance<M>| {
        // SAFETY: the caller provides that many readable elements or NULL (checked).
        let raw = unsafe { input(categories, n, "categories") }?;
        // No allocation sized by the host's n before every entry is checked.
        let mut names = Vec::new();
        for (k, &p) in raw.iter().enumerate() {
            // SAFETY: the caller provides NULL or NUL-terminated strings.
            match unsafe { c_str(p) } {
                Some(s) => names.push(s),
                None => return Err(FmiError::error(format!("categories[{k}] is NULL"))),
            }
        }
        inst.set_debug_logging(on != 0, &names)
    };
    // SAFETY: forwarded contract: `c` is NULL or a live instance of this FMU.
    unsafe { guard::<M>(c, Func::SetDebugLogging, body) }
}

/// `fmi2SetupExperiment`.
///
/// # Safety
/// `c` is NULL or a live instance.
pub unsafe fn setup_experiment<M: FmuModel>(
    c: sys::fmi2Component,
    tolerance_defined: sys::fmi2Boolean,
    tolerance: f64,
    start_time: f64,
    stop_time_defined: sys::fmi2Boolean,
    stop_time: f64,
) -> sys::fmi2Status {
    let body = |inst: &mut Instance<M>| {
        inst.setup_experiment(
            (tolerance_defined != 0).then_some(tolerance),
            start_time,
            (stop_time_defined != 0).then_some(stop_time),
        )
    };
    // SAFETY: forwarded contract: `c` is NULL or a live instance of this FMU.
    unsafe { guard::<M>(c, Func::SetupExperiment, body) }
}

macro_rules! simple_call {
    ($(#[$doc:meta])* $fn_name:ident, $func:ident, $method:ident) => {
        $(#[$doc])*
        ///
        /// # Safety
        /// `c` is NULL or a live instance.
        pub unsafe fn $fn_name<M: FmuModel>(c: sys::fmi2Component) -> sys::fmi2Status {
            // SAFETY: forwarded contract.
            unsafe { guard::<M>(c, Func::$func, |inst| inst.$method()) }
        }
    };
}

simple_call!(
    /// `fmi2EnterInitializationMode`.
    enter_initialization_mode, EnterInitializationMode, enter_initialization_mode);
simple_call!(
    /// `fmi2ExitInitializationMode`.
    exit_initialization_mode, ExitInitializationMode, exit_initialization_mode);
simple_call!(
    /// `fmi2Terminate`.
    terminate, Terminate, terminate);
simple_call!(
    /// `fmi2Reset`.
    reset, Reset, reset);

/// `fmi2GetReal`.
///
/// # Safety
/// Arrays NULL or of `nvr` elements.
pub unsafe fn get_real<M: FmuModel>(
    c: sys::fmi2Component,
    vr: *const sys::fmi2ValueReference,
    nvr: usize,
    value: *mut f64,
) -> sys::fmi2Status {
    let body = |inst: &mut Instance<M>| {
        // SAFETY: the caller provides that many readable elements or NULL (checked).
        let vrs = unsafe { input(vr, nvr, "vr") }?;
        // SAFETY: the caller provides that many writable elements or NULL (checked).
        let out = unsafe { output(value, nvr, "value") }?;
        inst.get_real(vrs, out)
    };
    // SAFETY: forwarded contract: `c` is NULL or a live instance of this FMU.
    unsafe { guard::<M>(c, Func::GetReal, body) }
}

/// `fmi2GetInteger`.
///
/// # Safety
/// Arrays NULL or of `nvr` elements.
pub unsafe fn get_integer<M: FmuModel>(
    c: sys::fmi2Component,
    vr: *const sys::fmi2ValueReference,
    nvr: usize,
    value: *mut sys::fmi2Integer,
) -> sys::fmi2Status {
    let body = |inst: &mut Instance<M>| {
        // SAFETY: the caller provides that many readable elements or NULL (checked).
        let vrs = unsafe { input(vr, nvr, "vr") }?;
        // SAFETY: the caller provides that many writable elements or NULL (checked).
        let out = unsafe { output(value, nvr, "value") }?;
        inst.get_integer(vrs, out)
    };
    // SAFETY: forwarded contract: `c` is NULL or a live instance of this FMU.
    unsafe { guard::<M>(c, Func::GetInteger, body) }
}

/// `fmi2GetBoolean`: writes 1 or 0.
///
/// # Safety
/// Arrays NULL or of `nvr` elements.
pub unsafe fn get_boolean<M: FmuModel>(
    c: sys::fmi2Component,
    vr: *const sys::fmi2ValueReference,
    nvr: usize,
    value: *mut sys::fmi2Boolean,
) -> sys::fmi2Status {
    let body = |inst: &mut Instance<M>| {
        // SAFETY: the caller provides that many readable elements or NULL (checked).
        let vrs = unsafe { input(vr, nvr, "vr") }?;
        // SAFETY: the caller provides that many writable elements or NULL (checked).
        let out = unsafe { output(value, nvr, "value") }?;
        inst.get_boolean(vrs, out)
    };
    // SAFETY: forwarded contract: `c` is NULL or a live instance of this FMU.
    unsafe { guard::<M>(c, Func::GetBoolean, body) }
}

/// `fmi2GetString`.
///
/// # Safety
/// Arrays NULL or of `nvr` elements.
pub unsafe fn get_string<M: FmuModel>(
    c: sys::fmi2Component,
    vr: *const sys::fmi2ValueReference,
    nvr: usize,
    value: *mut sys::fmi2String,
) -> sys::fmi2Status {
    let body = |inst: &mut Instance<M>| {
        // SAFETY: the caller provides that many readable elements or NULL (checked).
        let vrs = unsafe { input(vr, nvr, "vr") }?;
        // SAFETY: the caller provides that many writable elements or NULL (checked).
        let out = unsafe { output(value, nvr, "value") }?;
        let status = inst.get_string(vrs)?;
        for (slot, text) in out.iter_mut().zip(inst.strings_out()) {
            *slot = text.as_ptr();
        }
        Ok(status)
    };
    // SAFETY: forwarded contract: `c` is NULL or a live instance of this FMU.
    unsafe { guard::<M>(c, Func::GetString, body) }
}

/// `fmi2SetReal`.
///
/// # Safety
/// Arrays NULL or of `nvr` elements.
pub unsafe fn set_real<M: FmuModel>(
    c: sys::fmi2Component,
    vr: *const sys::fmi2ValueReference,
    nvr: usize,
    value: *const f64,
) -> sys::fmi2Status {
    let body = |inst: &mut Instance<M>| {
        // SAFETY: the caller provides that many readable elements or NULL (checked).
        let vrs = unsafe { input(vr, nvr, "vr") }?;
        // SAFETY: the caller provides that many readable elements or NULL (checked).
        let values = unsafe { input(value, nvr, "value") }?;
        inst.set_real(vrs, values)
    };
    // SAFETY: forwarded contract: `c` is NULL or a live instance of this FMU.
    unsafe { guard::<M>(c, Func::SetReal, body) }
}

/// `fmi2SetInteger`.
///
/// # Safety
/// Arrays NULL or of `nvr` elements.
pub unsafe fn set_integer<M: FmuModel>(
    c: sys::fmi2Component,
    vr: *const sys::fmi2ValueReference,
    nvr: usize,
    value: *const sys::fmi2Integer,
) -> sys::fmi2Status {
    let body = |inst: &mut Instance<M>| {
        // SAFETY: the caller provides that many readable elements or NULL (checked).
        let vrs = unsafe { input(vr, nvr, "vr") }?;
        // SAFETY: the caller provides that many readable elements or NULL (checked).
        let values = unsafe { input(value, nvr, "value") }?;
        inst.set_integer(vrs, values)
    };
    // SAFETY: forwarded contract: `c` is NULL or a live instance of this FMU.
    unsafe { guard::<M>(c, Func::SetInteger, body) }
}

/// `fmi2SetBoolean`: any nonzero value is true.
///
/// # Safety
/// Arrays NULL or of `nvr` elements.
pub unsafe fn set_boolean<M: FmuModel>(
    c: sys::fmi2Component,
    vr: *const sys::fmi2ValueReference,
    nvr: usize,
    value: *const sys::fmi2Boolean,
) -> sys::fmi2Status {
    let body = |inst: &mut Instance<M>| {
        // SAFETY: the caller provides that many readable elements or NULL (checked).
        let vrs = unsafe { input(vr, nvr, "vr") }?;
        // SAFETY: the caller provides that many readable elements or NULL (checked).
        let values = unsafe { input(value, nvr, "value") }?;
        inst.set_boolean(vrs, values)
    };
    // SAFETY: forwarded contract: `c` is NULL or a live instance of this FMU.
    unsafe { guard::<M>(c, Func::SetBoolean, body) }
}

/// `fmi2SetString`.
///
/// # Safety
/// Arrays NULL or of `nvr` elements.
pub unsafe fn set_string<M: FmuModel>(
    c: sys::fmi2Component,
    vr: *const sys::fmi2ValueReference,
    nvr: usize,
    value: *const sys::fmi2String,
) -> sys::fmi2Status {
    let body = |inst: &mut Instance<M>| {
        // SAFETY: the caller provides that many readable elements or NULL (checked).
        let vrs = unsafe { input(vr, nvr, "vr") }?;
        // SAFETY: the caller provides that many readable elements or NULL (checked).
        let pointers = unsafe { input(value, nvr, "value") }?;
        // Element by element, each value reference checked before its value
        // is read: a batch whose first element is already wrong is refused
        // there, whatever length the caller claims.
        let mut values = Vec::new();
        for (k, (&vr_k, &p)) in vrs.iter().zip(pointers).enumerate() {
            inst.check_string_target(vr_k)?;
            // SAFETY: each element is NULL (refused) or a NUL-terminated
            // string the caller keeps for the duration of the call.
            let text = unsafe { c_str(p) }
                .ok_or_else(|| FmiError::error(format!("value[{k}] is NULL; nothing stored")))?;
            values.push(text.to_str().map_err(|_| {
                FmiError::error(format!(
                    "value[{k}] (vr {vr_k}) is not UTF-8; nothing stored"
                ))
            })?);
        }
        inst.set_string(vrs, &values)
    };
    // SAFETY: forwarded contract: `c` is NULL or a live instance of this FMU.
    unsafe { guard::<M>(c, Func::SetString, body) }
}

/// The state handle behind `state`, if it is one of this FMU's.
///
/// # Safety
/// `state` is NULL or a handle returned by this FMU and not yet freed.
unsafe fn handle<'a, M: FmuModel>(
    state: sys::fmi2FMUstate,
) -> Result<&'a mut StateHandle<M>, FmiError> {
    if state.is_null() {
        return Err(FmiError::error("FMUstate is NULL"));
    }
    if !(state as *const StateHandle<M>).is_aligned() {
        return Err(FmiError::error(format!(
            "FMUstate {state:p} is misaligned (not a state this FMU returned)"
        )));
    }
    // SAFETY: non-null and aligned; per the contract it points to at least
    // the `u64` marker that `StateHandle` (`repr(C)`) holds first. Only the
    // marker is read; no reference is formed yet.
    let marker = unsafe { (state as *const u64).read() };
    if marker != const { handle_magic(M::GUID) } {
        return Err(FmiError::error(
            "FMUstate was not created by this FMU (or was already freed)",
        ));
    }
    // SAFETY: the marker is this FMU's: a live handle from Box::into_raw.
    Ok(unsafe { &mut *(state as *mut StateHandle<M>) })
}

fn new_handle<M: FmuModel>(snapshot: Snapshot<M>) -> sys::fmi2FMUstate {
    Box::into_raw(Box::new(StateHandle {
        magic: const { handle_magic(M::GUID) },
        snapshot,
    })) as sys::fmi2FMUstate
}

/// `fmi2GetFMUstate`: a new handle, or the given one (`*state != NULL`)
/// overwritten.
///
/// # Safety
/// `state` NULL or writable; `*state` NULL or a live handle of this FMU.
pub unsafe fn get_fmu_state<M: FmuModel>(
    c: sys::fmi2Component,
    state: *mut sys::fmi2FMUstate,
) -> sys::fmi2Status {
    let body = |inst: &mut Instance<M>| {
        // SAFETY: the caller provides a writable slot or NULL (checked).
        let slot = unsafe { out_ptr(state, "FMUstate") }?;
        let snapshot = inst.snapshot();
        if slot.is_null() {
            *slot = new_handle(snapshot);
        } else {
            // SAFETY: the caller provides NULL or a handle of this FMU (marker checked).
            unsafe { handle::<M>(*slot) }?.snapshot = snapshot;
        }
        Ok(Status::Ok)
    };
    // SAFETY: forwarded contract: `c` is NULL or a live instance of this FMU.
    unsafe { guard::<M>(c, Func::GetFMUstate, body) }
}

/// `fmi2SetFMUstate`.
///
/// # Safety
/// `state` NULL or a live handle of this FMU.
pub unsafe fn set_fmu_state<M: FmuModel>(
    c: sys::fmi2Component,
    state: sys::fmi2FMUstate,
) -> sys::fmi2Status {
    let body = |inst: &mut Instance<M>| {
        // SAFETY: the caller provides NULL or a handle of this FMU (marker checked).
        let snapshot = unsafe { handle::<M>(state) }?.snapshot.clone();
        inst.restore(&snapshot)
    };
    // SAFETY: forwarded contract: `c` is NULL or a live instance of this FMU.
    unsafe { guard::<M>(c, Func::SetFMUstate, body) }
}

/// `fmi2FreeFMUstate`: NULL or `*state == NULL` is a no-op; sets `*state =
/// NULL`.
///
/// # Safety
/// `state` NULL or writable; `*state` NULL or a live handle of this FMU.
pub unsafe fn free_fmu_state<M: FmuModel>(
    c: sys::fmi2Component,
    state: *mut sys::fmi2FMUstate,
) -> sys::fmi2Status {
    let body = |_inst: &mut Instance<M>| {
        if state.is_null() {
            return Ok(Status::Ok);
        }
        // SAFETY: the caller provides a writable slot or NULL (checked).
        let slot = unsafe { out_ptr(state, "FMUstate") }?;
        if slot.is_null() {
            return Ok(Status::Ok);
        }
        // SAFETY: the caller provides NULL or a handle of this FMU (marker checked).
        let h = unsafe { handle::<M>(*slot) }?;
        h.magic = 0;
        // SAFETY: the handle passed its marker check: it came from Box::into_raw in new_handle.
        drop(unsafe { Box::from_raw(h as *mut StateHandle<M>) });
        *slot = std::ptr::null_mut();
        Ok(Status::Ok)
    };
    // SAFETY: forwarded contract: `c` is NULL or a live instance of this FMU.
    unsafe { guard::<M>(c, Func::FreeFMUstate, body) }
}

/// `fmi2SerializedFMUstateSize`.
///
/// # Safety
/// `state` a live handle of this FMU; `size` NULL or writable.
pub unsafe fn serialized_fmu_state_size<M: FmuModel>(
    c: sys::fmi2Component,
    state: sys::fmi2FMUstate,
    size: *mut usize,
) -> sys::fmi2Status {
    let body = |_inst: &mut Instance<M>| {
        // SAFETY: the caller provides a writable slot or NULL (checked).
        let out = unsafe { out_ptr(size, "size") }?;
        // SAFETY: the caller provides NULL or a handle of this FMU (marker checked).
        let blob = encode(M::GUID, &unsafe { handle::<M>(state) }?.snapshot)?;
        *out = blob.len();
        Ok(Status::Ok)
    };
    // SAFETY: forwarded contract: `c` is NULL or a live instance of this FMU.
    unsafe { guard::<M>(c, Func::SerializedFMUstateSize, body) }
}

/// `fmi2SerializeFMUstate`: writes the blob into a buffer of at least
/// `fmi2SerializedFMUstateSize` bytes.
///
/// # Safety
/// `state` a live handle of this FMU; `bytes` NULL or `size` writable bytes.
pub unsafe fn serialize_fmu_state<M: FmuModel>(
    c: sys::fmi2Component,
    state: sys::fmi2FMUstate,
    bytes: *mut sys::fmi2Byte,
    size: usize,
) -> sys::fmi2Status {
    let body = |_inst: &mut Instance<M>| {
        // SAFETY: the caller provides NULL or a handle of this FMU (marker checked).
        let blob = encode(M::GUID, &unsafe { handle::<M>(state) }?.snapshot)?;
        if size < blob.len() {
            return Err(FmiError::error(format!(
                "buffer of {size} bytes is smaller than the serialized FMU state ({} bytes)",
                blob.len()
            )));
        }
        // SAFETY: the caller provides that many writable elements or NULL (checked).
        let out = unsafe { output(bytes, blob.len(), "serializedState") }?;
        for (o, b) in out.iter_mut().zip(&blob) {
            *o = *b as sys::fmi2Byte;
        }
        Ok(Status::Ok)
    };
    // SAFETY: forwarded contract: `c` is NULL or a live instance of this FMU.
    unsafe { guard::<M>(c, Func::SerializeFMUstate, body) }
}

/// `fmi2DeSerializeFMUstate`: checks the blob completely, then creates a
/// handle (or overwrites `*state`).
///
/// # Safety
/// `bytes` NULL or `size` readable bytes; `state` NULL or writable, `*state`
/// NULL or a live handle of this FMU.
pub unsafe fn deserialize_fmu_state<M: FmuModel>(
    c: sys::fmi2Component,
    bytes: *const sys::fmi2Byte,
    size: usize,
    state: *mut sys::fmi2FMUstate,
) -> sys::fmi2Status {
    let body = |inst: &mut Instance<M>| {
        // SAFETY: the caller provides a writable slot or NULL (checked).
        let slot = unsafe { out_ptr(state, "FMUstate") }?;
        // SAFETY: the caller provides that many readable elements or NULL (checked).
        let raw = unsafe { input(bytes, size, "serializedState") }?;
        // Read in place (no copy sized by the host's `size`): the header
        // is checked before anything else is read.
        // SAFETY: `raw` is `size` readable fmi2Byte (= c_char) values; u8 has the same size and alignment.
        let blob = unsafe { std::slice::from_raw_parts(raw.as_ptr().cast::<u8>(), raw.len()) };
        let snapshot: Snapshot<M> = decode(M::GUID, blob)?;
        inst.check_snapshot(&snapshot)?;
        if slot.is_null() {
            *slot = new_handle(snapshot);
        } else {
            // SAFETY: the caller provides NULL or a handle of this FMU (marker checked).
            unsafe { handle::<M>(*slot) }?.snapshot = snapshot;
        }
        Ok(Status::Ok)
    };
    // SAFETY: forwarded contract: `c` is NULL or a live instance of this FMU.
    unsafe { guard::<M>(c, Func::DeSerializeFMUstate, body) }
}

/// `fmi2GetDirectionalDerivative`: not provided.
///
/// # Safety
/// `c` is NULL or a live instance.
pub unsafe fn get_directional_derivative<M: FmuModel>(
    c: sys::fmi2Component,
    _unknown: *const sys::fmi2ValueReference,
    _n_unknown: usize,
    _known: *const sys::fmi2ValueReference,
    _n_known: usize,
    _dv_known: *const f64,
    _dv_unknown: *mut f64,
) -> sys::fmi2Status {
    let body = |inst: &mut Instance<M>| {
        inst.unsupported("directional derivatives (providesDirectionalDerivative is false)")
    };
    // SAFETY: forwarded contract: `c` is NULL or a live instance of this FMU.
    unsafe { guard::<M>(c, Func::GetDirectionalDerivative, body) }
}

/// `fmi2SetRealInputDerivatives`: inputs are not interpolated.
///
/// # Safety
/// `c` is NULL or a live instance.
pub unsafe fn set_real_input_derivatives<M: FmuModel>(
    c: sys::fmi2Component,
    _vr: *const sys::fmi2ValueReference,
    _nvr: usize,
    _order: *const sys::fmi2Integer,
    _value: *const f64,
) -> sys::fmi2Status {
    let body = |inst: &mut Instance<M>| {
        inst.unsupported("input derivatives (canInterpolateInputs is false)")
    };
    // SAFETY: forwarded contract: `c` is NULL or a live instance of this FMU.
    unsafe { guard::<M>(c, Func::SetRealInputDerivatives, body) }
}

/// `fmi2GetRealOutputDerivatives`: maxOutputDerivativeOrder is 0.
///
/// # Safety
/// `c` is NULL or a live instance.
pub unsafe fn get_real_output_derivatives<M: FmuModel>(
    c: sys::fmi2Component,
    _vr: *const sys::fmi2ValueReference,
    _nvr: usize,
    _order: *const sys::fmi2Integer,
    _value: *mut f64,
) -> sys::fmi2Status {
    let body = |inst: &mut Instance<M>| {
        inst.unsupported("output derivatives (maxOutputDerivativeOrder is 0)")
    };
    // SAFETY: forwarded contract: `c` is NULL or a live instance of this FMU.
    unsafe { guard::<M>(c, Func::GetRealOutputDerivatives, body) }
}

/// `fmi2DoStep`.
///
/// # Safety
/// `c` is NULL or a live instance.
pub unsafe fn do_step<M: FmuModel>(
    c: sys::fmi2Component,
    current_communication_point: f64,
    communication_step_size: f64,
    _no_set_fmu_state_prior: sys::fmi2Boolean,
) -> sys::fmi2Status {
    let body =
        |inst: &mut Instance<M>| inst.do_step(current_communication_point, communication_step_size);
    // SAFETY: forwarded contract: `c` is NULL or a live instance of this FMU.
    unsafe { guard::<M>(c, Func::DoStep, body) }
}

/// `fmi2CancelStep`: only legal in StepInProgress, which this synchronous
/// FMU never enters, so the guard always refuses it.
///
/// # Safety
/// `c` is NULL or a live instance.
pub unsafe fn cancel_step<M: FmuModel>(c: sys::fmi2Component) -> sys::fmi2Status {
    let body = |inst: &mut Instance<M>| inst.unsupported("fmi2CancelStep (the FMU is synchronous)");
    // SAFETY: forwarded contract: `c` is NULL or a live instance of this FMU.
    unsafe { guard::<M>(c, Func::CancelStep, body) }
}

/// `fmi2GetStatus`.
///
/// # Safety
/// `value` NULL or writable.
pub unsafe fn get_status<M: FmuModel>(
    c: sys::fmi2Component,
    kind: sys::fmi2StatusKind,
    value: *mut sys::fmi2Status,
) -> sys::fmi2Status {
    let body = |inst: &mut Instance<M>| {
        // SAFETY: the caller provides a writable slot or NULL (checked).
        let out = unsafe { out_ptr(value, "value") }?;
        let (call_status, reported) = inst.get_status(kind)?;
        *out = reported.to_c();
        Ok(call_status)
    };
    // SAFETY: forwarded contract: `c` is NULL or a live instance of this FMU.
    unsafe { guard::<M>(c, Func::GetStatus, body) }
}

/// `fmi2GetRealStatus`.
///
/// # Safety
/// `value` NULL or writable.
pub unsafe fn get_real_status<M: FmuModel>(
    c: sys::fmi2Component,
    kind: sys::fmi2StatusKind,
    value: *mut f64,
) -> sys::fmi2Status {
    let body = |inst: &mut Instance<M>| {
        // SAFETY: the caller provides a writable slot or NULL (checked).
        let out = unsafe { out_ptr(value, "value") }?;
        *out = inst.get_real_status(kind)?;
        Ok(Status::Ok)
    };
    // SAFETY: forwarded contract: `c` is NULL or a live instance of this FMU.
    unsafe { guard::<M>(c, Func::GetRealStatus, body) }
}

/// `fmi2GetIntegerStatus`.
///
/// # Safety
/// `value` NULL or writable.
pub unsafe fn get_integer_status<M: FmuModel>(
    c: sys::fmi2Component,
    kind: sys::fmi2StatusKind,
    value: *mut sys::fmi2Integer,
) -> sys::fmi2Status {
    let body = |inst: &mut Instance<M>| {
        // SAFETY: the caller provides a writable slot or NULL (checked).
        unsafe { out_ptr(value, "value") }?;
        inst.get_integer_status(kind)
    };
    // SAFETY: forwarded contract: `c` is NULL or a live instance of this FMU.
    unsafe { guard::<M>(c, Func::GetIntegerStatus, body) }
}

/// `fmi2GetBooleanStatus`.
///
/// # Safety
/// `value` NULL or writable.
pub unsafe fn get_boolean_status<M: FmuModel>(
    c: sys::fmi2Component,
    kind: sys::fmi2StatusKind,
    value: *mut sys::fmi2Boolean,
) -> sys::fmi2Status {
    let body = |inst: &mut Instance<M>| {
        // SAFETY: the caller provides a writable slot or NULL (checked).
        let out = unsafe { out_ptr(value, "value") }?;
        *out = sys::fmi2Boolean::from(inst.get_boolean_status(kind)?);
        Ok(Status::Ok)
    };
    // SAFETY: forwarded contract: `c` is NULL or a live instance of this FMU.
    unsafe { guard::<M>(c, Func::GetBooleanStatus, body) }
}

/// `fmi2GetStringStatus`: writes "" for fmi2PendingStatus.
///
/// # Safety
/// `value` NULL or writable.
pub unsafe fn get_string_status<M: FmuModel>(
    c: sys::fmi2Component,
    kind: sys::fmi2StatusKind,
    value: *mut sys::fmi2String,
) -> sys::fmi2Status {
    let body = |inst: &mut Instance<M>| {
        // SAFETY: the caller provides a writable slot or NULL (checked).
        let out = unsafe { out_ptr(value, "value") }?;
        let status = inst.get_string_status(kind)?;
        *out = c"".as_ptr();
        Ok(status)
    };
    // SAFETY: forwarded contract: `c` is NULL or a live instance of this FMU.
    unsafe { guard::<M>(c, Func::GetStringStatus, body) }
}
