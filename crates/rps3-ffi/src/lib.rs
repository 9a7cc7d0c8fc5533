//! # rps3-ffi — the C ABI of rps3-core (and of rps3-sim's identified leg model)
//!
//! What a C host (LinuxCNC's kinematics module `rps3kins`, the HAL components
//! `rps3ccpm` and `rps3leg`, or any servo firmware) calls: inverse and
//! forward kinematics and the exact Jacobian, the position controller's cycle
//! (PID, CCS, CCPM) fed with joint commands, and the identified leg model
//! (3.26). The header is `include/rps3.h`; units are SI (m, rad, s) like the
//! core's: the LinuxCNC modules convert from mm and degrees at their edge.
//!
//! **Total functions.** Every exported function returns a status
//! ([`RPS3_OK`] or a negative `RPS3_E_*` code) and never panics across the
//! boundary: arguments travel by value (plain `#[repr(C)]` structs), results
//! come back by value, so no pointer from C is dereferenced anywhere — the
//! only unsafe items are the `#[no_mangle]` attributes themselves (allowed
//! locally, the crate otherwise denies unsafe code). State lives in small
//! fixed pools ([`pool`]) addressed by integer handles, locked with
//! `try_lock`: a call never allocates (the `c-host` build has no allocator at
//! all) and never blocks; a handle in use by another thread gives
//! [`RPS3_E_BUSY`].
//!
//! **Singular or divergent forward kinematics is an error**, never a pose
//! reported as a success (LinuxCNC's genhexkins returns its last iterate).
#![cfg_attr(not(test), no_std)]
#![deny(unsafe_code)]
#![warn(missing_docs)]

#[cfg(all(not(feature = "c-host"), not(test)))]
extern crate std;

pub mod controller;
pub mod kinematics;
pub mod leg;
pub mod pool;
pub mod status;

pub use controller::*;
pub use kinematics::*;
pub use leg::*;
pub use status::*;

/// Sizes of the ABI's structs as this library lays them out: a host compares
/// them with its own `sizeof` (the header and the library must agree).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Rps3AbiSizes {
    /// `sizeof(rps3_geometry)`.
    pub geometry: u32,
    /// `sizeof(rps3_forward_result)`.
    pub forward: u32,
    /// `sizeof(rps3_jacobian_result)`.
    pub jacobian: u32,
    /// `sizeof(rps3_controller_config)`.
    pub controller_config: u32,
    /// `sizeof(rps3_cycle)`.
    pub cycle: u32,
    /// `sizeof(rps3_leg_state)`.
    pub leg_state: u32,
}

/// The sizes of the ABI's structs (see [`Rps3AbiSizes`]).
#[unsafe(no_mangle)]
#[allow(unsafe_code)]
pub extern "C" fn rps3_abi_sizes() -> Rps3AbiSizes {
    use core::mem::size_of;
    Rps3AbiSizes {
        geometry: size_of::<Rps3Geometry>() as u32,
        forward: size_of::<Rps3Forward>() as u32,
        jacobian: size_of::<Rps3Jacobian>() as u32,
        controller_config: size_of::<Rps3ControllerConfig>() as u32,
        cycle: size_of::<Rps3Cycle>() as u32,
        leg_state: size_of::<Rps3LegState>() as u32,
    }
}

/// The C host build: no std, so the panic handler is ours. Panics cannot
/// happen in this crate's code (clippy denies unwrap, expect, panic and
/// indexing); should one arise in a dependency, the process aborts rather
/// than unwinding into C or spinning in a realtime thread.
#[cfg(all(feature = "c-host", not(test)))]
mod c_host {
    #[allow(unsafe_code)]
    unsafe extern "C" {
        fn abort() -> !;
    }

    #[panic_handler]
    #[allow(unsafe_code)]
    fn panic(_info: &core::panic::PanicInfo<'_>) -> ! {
        // SAFETY: libc's abort takes no arguments and does not return.
        unsafe { abort() }
    }

    /// The personality routine the precompiled `core` refers to (it is
    /// built with unwinding); never called, since nothing unwinds.
    #[unsafe(no_mangle)]
    #[allow(unsafe_code)]
    pub extern "C" fn rust_eh_personality() {}
}
