//! The ROS 2 message definitions the analyzer knows without the log: the
//! bundled Jazzy set (`data/msgs/`, embedded at compile time by
//! `build.rs`) and the directories of `--msg-path`, searched first.
//!
//! Owns: finding a type's `.msg` source (`DIR/<pkg>/msg/<Type>.msg`, as
//! ROS's `share/`, or flat `DIR/<pkg>/<Type>.msg`; then the bundled file)
//! and building its full `ros2msg` schema text with every dependency
//! ([`crate::schema::schema_text`]). Used for rosbag2 sqlite3 bags
//! that keep no definitions (Humble and earlier).
//!
//! Does not own: parsing the text ([`crate::ros2msg`]).
//!
//! Also owns the one spelling of type names used for lookups and matching
//! ([`full_name`]): rosbag2 bags from Dashing to Foxy name types `pkg/Type`,
//! later ones `pkg/msg/Type`; both find the same definition, while every
//! command prints the name as the bag has it.
//!
//! Type names come from the log (hostile): a name is looked up on disk only
//! when its package and type are plain identifiers (`[A-Za-z0-9_]+`), and a
//! file is read only up to [`MAX_MSG_BYTES`].

use std::borrow::Cow;
use std::collections::HashMap;
use std::io::Read as _;
use std::path::{Path, PathBuf};

use crate::schema::{schema_text, SchemaError};

include!(concat!(env!("OUT_DIR"), "/msgdefs.rs"));

/// Largest `.msg` file read from a `--msg-path` directory, bytes.
pub const MAX_MSG_BYTES: u64 = 1 << 20;

/// Most distinct types one schema text may pull in (a bound on the lookups).
const MAX_TYPES: usize = 4096;

/// `type_name` as a full name: `pkg/Type` (Dashing to Foxy, ROS 1) is
/// `pkg/msg/Type`; any other name (`pkg/msg/Type`, `pkg/srv/Type_Event`,
/// something malformed) is returned as it is.
pub fn full_name(type_name: &str) -> Cow<'_, str> {
    let ident =
        |s: &str| !s.is_empty() && s.bytes().all(|b| b.is_ascii_alphanumeric() || b == b'_');
    match type_name.split_once('/') {
        Some((pkg, ty)) if ident(pkg) && ident(ty) => Cow::Owned(format!("{pkg}/msg/{ty}")),
        _ => Cow::Borrowed(type_name),
    }
}

/// The bundled `.msg` source of `type_name` (`pkg/msg/Type`).
pub fn bundled(type_name: &str) -> Option<&'static str> {
    BUNDLED
        .binary_search_by(|(name, _)| (*name).cmp(type_name))
        .ok()
        .and_then(|i| BUNDLED.get(i))
        .map(|(_, src)| *src)
}

/// Full names (`pkg/msg/Type`) of every bundled type, sorted.
pub fn bundled_names() -> impl Iterator<Item = &'static str> {
    BUNDLED.iter().map(|(name, _)| *name)
}

/// Why a type's schema text could not be built.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum DefinitionError {
    /// A definition is missing or does not read (see [`SchemaError`]).
    #[error("{0}")]
    Schema(#[from] SchemaError),
    /// A `--msg-path` file could not be read.
    #[error("{}: {reason}", path.display())]
    File {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        reason: String,
    },
    /// The type pulls in more than [`MAX_TYPES`] types.
    #[error("{type_name}: more than {MAX_TYPES} types in its definition")]
    TooManyTypes {
        /// The top-level type.
        type_name: String,
    },
}

/// The full `ros2msg` schema text of `type_name` (`pkg/msg/Type`, or
/// `pkg/Type` as the oldest bags spell it): each definition from the first
/// of `msg_path` that has it, else the bundled set.
pub fn schema_for(type_name: &str, msg_path: &[PathBuf]) -> Result<String, DefinitionError> {
    let full = full_name(type_name);
    let type_name = full.as_ref();
    if msg_path.is_empty() {
        return Ok(schema_text(type_name, bundled)?);
    }
    // Files found on the msg path (None: not there, use the bundled one).
    let mut found: HashMap<String, Option<String>> = HashMap::new();
    loop {
        let asked = std::cell::RefCell::new(Vec::<String>::new());
        let result = schema_text(type_name, |name| match found.get(name) {
            Some(Some(src)) => Some(src.as_str()),
            Some(None) => bundled(name),
            None => {
                asked.borrow_mut().push(name.to_owned());
                None
            }
        });
        let asked = asked.into_inner();
        if asked.is_empty() {
            return Ok(result?);
        }
        for name in asked {
            if found.len() >= MAX_TYPES {
                return Err(DefinitionError::TooManyTypes {
                    type_name: type_name.to_owned(),
                });
            }
            let src = find_on_path(&name, msg_path)?;
            found.insert(name, src);
        }
    }
}

