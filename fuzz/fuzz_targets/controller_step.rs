//! Controller step: arbitrary configuration, states, time and reference, in f64
//! and f32. Property: no panic; `Ok` → finite commands within the documented
//! bounds (robust limits, steering limit, the K1 cap of ẋ_ref); `Err` → zeroed
//! commands. See `comanip_fuzz::check_step`.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    comanip_fuzz::controller_case(data);
});
