//! rps3-core on a servo MCU, emulated: QEMU's MPS2 boards `mps2-an386`
//! (Cortex-M4F) and `mps2-an500` (Cortex-M7).
//!
//! On the MCU (`target_os = "none"`) each case of [`cases`] is run once for
//! its result values, once on a painted stack for its stack high-water mark,
//! and `n` times between two SysTick reads for its instruction count; the
//! lines go out by semihosting. On the host the same cases print their result
//! values only: `make firmware` compares the two, value by value.
//!
//! Counting: QEMU models no cycles. Under `-icount shift=0` virtual time
//! advances 1 ns per executed instruction, and SysTick (core clock, 25 MHz on
//! MPS2) counts virtual time, so one tick is a fixed number of instructions;
//! that number is measured, not assumed, on `cortex_m::asm::delay`'s loop
//! (`c + 1` iterations of two instructions).
//!
//! Output lines (space-separated):
//! `value PRECISION/CALL i BITS` (the value as f64 bits, hex), `count CASE INSTRUCTIONS_PER_CALL`,
//! `stack CASE BYTES`, `calibration INSTRUCTIONS_PER_TICK`, `done`.
#![cfg_attr(target_os = "none", no_std, no_main)]

mod cases;

#[cfg(target_os = "none")]
mod mcu;

#[cfg(not(target_os = "none"))]
fn main() {
    let Some(work) = cases::Workload::new() else {
        eprintln!("workload setup failed");
        std::process::exit(1);
    };
    for case in cases::Case::all() {
        for (i, v) in work.run(case, &mut work.fresh(case)).iter().enumerate() {
            let (p, c) = (case.precision_name(), case.call_name());
            println!("value {p}/{c} {i} {:016x}", v.to_bits());
        }
    }
    println!("done");
}
