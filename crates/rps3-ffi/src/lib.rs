#![doc = include_str!("../README.md")]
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

/// The ABI's version: 2 adds the drive interface ([`Rps3Drive`]), the
/// pose-fed cycle and the drive member of [`Rps3AbiSizes`]; 3 adds the
/// revolute axes and leg offsets to [`Rps3Geometry`] (a calibrated machine),
/// and leg values at the ABI are readings (joint positions: the lengths less
/// the offsets).
pub const RPS3_ABI_VERSION: u32 = 3;

/// The ABI version this library implements ([`RPS3_ABI_VERSION`]): what a
/// host compares with the header's before anything else.
#[unsafe(no_mangle)]
#[allow(unsafe_code)]
pub extern "C" fn rps3_abi_version() -> u32 {
    RPS3_ABI_VERSION
}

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
    /// `sizeof(rps3_drive)`.
    pub drive: u32,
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
        drive: size_of::<Rps3Drive>() as u32,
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

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
mod header {
    //! The header's `#define`d numbers are the library's.

    const HEADER: &str = include_str!("../include/rps3.h");

    fn defined(name: &str) -> i64 {
        let line = HEADER
            .lines()
            .find(|l| l.split_whitespace().take(2).eq(["#define", name]))
            .unwrap_or_else(|| panic!("{name} is not defined in rps3.h"));
        let value = line.split_whitespace().nth(2).unwrap();
        value
            .trim_matches(|c| c == '(' || c == ')')
            .parse()
            .unwrap()
    }

    #[test]
    fn the_headers_numbers_are_the_librarys() {
        use crate::*;
        let codes: [(&str, i64); 27] = [
            ("RPS3_OK", RPS3_OK.into()),
            ("RPS3_E_INVALID", RPS3_E_INVALID.into()),
            ("RPS3_E_LIMIT", RPS3_E_LIMIT.into()),
            ("RPS3_E_SINGULAR", RPS3_E_SINGULAR.into()),
            ("RPS3_E_NOT_CONVERGED", RPS3_E_NOT_CONVERGED.into()),
            ("RPS3_E_HANDLE", RPS3_E_HANDLE.into()),
            ("RPS3_E_FULL", RPS3_E_FULL.into()),
            ("RPS3_E_BUSY", RPS3_E_BUSY.into()),
            ("RPS3_E_FAULT", RPS3_E_FAULT.into()),
            ("RPS3_MODEL_THESIS", RPS3_MODEL_THESIS.into()),
            ("RPS3_MODEL_EXACT", RPS3_MODEL_EXACT.into()),
            ("RPS3_LAW_PID", RPS3_LAW_PID.into()),
            ("RPS3_LAW_CCS", RPS3_LAW_CCS.into()),
            ("RPS3_LAW_CCPM", RPS3_LAW_CCPM.into()),
            ("RPS3_KINEMATICS_SLOTS", KINEMATICS_SLOTS as i64),
            ("RPS3_CONTROLLER_SLOTS", CONTROLLER_SLOTS as i64),
            ("RPS3_LEG_SLOTS", LEG_SLOTS as i64),
            ("RPS3_FAULT_NONE", RPS3_FAULT_NONE.into()),
            ("RPS3_FAULT_MEASUREMENT", RPS3_FAULT_MEASUREMENT.into()),
            (
                "RPS3_FAULT_FORWARD_KINEMATICS",
                RPS3_FAULT_FORWARD_KINEMATICS.into(),
            ),
            ("RPS3_FAULT_REFERENCE", RPS3_FAULT_REFERENCE.into()),
            ("RPS3_FAULT_COMMAND", RPS3_FAULT_COMMAND.into()),
            ("RPS3_FAULT_PLANT", RPS3_FAULT_PLANT.into()),
            ("RPS3_OUTPUT_CONTROL", RPS3_OUTPUT_CONTROL.into()),
            ("RPS3_OUTPUT_POSITION", RPS3_OUTPUT_POSITION.into()),
            ("RPS3_OUTPUT_VELOCITY", RPS3_OUTPUT_VELOCITY.into()),
            ("RPS3_ABI_VERSION", RPS3_ABI_VERSION.into()),
        ];
        for (name, value) in codes {
            assert_eq!(defined(name), value, "{name}");
        }
    }
}
