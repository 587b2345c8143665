//! File names from topics and run names: the one mapping every command that
//! names files after what it read uses (`export`'s tables, the figures of
//! `figures` and `report`), so that no two inputs share a file.
//!
//! [`unique_stems`] maps entries (a key that identifies each: the topic, or
//! the log's path; and the name wanted: the topic, or the run's name) to
//! file stems that are
//! - safe: ASCII letters, digits, `-` and `_` only (every other character
//!   becomes `_`, the leading `/` of a topic goes), so a name cannot leave
//!   the output directory (`/../../up` -> `______up`);
//! - readable: a name that collides with nothing keeps its plain stem
//!   (`/a_b` -> `a_b`, `/joint_states` -> `joint_states`);
//! - one-to-one ignoring case, for case-insensitive file systems (macOS,
//!   Windows): every entry of a set whose plain stems are equal ignoring
//!   case (`/a/b`, `/a_b`, `/a/B`), every stem longer than [`STEM_MAX`]
//!   (cut to fit) and every stem Windows reserves (`con`, `nul`, `com1`...)
//!   gets the disambiguator `~` and the CRC-32 of its key in 8 lowercase
//!   hex digits (`/a/b` -> `a_b~21a0f97a`). The plain stems never hold `~`, so these
//!   cannot meet a plain stem; should two keys of a set share a CRC (or a
//!   key be given twice), the later ones in key order get `~2`, `~3`...
//!   besides;
//! - short: at most [`STEM_MAX`] bytes, which leaves room within the file
//!   systems' 255-byte name limit ([`NAME_MAX`]) for a suffix of up to
//!   [`SUFFIX_MAX`] bytes (`.parquet`, `_velocity_acceleration.png`) and
//!   the atomic writer's `.XXXXXX.partial.png` ([`PARTIAL_MAX`]);
//! - stable: a function of the set of entries alone (computed before any
//!   worker starts, from the entries sorted by key), so the same log gives
//!   the same names on every run, and an entry's name depends only on its
//!   own key and name and on whether another entry collides with it.

use std::collections::BTreeMap;

/// Bytes in a file name on the common file systems (ext4, XFS, btrfs,
/// APFS; NTFS counts 255 UTF-16 units, never more than the UTF-8 bytes).
pub const NAME_MAX: usize = 255;

/// Bytes the atomic writer ([`crate::atomic`]) adds to a file's name for
/// its temporary file, at most: `.XXXXXX.partial.png`.
pub const PARTIAL_MAX: usize = ".XXXXXX.partial.png".len();

/// Bytes a caller may add after a stem, at most: an extension
/// (`.parquet`), or a figure's kind and extension
/// (`_velocity_acceleration.png`).
pub const SUFFIX_MAX: usize = 40;

/// Bytes in a stem, at most.
pub const STEM_MAX: usize = NAME_MAX - PARTIAL_MAX - SUFFIX_MAX;

/// Bytes kept free in a stem for the disambiguator: `~` and 8 hex digits,
/// then `~` and a counter of up to 20 digits.
const DISAMBIGUATOR_MAX: usize = 1 + 8 + 1 + 20;

/// Names Windows reserves for devices, with any extension.
const RESERVED: &[&str] = &[
    "con", "prn", "aux", "nul", "com1", "com2", "com3", "com4", "com5", "com6", "com7", "com8",
    "com9", "lpt1", "lpt2", "lpt3", "lpt4", "lpt5", "lpt6", "lpt7", "lpt8", "lpt9",
];

/// The plain stem of `name`: the leading `/`s dropped, every character but
/// an ASCII letter, digit, `-` or `_` replaced by `_` (`/a/b` -> `a_b`),
/// `root` for an empty name. Not cut to [`STEM_MAX`] and not unique: see
/// [`unique_stems`].
pub fn plain_stem(name: &str) -> String {
    let s: String = name
        .trim_start_matches('/')
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect();
    if s.is_empty() {
        "root".into()
    } else {
        s
    }
}

