//! The `paper-4` closed loop (controller + RK4 plant, both in `f32`) on a Cortex-M
//! under QEMU, reporting through semihosting.
//!
//! The fleet's configuration is generated at build time from the fleet file
//! (`build.rs`): the loader's `FleetConfig<f64>` cast to `f32` by the same
//! `FleetConfig::cast` the host's `comanip_fleet::simulate_config::<f32>` calls,
//! so both run the same arithmetic on the same bits; step `k`'s time, `fleet::time(k)`,
//! is generated there too, with the host loop's bits.
//!
//! Output (one `key value…` per line, numbers as hexadecimal bit patterns or
//! decimal integers, no `core::fmt`):
//! `fleet`, `m`, `steps`, `hash` (`comanip_core::digest::Fnv1a64` over every step's
//! end-effector positions, commands, V and status bits), `ee <i> <x> <y> <z>` (final
//! step's end-effectors),
//! `ticks_step`, `ticks_plant`, `ticks_base` (SysTick ticks summed over the
//! steps: controller step, plant step, empty timed region), `stack` (worst stack
//! depth in bytes, by painting), `status ok|fail`. Exit status 0 on success.
//!
//! With QEMU's `-icount shift=0` one instruction is 1 ns and SysTick (25 MHz core
//! clock on the MPS2 boards) ticks every 40 instructions.
//!
//! The shipped code is panic-free: the binary links `panic-halt` and the host check
//! (`cargo xtask test`) finds no `core::panicking` symbol in it.
#![no_std]
#![no_main]

use comanip_core::digest::Fnv1a64;
use comanip_core::{Controller, FleetConfig, Output, Plant};
use core::mem::MaybeUninit;
use cortex_m::peripheral::syst::SystClkSource;
use cortex_m::peripheral::SYST;
use cortex_m_rt::entry;
use cortex_m_semihosting::{debug, hio};
use panic_halt as _;

mod fleet {
    include!(concat!(env!("OUT_DIR"), "/fleet.rs"));
}

/// A fixed line buffer (no allocation, no `core::fmt`). Its methods stay out of line:
/// inlined at each of their dozen calls they cost ≈ 6 KB of flash, outside the timed step.
struct Line {
    buf: [u8; 160],
    len: usize,
}

impl Line {
    fn new() -> Self {
        Line {
            buf: [0; 160],
            len: 0,
        }
    }
    /// Appends byte `b` (dropped when the line is full). Out of line, it is the one
    /// call in the loops below, which the compiler then leaves rolled.
    #[inline(never)]
    fn push(&mut self, b: u8) {
        if let Some(slot) = self.buf.get_mut(self.len) {
            *slot = b;
            self.len += 1;
        }
    }
    #[inline(never)]
    fn str(&mut self, s: &str) -> &mut Self {
        for &b in s.as_bytes() {
            self.push(b);
        }
        self
    }
    /// The low `digits` hexadecimal digits of `v`, most significant first.
    #[inline(never)]
    fn hex(&mut self, v: u64, digits: u32) -> &mut Self {
        for i in (0..digits.min(16)).rev() {
            let d = ((v >> (4 * i)) & 0xf) as u8;
            self.push(if d < 10 { b'0' + d } else { b'a' + d - 10 });
        }
        self
    }
    /// `v` in decimal. Long division by 10 over four 16-bit limbs in `u32`s: no
    /// 64-bit division routine is linked (on the M4F it was ≈ 1 KB, and the 20-digit
    /// loop, unrolled around its calls, ≈ 1.7 KB more).
    #[inline(never)]
    fn dec(&mut self, v: u64) -> &mut Self {
        let mut limbs = [
            (v >> 48) as u32,
            (v >> 32) as u32 & 0xffff,
            (v >> 16) as u32 & 0xffff,
            v as u32 & 0xffff,
        ];
        let mut s = [0u8; 20];
        let mut n = 0;
        loop {
            let mut r = 0u32;
            for l in limbs.iter_mut() {
                let x = (r << 16) | *l;
                *l = x / 10;
                r = x % 10;
            }
            if let Some(c) = s.get_mut(n) {
                *c = b'0' + r as u8;
                n += 1;
            }
            if limbs.iter().fold(0, |a, l| a | l) == 0 {
                break;
            }
        }
        for &b in s.iter().take(n).rev() {
            self.push(b);
        }
        self
    }
    #[inline(never)]
    fn emit(&mut self, out: &mut hio::HostStream) {
        self.str("\n");
        let _ = out.write_all(self.buf.get(..self.len).unwrap_or(&[]));
        self.len = 0;
    }
}

