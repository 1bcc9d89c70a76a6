//! The one guard every entry point that takes an instance goes through:
//! null and magic check, allowed-state check, `catch_unwind`, and the mapping
//! of typed errors to `fmi2Status` with a logged message.

use std::any::Any;
use std::panic::{AssertUnwindSafe, catch_unwind};

use fmi_sys::fmi2 as sys;

use crate::instance::{CallResult, Instance, instance_magic};
use crate::logger::Status;
use crate::model::FmuModel;
use crate::state::{Func, Mode};

/// The instance behind `c`, if `c` is non-null and points to a live
/// instance of this FMU.
///
/// # Safety
/// `c` must be null or a pointer returned by this FMU's `fmi2Instantiate`
/// that has not been freed. The magic check catches most foreign pointers
/// but cannot make a dangling pointer safe.
pub(crate) unsafe fn instance_mut<'a, M: FmuModel>(
    c: sys::fmi2Component,
) -> Option<&'a mut Instance<M>> {
    if c.is_null() || !(c as *const Instance<M>).is_aligned() {
        return None;
    }
    // SAFETY: per the contract above, `c` points to at least the 8 bytes of
    // an instance's marker (`Instance` is `repr(C)` with the `u64` marker
    // first, and `c` is aligned for it); only those are read, no reference
    // is formed yet.
    let marker = unsafe { (c as *const u64).read() };
    if marker != const { instance_magic(M::GUID) } {
        return None;
    }
    // SAFETY: the marker is this FMU's, so per the contract `c` came from
    // `Box::into_raw` of an `Instance<M>` in fmi2Instantiate and is live.
    Some(unsafe { &mut *(c as *mut Instance<M>) })
}

/// Text of a panic payload.
pub(crate) fn panic_text(payload: &(dyn Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_owned()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "unknown panic payload".to_owned()
    }
}

/// Run `body` for the instance `c` as the FMI function `func`.
///
/// * NULL or foreign `c`: `fmi2Error` (nothing to log to).
/// * `func` not allowed in the current state: logs "illegal call sequence",
///   enters state Error, returns `fmi2Error`.
/// * `body` returns an error: logs it prefixed with the function name,
///   enters Error (or Fatal), returns that status.
/// * `body` panics: logs "internal error (panic)", enters Error, returns
///   `fmi2Error`; the host keeps running.
///
/// # Safety
/// As [`instance_mut`]; `body` may dereference the call's raw arguments.
pub(crate) unsafe fn guard<M: FmuModel>(
    c: sys::fmi2Component,
    func: Func,
    body: impl FnOnce(&mut Instance<M>) -> CallResult,
) -> sys::fmi2Status {
    // SAFETY: forwarded contract.
    let Some(inst) = (unsafe { instance_mut::<M>(c) }) else {
        return Status::Error.to_c();
    };
    if !func.allowed_in(inst.mode) {
        let message = format!(
            "{}: illegal call sequence: not allowed in state {}",
            func.name(),
            inst.mode
        );
        inst.logger.status(Status::Error, &message);
        if inst.mode != Mode::Fatal {
            inst.mode = Mode::Error;
        }
        return Status::Error.to_c();
    }
    let outcome = catch_unwind(AssertUnwindSafe(|| {
        inject_panic(inst, func);
        body(inst)
    }));
    match outcome {
        Ok(Ok(status)) => status.to_c(),
        Ok(Err(e)) => {
            inst.logger
                .status(e.status, &format!("{}: {}", func.name(), e.message));
            inst.mode = if e.status == Status::Fatal {
                Mode::Fatal
            } else {
                Mode::Error
            };
            e.status.to_c()
        }
        Err(payload) => {
            inst.logger.status(
                Status::Error,
                &format!(
                    "{}: internal error (panic): {}; instance is in state Error, \
                     call fmi2Reset or fmi2FreeInstance",
                    func.name(),
                    panic_text(payload.as_ref())
                ),
            );
            inst.mode = Mode::Error;
            Status::Error.to_c()
        }
    }
}

/// Test-only: panic when the instance is named `panic@<function name>`.
#[cfg(feature = "fault-injection")]
#[allow(clippy::panic)] // test-only fault injection
pub(crate) fn inject_panic<M: FmuModel>(inst: &Instance<M>, func: Func) {
    if inst.inject_panic_in == Some(func) {
        panic!("injected panic in {}", func.name());
    }
}

#[cfg(not(feature = "fault-injection"))]
#[inline(always)]
pub(crate) fn inject_panic<M: FmuModel>(_inst: &Instance<M>, _func: Func) {}
