//! Shared by the test binaries that fly real PX4 SITL (`tests/px4_sitl.rs`, the twin tests of
//! `tests/hil/`): where the PX4 build is (read in place), and a PX4 tree that cannot fly.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

/// The prebuilt PX4 SITL tree `../shared/px4-sitl`; `None`, with a notice naming `test`,
/// when it is not there (the test then skips).
pub fn px4_dir(test: &str) -> Option<PathBuf> {
    let d = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/px4-sitl");
    if d.join("bin/px4").is_file() {
        Some(d)
    } else {
        eprintln!("{test}: skipped: no PX4 SITL build at {}", d.display());
        None
    }
}

/// A "PX4 tree" in `dir` whose px4 exits at once: every PX4 flight on it is a rig error.
pub fn broken_px4_tree(dir: &Path) -> PathBuf {
    use std::os::unix::fs::PermissionsExt;
    let root = dir.join("px4-broken");
    std::fs::create_dir_all(root.join("bin")).unwrap();
    std::fs::create_dir_all(root.join("etc/init.d-posix")).unwrap();
    std::fs::write(root.join("etc/init.d-posix/rcS"), "# not PX4\n").unwrap();
    let px4 = root.join("bin/px4");
    std::fs::write(&px4, "#!/bin/sh\necho 'this PX4 cannot fly'\nexit 7\n").unwrap();
    std::fs::set_permissions(&px4, std::fs::Permissions::from_mode(0o755)).unwrap();
    root
}
