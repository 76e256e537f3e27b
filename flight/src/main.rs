//! A flight build of the load controller for Cortex-M4F/M7 (`thumbv7em-none-eabihf`): no std,
//! no allocation, no runtime crate of a board (flight/link.x is the memory map). The calls it
//! measures are in src/lib.rs; this is the reset handler that runs them, as a control loop
//! would, and the vector table and panic handler that a bare-metal binary needs.

#![no_std]
#![no_main]

use core::hint::black_box;
use core::panic::PanicInfo;

use slung_flight::*;

extern "C" {
    static mut _sdata: u32;
    static mut _edata: u32;
    static _sidata: u32;
    static mut _sbss: u32;
    static mut _ebss: u32;
}

/// The reset handler: initialises RAM, builds the controllers, then runs the ten calls for
/// ever (a stand-in for the control loop).
#[no_mangle]
pub extern "C" fn slung_flight_reset() -> ! {
    // SAFETY: the linker script defines these symbols, word-aligned, .data in RAM with its
    // image at _sidata in flash and .bss after it; nothing has read RAM yet.
    unsafe {
        let mut dst = &raw mut _sdata;
        let mut src = &raw const _sidata;
        while dst < &raw mut _edata {
            dst.write_volatile(src.read());
            dst = dst.add(1);
            src = src.add(1);
        }
        let mut bss = &raw mut _sbss;
        while bss < &raw mut _ebss {
            bss.write_volatile(0);
            bss = bss.add(1);
        }
    }
    // The FPU is off at reset on a Cortex-M4F/M7: CP10 and CP11 full access in CPACR.
    // SAFETY: CPACR is the System Control Block register at this address on every ARMv7-M.
    unsafe {
        let cpacr = 0xE000_ED88 as *mut u32;
        cpacr.write_volatile(cpacr.read_volatile() | (0xF << 20));
        core::arch::asm!("dsb", "isb");
    }
    let ok = slung_flight_init();
    loop {
        black_box(ok);
        black_box(&SLUNG_FLIGHT_EXPECTED_BITS);
        #[cfg(feature = "team")]
        black_box(&SLUNG_FLIGHT_TEAM_EXPECTED_BITS);
        for case in 0..CASES.len() {
            black_box(slung_flight_gen_c3_f32(black_box(case)));
            black_box(slung_flight_gen_linear_f32(black_box(case)));
            black_box(slung_flight_runtime_c3_f64(black_box(case)));
            black_box(slung_flight_runtime_linear_f64(black_box(case)));
            black_box(slung_flight_gen_lq_c5_rates_f32(black_box(case)));
            black_box(slung_flight_gen_lq_c5_torque_f32(black_box(case)));
            black_box(slung_flight_gen_lq_smooth_rates_f32(black_box(case)));
            black_box(slung_flight_gen_lq_smooth_torque_f32(black_box(case)));
            black_box(slung_flight_estimator_period_f64(black_box(case)));
            black_box(slung_flight_gen_estimator_models_f32(black_box(case)));
            #[cfg(feature = "team")]
            black_box(slung_flight_gen_team_n3_c5_rates_f32(black_box(case)));
        }
    }
}

#[link_section = ".vector_table.reset"]
#[used]
static RESET_VECTOR: extern "C" fn() -> ! = slung_flight_reset;

#[panic_handler]
fn panic(_: &PanicInfo) -> ! {
    loop {
        core::hint::spin_loop();
    }
}
