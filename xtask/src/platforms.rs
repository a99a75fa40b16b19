//! `cargo xtask test platforms`: the shipped linux64 and win64 binaries run by a
//! small C master (win64 under wine) and checked for what they need and carry
//! (`tests/test_platforms.py`), on the FMUs [`crate::fmu::prepare`] builds once.
use std::path::Path;

/// Runs the platform checks (printing their figures).
pub fn test(root: &Path) -> Result<(), String> {
    crate::fmu::pytest(root, &["-s", crate::fmu::PLATFORM_TESTS], false)
}
