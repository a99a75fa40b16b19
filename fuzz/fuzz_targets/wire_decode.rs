//! Wire format: arbitrary (optionally re-sealed) bytes as a reference or report, then a
//! robot controller's step from a decoded reference. See `comanip_fuzz::wire::case`.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    comanip_fuzz::wire::case(data);
});
