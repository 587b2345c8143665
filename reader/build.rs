//! Build script: embeds the bundled ROS 2 message definitions
//! (`data/msgs/<pkg>/<Type>.msg`) as a sorted table of `include_str!`
//! entries in `$OUT_DIR/msgdefs.rs`, read by `src/msgdefs.rs`.
//!
//! A build script rather than the `include_dir` crate: no dependency, the
//! table is a plain sorted `&[(&str, &str)]` (binary search, no runtime
//! walk), and `rerun-if-changed` on the directory makes cargo rebuild when a
//! file is added, not only when one changes.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

fn main() {
    let manifest =
        PathBuf::from(std::env::var_os("CARGO_MANIFEST_DIR").expect("CARGO_MANIFEST_DIR"));
    let root = manifest.join("..").join("data").join("msgs");
    println!("cargo:rerun-if-changed={}", root.display());
    let mut entries = Vec::new();
    collect(&root, &mut entries);
    entries.sort();
    let mut out = String::from(
        "/// Bundled definitions: (`pkg/msg/Type`, the `.msg` source), sorted by name.\n\
         pub(crate) const BUNDLED: &[(&str, &str)] = &[\n",
    );
    for (name, path) in &entries {
        let _ = writeln!(
            out,
            "    ({name:?}, include_str!({:?})),",
            path.display().to_string()
        );
    }
    out.push_str("];\n");
    let dest = PathBuf::from(std::env::var_os("OUT_DIR").expect("OUT_DIR")).join("msgdefs.rs");
    std::fs::write(&dest, out).expect("write msgdefs.rs");
}

/// `<pkg>/<Type>.msg` files directly under `root/<pkg>/`, as (`pkg/msg/Type`, path).
fn collect(root: &Path, entries: &mut Vec<(String, PathBuf)>) {
    let Ok(pkgs) = std::fs::read_dir(root) else {
        return;
    };
    for pkg in pkgs.flatten() {
        let pkg_path = pkg.path();
        let Some(pkg_name) = pkg.file_name().to_str().map(str::to_owned) else {
            continue;
        };
        let Ok(files) = std::fs::read_dir(&pkg_path) else {
            continue;
        };
        for f in files.flatten() {
            let p = f.path();
            if p.extension().is_some_and(|e| e == "msg") && p.is_file() {
                if let Some(stem) = p.file_stem().and_then(|s| s.to_str()) {
                    let abs = p.canonicalize().unwrap_or(p.clone());
                    entries.push((format!("{pkg_name}/msg/{stem}"), abs));
                }
            }
        }
    }
}
