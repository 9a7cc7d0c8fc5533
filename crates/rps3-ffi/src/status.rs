//! Status codes: one per class of [`rps3_core::Error`], negative, stable (the
//! header repeats them), and a short message for each.
//!
//! Every status code has a message, as a NUL-terminated C string:
//!
//! ```
//! use rps3_ffi::status::{message, RPS3_E_SINGULAR, RPS3_OK};
//! assert_eq!(message(RPS3_OK), b"ok\0");
//! assert_eq!(message(RPS3_E_SINGULAR), b"singular Jacobian\0");
//! ```

use rps3_core::Error;

/// Success.
pub const RPS3_OK: i32 = 0;
/// An argument or setting is invalid: non-finite, out of scale, a bad law or model code.
pub const RPS3_E_INVALID: i32 = -1;
/// A leg length outside the stroke, or a pose outside the workspace (TOW).
pub const RPS3_E_LIMIT: i32 = -2;
/// The Jacobian is singular (forward kinematics cannot step).
pub const RPS3_E_SINGULAR: i32 = -3;
/// Forward kinematics diverged or did not converge within its iteration cap.
pub const RPS3_E_NOT_CONVERGED: i32 = -4;
/// No such handle (never opened, closed, or out of range).
pub const RPS3_E_HANDLE: i32 = -5;
/// Every slot of the pool is in use.
pub const RPS3_E_FULL: i32 = -6;
/// The handle is in use by another thread right now.
pub const RPS3_E_BUSY: i32 = -7;
/// The controller is in its fault state (it is running its safe stop).
pub const RPS3_E_FAULT: i32 = -8;

/// The status code of a core error.
pub fn code(error: &Error) -> i32 {
    match error {
        Error::StrokeLimit { .. } | Error::WorkspaceLimit { .. } => RPS3_E_LIMIT,
        Error::Singular { .. } => RPS3_E_SINGULAR,
        Error::Diverged { .. } | Error::NotConverged { .. } => RPS3_E_NOT_CONVERGED,
        _ => RPS3_E_INVALID,
    }
}

/// The message of a status code, NUL-terminated (for C's `printf("%s")`).
pub const fn message(status: i32) -> &'static [u8] {
    match status {
        RPS3_OK => b"ok\0",
        RPS3_E_INVALID => b"invalid argument\0",
        RPS3_E_LIMIT => b"outside the stroke or workspace\0",
        RPS3_E_SINGULAR => b"singular Jacobian\0",
        RPS3_E_NOT_CONVERGED => b"forward kinematics did not converge\0",
        RPS3_E_HANDLE => b"no such handle\0",
        RPS3_E_FULL => b"no free handle\0",
        RPS3_E_BUSY => b"handle busy\0",
        RPS3_E_FAULT => b"controller fault\0",
        _ => b"unknown status\0",
    }
}

/// The message of `status` as a NUL-terminated C string (static storage).
#[unsafe(no_mangle)]
#[allow(unsafe_code)]
pub extern "C" fn rps3_status_message(status: i32) -> *const core::ffi::c_char {
    message(status).as_ptr().cast()
}

#[cfg(test)]
#[allow(clippy::indexing_slicing)]
mod tests {
    use super::*;

    #[test]
    fn every_message_is_nul_terminated() {
        for s in -10..=1 {
            assert_eq!(message(s).last(), Some(&0));
        }
        assert_eq!(message(RPS3_E_SINGULAR), b"singular Jacobian\0");
    }
}
