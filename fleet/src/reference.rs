//! The reference scenarios (DESIGN §8): fleet files of this repository's
//! `examples/fleets/`, the one list the tools, benchmarks and tests run.

use std::path::PathBuf;

/// Names of the reference fleets (DESIGN §8), in presentation order; fleet `name`
/// is the file `examples/fleets/<name>.toml` ([`reference_fleet_path`]). They are
/// exactly the `.toml` files of that directory (checked by a test), so the Python
/// suite lists the directory instead of repeating the names.
pub const REFERENCE_FLEETS: [&str; 4] = ["paper-2", "paper-3", "paper-4", "dual-arm"];

/// The fleet file `examples/fleets/<name>.toml` of the source tree this crate was
/// built from (any name, reference fleet or not; the file need not exist).
pub fn reference_fleet_path(name: &str) -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../examples/fleets"))
        .join(format!("{name}.toml"))
}

#[cfg(test)]
mod tests {
    use super::{reference_fleet_path, REFERENCE_FLEETS};
    use std::collections::BTreeSet;

    #[test]
    fn the_list_is_the_directory() {
        let dir = reference_fleet_path("x").parent().unwrap().to_path_buf();
        let on_disk: BTreeSet<String> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|x| x == "toml"))
            .map(|p| p.file_stem().unwrap().to_string_lossy().into_owned())
            .collect();
        let listed: BTreeSet<String> = REFERENCE_FLEETS.iter().map(|s| s.to_string()).collect();
        assert_eq!(listed.len(), REFERENCE_FLEETS.len(), "duplicate names");
        assert_eq!(listed, on_disk, "{}", dir.display());
        for name in REFERENCE_FLEETS {
            assert!(reference_fleet_path(name).is_file(), "{name}");
        }
    }
}
