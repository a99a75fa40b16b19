//! The reference scenarios (DESIGN §8): fleet files of this repository's
//! `examples/fleets/`, the one list the tools, benchmarks and tests run.

use std::path::{Path, PathBuf};

/// Names of the reference fleets (DESIGN §8), in presentation order; fleet `name`
/// is the file `examples/fleets/<name>.toml` ([`reference_fleet_path`]). They are
/// exactly the `.toml` files of that directory (checked by a test), so the Python
/// suite lists the directory instead of repeating the names.
pub const REFERENCE_FLEETS: [&str; 5] = ["paper-2", "paper-3", "paper-4", "dual-arm", "limits"];

/// The fleet file `examples/fleets/<name>.toml` of the source tree at `root` (any
/// name, reference fleet or not; the file need not exist). The root is an argument
/// so that no build path is compiled into the libraries that link this crate.
pub fn reference_fleet_path(root: &Path, name: &str) -> PathBuf {
    root.join("examples/fleets").join(format!("{name}.toml"))
}

#[cfg(test)]
mod tests {
    use super::{reference_fleet_path, REFERENCE_FLEETS};
    use std::path::{Path, PathBuf};

    fn root() -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
    }
    use std::collections::BTreeSet;

    #[test]
    fn the_list_is_the_directory() {
        let dir = reference_fleet_path(&root(), "x")
            .parent()
            .unwrap()
            .to_path_buf();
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
            assert!(reference_fleet_path(&root(), name).is_file(), "{name}");
        }
    }
}
