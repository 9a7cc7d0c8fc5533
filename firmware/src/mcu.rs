//! The MCU side: reset entry, SysTick counting, stack painting, semihosting
//! output, and exits that end QEMU on a panic or a hard fault (without them
//! a fault would hang the emulator).
//!
//! This harness is not the firmware crate: it needs raw memory access to
//! paint and read the stack below the stack pointer (the one `unsafe` here,
//! in [`paint_and_measure`]); `rps3-core` itself stays `forbid(unsafe_code)`.

use crate::cases::{Case, Slot, Workload};
use core::hint::black_box;
use cortex_m::peripheral::{syst::SystClkSource, SYST};
use cortex_m_rt::{entry, exception, ExceptionFrame};
use cortex_m_semihosting::{debug, hprintln};

/// SysTick is 24 bits: every counted interval stays below this many ticks.
const SYSTICK_MAX: u32 = 0x00FF_FFFF;
/// Bytes of stack painted below the current stack pointer.
const PAINT_BYTES: usize = 32 * 1024;
/// Paint pattern.
const PAINT: u32 = 0xC0FF_EE55;
/// Instructions counted per case (calls × instructions per call), about.
const TARGET_INSTRUCTIONS: u32 = 20_000_000;

fn ticks(f: &mut dyn FnMut()) -> u32 {
    let start = SYST::get_current();
    f();
    let end = SYST::get_current();
    // SysTick counts down; one interval never wraps (kept below SYSTICK_MAX).
    start.wrapping_sub(end) & SYSTICK_MAX
}

/// Instructions per SysTick tick, from `asm::delay`'s loop: `delay(c)` runs
/// `c + 1` iterations of `subs; bne`, two instructions each.
fn calibrate() -> f64 {
    const N: u32 = 4_000_000;
    let long = ticks(&mut || cortex_m::asm::delay(black_box(N)));
    let short = ticks(&mut || cortex_m::asm::delay(black_box(0)));
    (2.0 * f64::from(N)) / f64::from(long.saturating_sub(short).max(1))
}

/// Instructions of one call of `case` (the copy of its controller subtracted).
fn count(work: &Workload, case: Case, per_tick: f64) -> f64 {
    // One call first, to size the repeat count.
    let mut k = work.fresh(case);
    let once = ticks(&mut || {
        black_box(work.run(case, &mut k));
    });
    let per_call = (f64::from(once.max(1)) * per_tick).max(1.0);
    let n = ((f64::from(TARGET_INSTRUCTIONS) / per_call) as u32).clamp(4, 100_000);
    let measured = ticks(&mut || {
        for _ in 0..n {
            let mut k = black_box(work.fresh(case));
            black_box(work.run(case, &mut k));
        }
    });
    let baseline = ticks(&mut || {
        for _ in 0..n {
            let mut k = black_box(work.fresh(case));
            black_box(&mut k);
        }
    });
    (f64::from(measured) - f64::from(baseline)) * per_tick / f64::from(n)
}

/// Stack bytes used by one call of `case`, below the caller's frame: paint
/// `PAINT_BYTES` below the stack pointer, run the call, find the deepest
/// word that changed.
#[inline(never)]
fn paint_and_measure(work: &Workload, case: Case) -> usize {
    let mut k = work.fresh(case);
    let sp = cortex_m::register::msp::read() as usize;
    // Leave this function's own frame (and a margin) alone.
    let top = (sp - 256) & !3;
    let bottom = top - PAINT_BYTES;
    // SAFETY: [bottom, top) is RAM below the live stack (the stack grows
    // down from the top of the 4 MiB RAM; the workload's statics sit at its
    // bottom), not referenced by anything; written and read as plain words.
    unsafe {
        let mut a = bottom;
        while a < top {
            core::ptr::write_volatile(a as *mut u32, PAINT);
            a += 4;
        }
    }
    black_box(run_once(work, case, &mut k));
    let mut deepest = top;
    // SAFETY: as above.
    unsafe {
        let mut a = bottom;
        while a < top {
            if core::ptr::read_volatile(a as *const u32) != PAINT {
                deepest = a;
                break;
            }
            a += 4;
        }
    }
    top - deepest
}

#[inline(never)]
fn run_once(work: &Workload, case: Case, k: &mut Slot) -> f64 {
    work.run(case, k)[0]
}

#[entry]
fn main() -> ! {
    let Some(peripherals) = cortex_m::Peripherals::take() else {
        fail("peripherals taken");
    };
    let mut syst = peripherals.SYST;
    syst.set_clock_source(SystClkSource::Core);
    syst.set_reload(SYSTICK_MAX);
    syst.clear_current();
    syst.enable_counter();

    let per_tick = calibrate();
    hprintln!("calibration {}", per_tick);
    let Some(work) = Workload::new() else {
        fail("workload setup failed");
    };
    for case in Case::all() {
        let (p, c) = (case.precision_name(), case.call_name());
        for (i, v) in work.run(case, &mut work.fresh(case)).iter().enumerate() {
            hprintln!("value {}/{} {} {:016x}", p, c, i, v.to_bits());
        }
        hprintln!("stack {}/{} {}", p, c, paint_and_measure(&work, case));
        hprintln!("count {}/{} {:.0}", p, c, count(&work, case, per_tick));
    }
    hprintln!("done");
    debug::exit(debug::EXIT_SUCCESS);
    #[allow(clippy::empty_loop)]
    loop {}
}

fn fail(why: &str) -> ! {
    hprintln!("error {}", why);
    debug::exit(debug::EXIT_FAILURE);
    #[allow(clippy::empty_loop)]
    loop {}
}

#[panic_handler]
fn panic(info: &core::panic::PanicInfo) -> ! {
    hprintln!("error panic {}", info);
    debug::exit(debug::EXIT_FAILURE);
    #[allow(clippy::empty_loop)]
    loop {}
}

#[exception]
unsafe fn HardFault(frame: &ExceptionFrame) -> ! {
    hprintln!("error hard fault at pc {:#x}", frame.pc());
    debug::exit(debug::EXIT_FAILURE);
    #[allow(clippy::empty_loop)]
    loop {}
}
