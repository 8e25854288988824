//! Log categories, the per-instance logger, and its sink: the importer's callback.

use fmi2::ffi::{fmi2CallbackLogger, fmi2ComponentEnvironment};
use model_description::LogCategory;
use std::ffi::CString;

/// A log category of the export layer. Every message belongs to one.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Category {
    /// Each FMI call with its arguments. Off unless debug logging switches it on.
    Calls,
    /// Messages with status `fmi2Warning`.
    Warning,
    /// Messages with status `fmi2Discard`.
    Discard,
    /// Messages with status `fmi2Error`.
    Error,
    /// Messages with status `fmi2Fatal`.
    Fatal,
}

const ALL: [Category; 5] = [
    Category::Calls,
    Category::Warning,
    Category::Discard,
    Category::Error,
    Category::Fatal,
];

impl Category {
    /// The name declared in `<LogCategories>`.
    pub fn name(self) -> &'static str {
        match self {
            Category::Calls => "logCalls",
            Category::Warning => "logStatusWarning",
            Category::Discard => "logStatusDiscard",
            Category::Error => "logStatusError",
            Category::Fatal => "logStatusFatal",
        }
    }

    /// The category as a NUL-terminated C string.
    pub(crate) fn c_name(self) -> &'static std::ffi::CStr {
        match self {
            Category::Calls => c"logCalls",
            Category::Warning => c"logStatusWarning",
            Category::Discard => c"logStatusDiscard",
            Category::Error => c"logStatusError",
            Category::Fatal => c"logStatusFatal",
        }
    }

    /// The `fmi2Status` value that messages of this category carry.
    pub(crate) fn status(self) -> i32 {
        match self {
            Category::Calls => 0,
            Category::Warning => 1,
            Category::Discard => 2,
            Category::Error => 3,
            Category::Fatal => 4,
        }
    }

    fn bit(self) -> u8 {
        1 << self as u8
    }

    /// Looks a category up by its declared name.
    pub fn from_name(name: &str) -> Option<Category> {
        ALL.into_iter().find(|c| c.name() == name)
    }
}

/// The log categories every exported model declares in its FMI 3.0
/// `<LogCategories>`: the names of [`LOG_CATEGORIES`], described with FMI 3.0's
/// statuses.
pub const FMI3_LOG_CATEGORIES: &[LogCategory] = &[
    LogCategory {
        name: "logCalls",
        description: "every FMI function call with its arguments (debug logging)",
    },
    LogCategory {
        name: "logStatusWarning",
        description: "messages of calls that return fmi3Warning",
    },
    LogCategory {
        name: "logStatusDiscard",
        description: "messages of calls that return fmi3Discard",
    },
    LogCategory {
        name: "logStatusError",
        description: "messages of calls that return fmi3Error",
    },
    LogCategory {
        name: "logStatusFatal",
        description: "messages of calls that return fmi3Fatal",
    },
];

/// The log categories every exported model declares, in `<LogCategories>` order.
pub const LOG_CATEGORIES: &[LogCategory] = &[
    LogCategory {
        name: "logCalls",
        description: "every FMI function call with its arguments (debug logging)",
    },
    LogCategory {
        name: "logStatusWarning",
        description: "messages of calls that return fmi2Warning",
    },
    LogCategory {
        name: "logStatusDiscard",
        description: "messages of calls that return fmi2Discard",
    },
    LogCategory {
        name: "logStatusError",
        description: "messages of calls that return fmi2Error",
    },
    LogCategory {
        name: "logStatusFatal",
        description: "messages of calls that return fmi2Fatal",
    },
];

/// The importer's logging callback, as either standard passes it.
#[derive(Debug, Clone, Copy)]
pub(crate) enum LogCallback {
    /// FMI 2.0's printf-style `logger`, which also gets the instance name.
    Fmi2(fmi2CallbackLogger),
    /// FMI 3.0's `logMessage`: the message as it is.
    Fmi3(fmi3::ffi::fmi3LogMessageCallback),
}

