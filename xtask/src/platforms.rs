//! `cargo xtask test platforms`: see `tests/test_platforms.py`.
use std::path::Path;

/// Runs the platform checks on the FMUs of [`crate::fmu::prepare`].
pub fn test(root: &Path) -> Result<(), String> {
    crate::fmu::pytest(root, &[crate::fmu::PLATFORM_TESTS], false)
}
