//! The FMI logger callback, always called as `logger(env, name, status,
//! category, "%s", text)`: the FMI 2.0 logger's message is a printf format
//! (FMPy runs it through `vsnprintf`), so user text is never passed as the
//! format.

use std::ffi::{CStr, CString, c_char};

use fmi_sys::fmi2 as sys;
use model_description::LOG_CATEGORIES;

/// Status of a call, inside the export layer. Mapped to `fmi2Status` only at
/// the C boundary.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Status {
    /// fmi2OK
    Ok,
    /// fmi2Warning
    Warning,
    /// fmi2Discard
    Discard,
    /// fmi2Error
    Error,
    /// fmi2Fatal
    Fatal,
}

impl Status {
    /// The C value.
    pub const fn to_c(self) -> sys::fmi2Status {
        match self {
            Status::Ok => sys::fmi2Status_fmi2OK,
            Status::Warning => sys::fmi2Status_fmi2Warning,
            Status::Discard => sys::fmi2Status_fmi2Discard,
            Status::Error => sys::fmi2Status_fmi2Error,
            Status::Fatal => sys::fmi2Status_fmi2Fatal,
        }
    }

    /// The log category that carries messages of this status.
    pub const fn category(self) -> Category {
        match self {
            Status::Ok => Category::Events,
            Status::Warning => Category::StatusWarning,
            Status::Discard => Category::StatusDiscard,
            Status::Error => Category::StatusError,
            Status::Fatal => Category::StatusFatal,
        }
    }
}

pub use model_description::Category;

/// Number of real categories (`logAll` is a switch, not a category).
const N: usize = Category::All as usize;
/// Index of `logAll` in [`LOG_CATEGORIES`].
const LOG_ALL: usize = Category::All as usize;

/// A category name `fmi2SetDebugLogging` was given that no FMU declares.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct UnknownCategory(pub String);

impl std::fmt::Display for UnknownCategory {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let declared: Vec<&str> = LOG_CATEGORIES.iter().map(|c| c.name).collect();
        write!(
            f,
            "unknown log category '{}'; declared: {}",
            self.0,
            declared.join(", ")
        )
    }
}

impl std::error::Error for UnknownCategory {}

/// The host's logger, the host's environment pointer and this instance's own
/// copy of its name, plus the per-category switches of `fmi2SetDebugLogging`.
pub struct Logger {
    callback: sys::fmi2CallbackLogger,
    environment: sys::fmi2ComponentEnvironment,
    instance_name: CString,
    category_names: Vec<CString>,
    enabled: [bool; N],
}

/// Text made safe for the C logger: interior NULs replaced, `#` doubled
/// (a single `#` starts a `#r12#` value-reference escape in FMI 2.0).
pub fn c_text(text: &str) -> CString {
    let escaped = text.replace('#', "##").replace('\0', "\\0");
    // No NUL remains, so this cannot fail; fall back to an empty string
    // rather than unwrapping.
    CString::new(escaped).unwrap_or_default()
}

impl Logger {
    /// A logger for one instance. With `logging_on == false` only the status
    /// categories (warnings, discards, errors, fatal) are on; debug events
    /// are off until `fmi2SetDebugLogging` turns them on.
    pub fn new(
        callback: sys::fmi2CallbackLogger,
        environment: sys::fmi2ComponentEnvironment,
        instance_name: CString,
        logging_on: bool,
    ) -> Logger {
        let category_names = LOG_CATEGORIES.iter().map(|c| c_text(c.name)).collect();
        let mut enabled = [true; N];
        enabled[Category::Events as usize] = logging_on;
        Logger {
            callback,
            environment,
            instance_name,
            category_names,
            enabled,
        }
    }

    /// The instance name as given to `fmi2Instantiate` (lossy UTF-8).
    pub fn instance_name(&self) -> String {
        self.instance_name.to_string_lossy().into_owned()
    }

    /// Whether messages of `category` are passed on.
    pub fn is_enabled(&self, category: Category) -> bool {
        match category {
            // `logAll` is a switch; a message filed under it shows if any
            // category is on.
            Category::All => self.enabled.iter().any(|&on| on),
            c => self.enabled[c as usize],
        }
    }

    /// `fmi2SetDebugLogging`: with no names every category is switched to
    /// `on`; otherwise each name must be a declared category (`logAll`
    /// switches all). On an unknown name nothing is changed.
    pub fn set_debug_logging(&mut self, on: bool, names: &[&CStr]) -> Result<(), UnknownCategory> {
        if names.is_empty() {
            self.enabled = [on; N];
            return Ok(());
        }
        let mut next = self.enabled;
        for name in names {
            let text = name.to_string_lossy();
            match LOG_CATEGORIES.iter().position(|c| c.name == text) {
                Some(LOG_ALL) => next = [on; N],
                Some(i) if i < N => next[i] = on,
                _ => return Err(UnknownCategory(text.into_owned())),
            }
        }
        self.enabled = next;
        Ok(())
    }

    /// Pass `text` to the host under `category` with `status`, if the host
    /// gave a logger and the category is on.
    pub fn log(&self, status: Status, category: Category, text: &str) {
        let Some(callback) = self.callback else {
            return;
        };
        if !self.is_enabled(category) {
            return;
        }
        let message = c_text(text);
        let category_name = &self.category_names[category as usize];
        let format: &CStr = c"%s";
        // SAFETY: the callback comes from the host's fmi2CallbackFunctions;
        // every pointer passed is a valid NUL-terminated string that outlives
        // the call, and the format "%s" consumes exactly one string argument.
        unsafe {
            callback(
                self.environment,
                self.instance_name.as_ptr(),
                status.to_c(),
                category_name.as_ptr(),
                format.as_ptr(),
                message.as_ptr() as *const c_char,
            );
        }
    }

    /// Log a message at a status, in that status's category.
    pub fn status(&self, status: Status, text: &str) {
        self.log(status, status.category(), text);
    }

    /// Log a life-cycle event (category logEvents, status OK).
    pub fn event(&self, text: &str) {
        self.log(Status::Ok, Category::Events, text);
    }
}
