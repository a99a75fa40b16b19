//! C API: `comanip_init` / `comanip_step` / `comanip_step_external` and the getters,
//! both flavours, with arbitrary fleets, lengths, NULL pointers, times and
//! timestamps. See `comanip_fuzz::capi::case`.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    comanip_fuzz::capi::case(data);
});