/// The importer's logger callback with its environment and the instance name.
#[derive(Debug)]
pub struct LogSink {
    pub(crate) callback: LogCallback,
    pub(crate) environment: fmi2ComponentEnvironment,
    pub(crate) instance_name: CString,
}

impl LogSink {
    /// Passes one message to the importer. FMI 2.0's logger takes a printf format, so
    /// `%` is escaped as `%%` there; NUL bytes, which C strings cannot hold, become
    /// spaces.
    pub(crate) fn emit(&self, category: Category, message: &str) {
        let text = match self.callback {
            LogCallback::Fmi2(_) => message.replace('%', "%%").replace('\0', " "),
            LogCallback::Fmi3(_) => message.replace('\0', " "),
        };
        let text = CString::new(text).unwrap_or_default();
        // SAFETY: the callback and environment come from the importer's instantiate
        // call; all strings are valid and NUL-terminated for the call.
        unsafe {
            match self.callback {
                LogCallback::Fmi2(callback) => callback(
                    self.environment,
                    self.instance_name.as_ptr(),
                    category.status(),
                    category.c_name().as_ptr(),
                    text.as_ptr(),
                ),
                LogCallback::Fmi3(callback) => callback(
                    self.environment,
                    category.status(),
                    category.c_name().as_ptr(),
                    text.as_ptr(),
                ),
            }
        }
    }
}

/// The logger of one instance: its callback and which categories are switched on.
///
/// The status categories (`logStatus*`) are on from the start, whatever `loggingOn`
/// says at instantiation, so an importer always learns why a call failed; any category
/// can be switched off by name with `fmi2SetDebugLogging(c, false, n, names)`.
/// `logCalls` is debug logging: on only when `loggingOn` or `fmi2SetDebugLogging` says so.
#[derive(Debug)]
pub struct Logger {
    sink: Option<LogSink>,
    enabled: u8,
}

impl Logger {
    pub(crate) fn new(sink: Option<LogSink>, logging_on: bool) -> Self {
        let mut logger = Logger { sink, enabled: 0 };
        for c in [
            Category::Warning,
            Category::Discard,
            Category::Error,
            Category::Fatal,
        ] {
            logger.enabled |= c.bit();
        }
        if logging_on {
            logger.enabled |= Category::Calls.bit();
        }
        logger
    }

    /// A logger that drops every message, for models used without a C importer.
    pub fn silent() -> Self {
        Logger::new(None, false)
    }

    /// Whether messages of `category` reach the callback.
    #[inline]
    pub fn is_enabled(&self, category: Category) -> bool {
        self.sink.is_some() && self.enabled & category.bit() != 0
    }

    /// Applies `fmi2SetDebugLogging`. An empty list means every category.
    pub fn set_debug_logging(&mut self, on: bool, categories: &[&str]) -> Result<(), String> {
        let mut selected = Vec::with_capacity(categories.len());
        for name in categories {
            match Category::from_name(name) {
                Some(c) => selected.push(c),
                None => {
                    let known: Vec<&str> = ALL.iter().map(|c| c.name()).collect();
                    return Err(format!(
                        "unknown log category \"{name}\"; the categories are {}",
                        known.join(", ")
                    ));
                }
            }
        }
        if selected.is_empty() {
            selected = if on {
                ALL.to_vec()
            } else {
                // Switching debug logging off leaves the status categories on.
                vec![Category::Calls]
            };
        }
        for c in selected {
            if on {
                self.enabled |= c.bit();
            } else {
                self.enabled &= !c.bit();
            }
        }
        Ok(())
    }

    /// Sends a message to the importer, if its category is on.
    pub fn log(&self, category: Category, message: &str) {
        if let Some(sink) = &self.sink
            && self.enabled & category.bit() != 0
        {
            sink.emit(category, message);
        }
    }

    /// Logs a call with its arguments, formatting them only when `logCalls` is on.
    #[inline]
    pub fn log_call(&self, describe: impl FnOnce() -> String) {
        if self.is_enabled(Category::Calls) {
            self.log(Category::Calls, &describe());
        }
    }
}
