//! Where an instance's log messages go: the [`LogSink`] each instance owns and passes to
//! its FMU as the callback environment, and [`log`], what both standards' callbacks do
//! with a message.

use std::ffi::{CStr, c_char, c_void};
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

use crate::{LogMessage, Status};

/// Where the logger callback puts messages; boxed and owned by its instance.
///
/// The master asks after every FMI call whether the call logged anything, and drains
/// the sink at every communication point; both are atomic reads while nothing is
/// logged, so that a quiet FMU costs no lock per call.
#[derive(Default)]
pub(crate) struct LogSink {
    pending: Mutex<Vec<LogMessage>>,
    /// Messages received since the instance was created (to tell whether the last
    /// call logged anything). Written under the `pending` lock.
    received: AtomicU64,
    /// Whether `pending` may hold messages. Written under the `pending` lock.
    unread: AtomicBool,
}

impl LogSink {
    fn lock(&self) -> std::sync::MutexGuard<'_, Vec<LogMessage>> {
        self.pending.lock().unwrap_or_else(|e| e.into_inner())
    }

    pub(crate) fn push(&self, message: LogMessage) {
        let mut pending = self.lock();
        pending.push(message);
        self.unread.store(true, Ordering::Release);
        self.received.fetch_add(1, Ordering::AcqRel);
    }

    #[inline]
    pub(crate) fn received(&self) -> u64 {
        self.received.load(Ordering::Acquire)
    }

    /// Whether messages are waiting to be drained.
    #[inline]
    pub(crate) fn has_unread(&self) -> bool {
        self.unread.load(Ordering::Acquire)
    }

    /// The text of the most recent message received after `since` messages.
    pub(crate) fn last_since(&self, since: u64) -> Option<String> {
        if self.received() <= since {
            return None;
        }
        self.lock().last().map(|m| m.message.clone())
    }

    #[inline]
    pub(crate) fn drain_into(&self, out: &mut Vec<LogMessage>) {
        if !self.unread.load(Ordering::Acquire) {
            return;
        }
        let mut pending = self.lock();
        out.append(&mut pending);
        self.unread.store(false, Ordering::Release);
    }
}

/// Puts one message of an FMU's log callback into the sink at `env` (nothing if it is
/// NULL). `printf_text`: the message is a printf format without arguments (FMI 2.0),
/// whose `%%` is shown as `%`. A panic here never unwinds into the FMU's C frames.
///
/// # Safety
/// `env` is NULL or a [`LogSink`] that outlives the call; the strings are
/// NUL-terminated or NULL.
pub(crate) unsafe fn log(
    env: *mut c_void,
    status: Status,
    category: *const c_char,
    message: *const c_char,
    printf_text: bool,
) {
    let _ = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        if env.is_null() {
            return;
        }
        // SAFETY: as the caller asserts.
        let sink = unsafe { &*(env as *const LogSink) };
        let (category, message) = unsafe { (string_from(category), string_from(message)) };
        let message = if printf_text {
            unescape_percent(&message)
        } else {
            message
        };
        sink.push(LogMessage {
            status,
            category,
            message,
        });
    }));
}

/// Copies a C string (NULL is empty), replacing invalid UTF-8.
///
/// # Safety
/// `pointer` is NULL or points to a NUL-terminated string.
pub(crate) unsafe fn string_from(pointer: *const c_char) -> String {
    if pointer.is_null() {
        String::new()
    } else {
        // SAFETY: guaranteed by the caller.
        unsafe { CStr::from_ptr(pointer) }
            .to_string_lossy()
            .into_owned()
    }
}

/// Turns a printf format that has no arguments into its text (`%%` is `%`).
fn unescape_percent(format: &str) -> String {
    format.replace("%%", "%")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percent_escapes_become_text() {
        assert_eq!(unescape_percent("100%% done"), "100% done");
        assert_eq!(unescape_percent("plain"), "plain");
    }
}