/// Ticks elapsed on the 24-bit down-counting SysTick between two readings.
#[inline(always)]
fn elapsed(before: u32, after: u32) -> u64 {
    u64::from(before.wrapping_sub(after) & 0x00ff_ffff)
}

#[inline(always)]
fn now() -> u32 {
    SYST::get_current()
}

/// Worst stack depth: the lowest word below the stack top that is no longer the
/// `paint-stack` pattern of cortex-m-rt.
fn stack_used() -> u32 {
    extern "C" {
        static _stack_start: u32;
        static _stack_end: u32;
    }
    let top = core::ptr::addr_of!(_stack_start) as usize;
    let bottom = core::ptr::addr_of!(_stack_end) as usize;
    let mut p = bottom;
    while p < top {
        // SAFETY: `p` is word-aligned inside the RAM region reserved for the stack.
        let w = unsafe { core::ptr::read_volatile(p as *const u32) };
        if w != 0xcccc_cccc {
            break;
        }
        p += 4;
    }
    (top - p) as u32
}

#[entry]
fn main() -> ! {
    // Built before `run`'s frame (output buffers) exists: the construction
    // temporaries and the closed loop never share the stack.
    let ok = match setup() {
        Some((ctl, plant)) => run(ctl, plant),
        None => false,
    };
    debug::exit(if ok {
        debug::EXIT_SUCCESS
    } else {
        debug::EXIT_FAILURE
    });
    loop {
        cortex_m::asm::wfi();
    }
}

/// The external interrupt vectors after the 16 of the core: 32, the NVIC's size on both
/// boards (MPS2-AN386 in QEMU, the micro:bit's nRF51). No device interrupt is enabled,
/// each goes to cortex-m-rt's default handler. (Without its `device` feature the crate
/// links 240 on ARMv7-M, 832 B more flash.)
#[link_section = ".vector_table.interrupts"]
#[no_mangle]
static __INTERRUPTS: [unsafe extern "C" fn(); 32] = [DefaultHandler; 32];

extern "C" {
    /// cortex-m-rt's default exception handler (its linker script provides it).
    fn DefaultHandler();
}

/// The controller, with the fewest solves that serve the fleet's robots (no code for
/// the others is linked; DESIGN §4.8).
type FleetController = Controller<f32, { fleet::SHAPES }>;

/// The plant of the closed loop: it reads the fleet's configuration where it is, in
/// flash (no RAM copy; the controller keeps its own, [`Controller::with_shapes_in`]).
type FlashPlant = Plant<f32, &'static FleetConfig<f32>>;

/// The controller and the plant, validated, in static RAM (`.bss`). The controller
/// is built in place by `with_shapes_in` (the configuration copied from flash into
/// its slot: no by-value configuration or `Result` on the stack); the plant, without
/// a configuration of its own, is small enough to be built and then moved there.
static mut CTL: MaybeUninit<FleetController> = MaybeUninit::uninit();
static mut PLANT: MaybeUninit<FlashPlant> = MaybeUninit::uninit();

#[inline(never)]
fn setup_controller() -> Option<&'static mut FleetController> {
    // SAFETY: called once, before any reference to CTL exists (single core, no
    // interrupts use it).
    let slot = unsafe { &mut *core::ptr::addr_of_mut!(CTL) };
    FleetController::with_shapes_in(slot, &fleet::FLEET).ok()
}

#[inline(never)]
fn setup_plant() -> Option<&'static mut FlashPlant> {
    // SAFETY: as for CTL.
    let slot = unsafe { &mut *core::ptr::addr_of_mut!(PLANT) };
    Some(slot.write(Plant::with_config(&fleet::FLEET, 1).ok()?))
}

fn setup() -> Option<(&'static mut FleetController, &'static mut FlashPlant)> {
    Some((setup_controller()?, setup_plant()?))
}

