//! A test host for FMI 2.0 FMUs built from this workspace.
//!
//! [`Host`] owns the messages its instances log; its
//! [`Host::callbacks`] hand the FMU the C logger of `logger.c` (which
//! formats with `vsnprintf`, like FMPy) and a `componentEnvironment` pointing
//! back at the host, so each test sees only its own messages and checks that
//! the FMU passes the environment through.

use std::ffi::{CStr, c_char, c_int, c_void};
use std::sync::Mutex;

mod api;
pub mod battery;
pub mod conformance;
pub mod fuzz;
mod loaded;
pub mod mapping;
pub mod state_machine;
pub mod table;
pub use api::{Api, DISCARD, ERROR, Instance, OK, State, WARNING};
pub use conformance::Subject;
pub use loaded::LoadedFmu;

pub use fmi_sys::fmi2 as sys;

/// One logged message.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Message {
    /// Instance name the FMU passed.
    pub instance: String,
    /// fmi2Status of the message.
    pub status: u32,
    /// Category name.
    pub category: String,
    /// The formatted text.
    pub text: String,
}

/// Collects messages of the instances created with its callbacks.
#[derive(Default)]
pub struct Host {
    messages: Mutex<Vec<Message>>,
}

unsafe extern "C" {
    fn fmi2_testkit_logger(
        env: sys::fmi2ComponentEnvironment,
        instance_name: sys::fmi2String,
        status: sys::fmi2Status,
        category: sys::fmi2String,
        message: sys::fmi2String,
        ...
    );
}

fn text(p: *const c_char) -> String {
    if p.is_null() {
        "<NULL>".into()
    } else {
        // SAFETY: the FMU passes NUL-terminated strings.
        unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
    }
}

/// Called by `logger.c` with the formatted message.
///
/// # Safety
/// `env` is the `Host` given in [`Host::callbacks`]; strings are NUL-terminated.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2_testkit_record(
    env: *mut c_void,
    instance_name: *const c_char,
    status: c_int,
    category: *const c_char,
    message: *const c_char,
) {
    if env.is_null() {
        return;
    }
    // SAFETY: env is the Host pointer we handed out; Host outlives instances.
    let host = unsafe { &*(env as *const Host) };
    let m = Message {
        instance: text(instance_name),
        status: status as u32,
        category: text(category),
        text: text(message),
    };
    if let Ok(mut list) = host.messages.lock() {
        list.push(m);
    }
}

impl Host {
    /// A new host.
    pub fn new() -> Host {
        Host::default()
    }

    /// Callbacks whose logger records into this host. The host must outlive
    /// every instance created with them.
    pub fn callbacks(&self) -> sys::fmi2CallbackFunctions {
        sys::fmi2CallbackFunctions {
            logger: Some(fmi2_testkit_logger),
            allocateMemory: None,
            freeMemory: None,
            stepFinished: None,
            componentEnvironment: self as *const Host as *mut c_void,
        }
    }

    /// Callbacks without a logger.
    pub fn silent_callbacks() -> sys::fmi2CallbackFunctions {
        sys::fmi2CallbackFunctions {
            logger: None,
            allocateMemory: None,
            freeMemory: None,
            stepFinished: None,
            componentEnvironment: std::ptr::null_mut(),
        }
    }

    /// All messages so far.
    pub fn messages(&self) -> Vec<Message> {
        self.messages.lock().map(|m| m.clone()).unwrap_or_default()
    }

    /// Remove and return all messages.
    pub fn take(&self) -> Vec<Message> {
        self.messages
            .lock()
            .map(|mut m| std::mem::take(&mut *m))
            .unwrap_or_default()
    }

    /// Whether some message with `status` contains every fragment.
    pub fn has(&self, status: u32, fragments: &[&str]) -> bool {
        self.messages()
            .iter()
            .any(|m| m.status == status && fragments.iter().all(|f| m.text.contains(f)))
    }

    /// All message texts, for assertion output.
    pub fn dump(&self) -> String {
        self.messages()
            .iter()
            .map(|m| format!("[{} {} {}] {}", m.instance, m.status, m.category, m.text))
            .collect::<Vec<_>>()
            .join("\n")
    }
}