/// The source of `type_name` in the first directory of `msg_path` that has it.
fn find_on_path(type_name: &str, msg_path: &[PathBuf]) -> Result<Option<String>, DefinitionError> {
    let ident =
        |s: &str| !s.is_empty() && s.bytes().all(|b| b.is_ascii_alphanumeric() || b == b'_');
    let (pkg, typ) = match type_name.split('/').collect::<Vec<_>>()[..] {
        [pkg, "msg", typ] if ident(pkg) && ident(typ) => (pkg, typ),
        _ => return Ok(None),
    };
    let file = format!("{typ}.msg");
    for dir in msg_path {
        for candidate in [
            dir.join(pkg).join("msg").join(&file),
            dir.join(pkg).join(&file),
        ] {
            if candidate.is_file() {
                return read_limited(&candidate).map(Some);
            }
        }
    }
    Ok(None)
}

fn read_limited(path: &Path) -> Result<String, DefinitionError> {
    let err = |reason: String| DefinitionError::File {
        path: path.to_owned(),
        reason,
    };
    let f = std::fs::File::open(path).map_err(|e| err(e.to_string()))?;
    let mut bytes = Vec::new();
    f.take(MAX_MSG_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| err(e.to_string()))?;
    if bytes.len() as u64 > MAX_MSG_BYTES {
        return Err(err(format!(
            "larger than {MAX_MSG_BYTES} bytes, not a .msg file"
        )));
    }
    String::from_utf8(bytes).map_err(|_| err("not UTF-8".into()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_bundled_type_builds() {
        let names: Vec<_> = bundled_names().collect();
        assert!(names.len() >= 140, "{}", names.len());
        assert!(names.windows(2).all(|w| w[0] < w[1]), "sorted, no repeats");
        for name in names {
            let text = schema_for(name, &[]).unwrap_or_else(|e| panic!("{name}: {e}"));
            assert!(!text.is_empty() || name.ends_with("/Empty"), "{name}");
        }
    }

    #[test]
    fn recorder_files_are_the_same_bytes() {
        for name in crate::schema::bundled_type_names() {
            assert_eq!(
                bundled(name),
                crate::schema::bundled_definition(name),
                "{name}"
            );
        }
    }

    #[test]
    fn oldest_spelling_finds_the_same_definition() {
        assert_eq!(
            full_name("sensor_msgs/JointState"),
            "sensor_msgs/msg/JointState"
        );
        for same in [
            "sensor_msgs/msg/JointState",
            "pkg/srv/X_Event",
            "../x/y",
            "a/",
            "/b",
        ] {
            assert_eq!(full_name(same), same);
        }
        assert_eq!(
            schema_for("sensor_msgs/JointState", &[]).unwrap(),
            schema_for("sensor_msgs/msg/JointState", &[]).unwrap()
        );
        let dir = tempfile::tempdir().unwrap();
        std::fs::create_dir_all(dir.path().join("test_msgs/msg")).unwrap();
        std::fs::write(
            dir.path().join("test_msgs/msg/Basic.msg"),
            "int8 x\ntest_msgs/Inner i\n",
        )
        .unwrap();
        std::fs::write(dir.path().join("test_msgs/msg/Inner.msg"), "bool b\n").unwrap();
        let text = schema_for("test_msgs/Basic", &[dir.path().to_owned()]).unwrap();
        assert!(text.ends_with("MSG: test_msgs/Inner\nbool b\n"), "{text}");
    }

    #[test]
    fn msg_path_comes_first_in_both_layouts() {
        let dir = tempfile::tempdir().unwrap();
        let share = dir.path().join("share");
        std::fs::create_dir_all(share.join("my_pkg/msg")).unwrap();
        std::fs::write(
            share.join("my_pkg/msg/Thing.msg"),
            "std_msgs/Header header\nLocal l\n",
        )
        .unwrap();
        let flat = dir.path().join("flat");
        std::fs::create_dir_all(flat.join("my_pkg")).unwrap();
        std::fs::write(flat.join("my_pkg/Local.msg"), "int8 x\n").unwrap();
        // A std_msgs/Header of our own shadows the bundled one.
        std::fs::create_dir_all(flat.join("std_msgs")).unwrap();
        std::fs::write(flat.join("std_msgs/Header.msg"), "uint32 seq\n").unwrap();
        let text = schema_for("my_pkg/msg/Thing", &[share, flat]).unwrap();
        let sep = "=".repeat(80);
        assert_eq!(
            text,
            format!("std_msgs/Header header\nmy_pkg/Local l\n{sep}\nMSG: std_msgs/Header\nuint32 seq\n{sep}\nMSG: my_pkg/Local\nint8 x\n")
        );
        let missing = schema_for("my_pkg/msg/Nope", &[dir.path().to_owned()]).unwrap_err();
        assert!(missing.to_string().contains("my_pkg/msg/Nope"), "{missing}");
        // A hostile name is not looked up on disk.
        assert!(schema_for("../../etc/msg/passwd", &[dir.path().to_owned()]).is_err());
    }
}