#[inline(never)]
fn run(ctl: &mut FleetController, plant: &mut FlashPlant) -> bool {
    let Ok(mut out) = hio::hstdout() else {
        return false;
    };
    let Some(cp) = cortex_m::Peripherals::take() else {
        return false;
    };
    let mut syst = cp.SYST;
    syst.set_clock_source(SystClkSource::Core);
    syst.set_reload(0x00ff_ffff);
    syst.clear_current();
    syst.enable_counter();

    let cfg: &FleetConfig<f32> = &fleet::FLEET;
    let m = cfg.n_ee();
    let n_robots = cfg.n_robots;
    let mut line = Line::new();
    line.str("fleet ").str(fleet::NAME).emit(&mut out);
    line.str("m ").dec(m as u64).emit(&mut out);
    line.str("steps ")
        .dec(u64::from(fleet::STEPS))
        .emit(&mut out);

    let dt = fleet::STEP as f32;
    let mut o: Output<f32> = Output::zero();
    let mut hash = Fnv1a64::new();
    let (mut t_step, mut t_plant, mut t_base) = (0u64, 0u64, 0u64);
    let mut ok = true;
    let n = fleet::STEPS;
    #[cfg(feature = "profile")]
    let mut prof = [0u64; 4];
    for k in 0..=n {
        let t = fleet::time(k);
        let a = now();
        let b = now();
        t_base += elapsed(a, b);
        let a = now();
        let r = ctl.step(t, plant.states(), None, &mut o);
        let b = now();
        t_step += elapsed(a, b);
        if r.is_err() {
            ok = false;
            break;
        }
        hash.output(&o, m, n_robots);
        #[cfg(feature = "profile")]
        profile::layers(ctl, t, plant.states(), &mut prof);
        if k < n {
            let a = now();
            let r = plant.step(&o.commands, dt);
            let b = now();
            t_plant += elapsed(a, b);
            if r.is_err() {
                ok = false;
                break;
            }
        }
    }
    line.str("hash ").hex(hash.value(), 16).emit(&mut out);
    for (i, h) in o.ee.iter().take(m).enumerate() {
        line.str("ee ").dec(i as u64);
        for &x in h {
            line.str(" ").hex(u64::from(x.to_bits()), 8);
        }
        line.emit(&mut out);
    }
    line.str("ticks_step ").dec(t_step).emit(&mut out);
    line.str("ticks_plant ").dec(t_plant).emit(&mut out);
    line.str("ticks_base ").dec(t_base).emit(&mut out);
    #[cfg(feature = "profile")]
    for (name, v) in ["kinematics", "formation_law", "min_eig_3x3", "sin_cos_x16"]
        .iter()
        .zip(prof)
    {
        line.str("ticks_").str(name).str(" ").dec(v).emit(&mut out);
    }
    line.str("stack ")
        .dec(u64::from(stack_used()))
        .emit(&mut out);
    line.str(if ok { "status ok" } else { "status fail" })
        .emit(&mut out);
    ok
}

/// Per-layer timing (feature `profile`): forward kinematics, formation law, one
/// 3×3 Jacobi eigenvalue and 16 `sin_cos` calls, each on the step's inputs.
#[cfg(feature = "profile")]
mod profile {
    use super::FleetController;
    use super::{elapsed, now};
    use comanip_core::robot::fleet_kinematics;
    use comanip_core::{Output, RobotState, MAX_EE};

    pub fn layers(ctl: &FleetController, t: f32, st: &[RobotState<f32>], acc: &mut [u64; 4]) {
        let cfg = ctl.config();
        let mut kin = [None; MAX_EE];
        let a = now();
        let m = fleet_kinematics(cfg, st, &mut kin);
        let b = now();
        acc[0] += elapsed(a, b);
        let mut h = [[0.0f32; 3]; MAX_EE];
        for (x, k) in h.iter_mut().zip(kin.iter()).take(m) {
            if let Some(k) = k {
                *x = k.h;
            }
        }
        let mut o = Output::zero();
        let mut xr = [[0.0f32; 3]; MAX_EE];
        let a = now();
        let _ = core::hint::black_box(ctl.formation_law(t, &h, None, &mut o, &mut xr));
        let b = now();
        acc[1] += elapsed(a, b);
        let q = core::hint::black_box(st[0].q[0][1]);
        let mat = nalgebra::Matrix3::new(1.0 + q, 0.2, 0.1, 0.2, 0.8, 0.05 * q, 0.1, 0.05 * q, 0.3);
        let a = now();
        let e = comanip_core::linalg::min_eigenvalue(core::hint::black_box(&mat));
        let b = now();
        core::hint::black_box(e);
        acc[2] += elapsed(a, b);
        let a = now();
        let mut s = 0.0f32;
        for i in 0..16 {
            let (x, y) = comanip_core::Real::sin_cos(core::hint::black_box(q + i as f32));
            s += x + y;
        }
        let b = now();
        core::hint::black_box(s);
        acc[3] += elapsed(a, b);
    }
}