/// One-to-one file stems for `entries` (key, name wanted), in the order of
/// `entries`; the rules are in the module docs.
pub fn unique_stems(entries: &[(&str, &str)]) -> Vec<String> {
    let plain: Vec<String> = entries.iter().map(|(_, n)| plain_stem(n)).collect();
    let mut count: BTreeMap<String, usize> = BTreeMap::new();
    for p in &plain {
        *count.entry(p.to_ascii_lowercase()).or_default() += 1;
    }
    let mut stems: Vec<String> = plain
        .iter()
        .zip(entries)
        .map(|(p, (key, _))| {
            let lower = p.to_ascii_lowercase();
            let clash = count.get(&lower).is_some_and(|&n| n > 1);
            if !clash && p.len() <= STEM_MAX && !RESERVED.contains(&lower.as_str()) {
                return p.clone();
            }
            // Plain stems are ASCII: any byte is a char boundary.
            let cut = &p[..p.len().min(STEM_MAX - DISAMBIGUATOR_MAX)];
            format!("{cut}~{:08x}", crc32fast::hash(key.as_bytes()))
        })
        .collect();
    // Keys that share a CRC (or are given twice): counters in key order.
    let mut order: Vec<usize> = (0..entries.len()).collect();
    order.sort_by(|&a, &b| entries[a].0.cmp(entries[b].0).then(a.cmp(&b)));
    let mut seen: BTreeMap<String, usize> = BTreeMap::new();
    for i in order {
        let n = seen.entry(stems[i].to_ascii_lowercase()).or_default();
        *n += 1;
        if *n > 1 {
            stems[i] = format!("{}~{n}", stems[i]);
        }
    }
    stems
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::BTreeSet;

    fn stems(keys: &[&str]) -> Vec<String> {
        let e: Vec<(&str, &str)> = keys.iter().map(|k| (*k, *k)).collect();
        unique_stems(&e)
    }

    /// The awkward topics of the export tests, and more.
    fn awkward() -> Vec<String> {
        let long = format!("/{}", "x".repeat(299));
        let mut v: Vec<String> = [
            "/a/b",
            "/a_b",
            "/a/B",
            "/A_B",
            "/../../up",
            "/",
            "/root",
            "",
            "/joint_states",
            "/con",
            "/Nul",
            "/a~b",
            "/ümlaut/ß",
            "/%2F",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        v.push(long.clone());
        v.push(format!("{long}y"));
        v.push(format!("/{}", "é".repeat(200)));
        v.push(format!("/{}", "a".repeat(STEM_MAX)));
        v.push(format!("/{}", "a".repeat(STEM_MAX + 1)));
        v
    }

    #[test]
    fn the_mapping_is_one_to_one_ignoring_case_within_the_limit() {
        let topics = awkward();
        let keys: Vec<&str> = topics.iter().map(String::as_str).collect();
        let got = stems(&keys);
        let lower: BTreeSet<String> = got.iter().map(|s| s.to_ascii_lowercase()).collect();
        assert_eq!(lower.len(), got.len(), "not one-to-one: {got:?}");
        for s in &got {
            assert!(
                s.len() + SUFFIX_MAX + PARTIAL_MAX <= NAME_MAX,
                "{} bytes: {s}",
                s.len()
            );
            assert!(
                s.chars()
                    .all(|c| c.is_ascii_alphanumeric() || "-_~".contains(c)),
                "{s}"
            );
            assert!(!RESERVED.contains(&s.to_ascii_lowercase().as_str()), "{s}");
        }
        // The longest name a table or figure gets, with the temporary
        // file's suffix, fits.
        let longest = got.iter().map(String::len).max().unwrap_or(0);
        let tmp = format!(
            "{}_velocity_acceleration.png.abcdef.partial.png",
            "s".repeat(longest)
        );
        assert!(tmp.len() <= NAME_MAX, "{}", tmp.len());
    }

    #[test]
    fn names_that_collide_with_nothing_stay_readable() {
        assert_eq!(
            stems(&["/a_b", "/joint_states", "/../../up", "/", "/tf"]),
            ["a_b", "joint_states", "______up", "root", "tf"]
        );
        let exactly = format!("/{}", "a".repeat(STEM_MAX));
        assert_eq!(stems(&[&exactly]), ["a".repeat(STEM_MAX)]);
    }

    #[test]
    fn colliding_long_and_reserved_names_get_the_crc_of_their_key() {
        let crc = |k: &str| format!("{:08x}", crc32fast::hash(k.as_bytes()));
        let got = stems(&["/a/b", "/a_b", "/a/B", "/c"]);
        assert_eq!(
            got,
            [
                format!("a_b~{}", crc("/a/b")),
                format!("a_b~{}", crc("/a_b")),
                format!("a_B~{}", crc("/a/B")),
                "c".to_string()
            ]
        );
        let long = format!("/{}", "x".repeat(299));
        let s = &stems(&[&long])[0];
        assert_eq!(*s, format!("{}~{}", "x".repeat(STEM_MAX - 30), crc(&long)));
        assert_eq!(stems(&["/con"]), [format!("con~{}", crc("/con"))]);
        // A name of its own keeps its stem when another entry is removed:
        // the disambiguator does not depend on the other entries.
        assert_eq!(stems(&["/a/b", "/a_b"])[0], got[0]);
    }

    #[test]
    fn the_stems_are_stable_whatever_the_order_of_the_entries() {
        let topics = awkward();
        let keys: Vec<&str> = topics.iter().map(String::as_str).collect();
        let a = stems(&keys);
        let mut rev = keys.clone();
        rev.reverse();
        let mut b = stems(&rev);
        b.reverse();
        assert_eq!(a, b);
        assert_eq!(a, stems(&keys));
    }

    #[test]
    fn a_key_given_twice_gets_a_counter_in_input_order() {
        // Two logs of one name at one path (the same file given twice).
        let got = unique_stems(&[("x.mcap", "run"), ("x.mcap", "run"), ("y.mcap", "run")]);
        let crc = |k: &str| format!("{:08x}", crc32fast::hash(k.as_bytes()));
        assert_eq!(
            got,
            [
                format!("run~{}", crc("x.mcap")),
                format!("run~{}~2", crc("x.mcap")),
                format!("run~{}", crc("y.mcap")),
            ]
        );
    }
}
