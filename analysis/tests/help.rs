//! The command line says what it reads, and the README's command list
//! matches it: `puma-analyze --help` and every subcommand's `--help`, run
//! from the built binary, against each other and against README.md's list
//! (the first `sh` block that runs `puma-analyze info`, in "The two
//! binaries").
//!
//! - every help that describes a command's input names every format read:
//!   MCAP files, rosbag2 bag directories, bare `.db3` files and ROS 1 bags
//!   (so none says "MCAP" alone where every format is taken);
//! - the README lists every subcommand the binary has, and nothing else;
//! - every flag the README's list shows for a command is in that command's
//!   `--help`.

use std::collections::BTreeSet;
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_puma-analyze");
const README: &str = include_str!("../../README.md");

/// Where a command's help describes what it reads.
enum Input {
    /// Its positional arguments (the `Arguments:` section).
    Arguments,
    /// The help of this option.
    Option(&'static str),
}

/// The commands that read logs, and where their help says which.
const READERS: &[(&str, Input)] = &[
    ("info", Input::Arguments),
    ("cat", Input::Arguments),
    ("convert", Input::Arguments),
    ("analyze", Input::Arguments),
    ("export", Input::Arguments),
    ("figures", Input::Arguments),
    ("compare", Input::Arguments),
    ("report", Input::Option("--runs")),
];

/// The commands that do not take every format, and why.
const NOT_READERS: &[(&str, &str)] = &[
    ("recover", "repairs MCAP files only, by design"),
    ("sweep", "records its own runs"),
];

fn help(args: &[&str]) -> String {
    let out = Command::new(BIN)
        .args(args)
        .arg("--help")
        .output()
        .unwrap_or_else(|e| panic!("running {BIN} {args:?} --help: {e}"));
    assert!(out.status.success(), "{args:?} --help: {:?}", out.status);
    String::from_utf8(out.stdout).expect("help is UTF-8")
}

/// The lines of `section` (`Arguments:`, `Commands:`, ...) of a help text:
/// from its heading to the next unindented line.
fn section<'a>(text: &'a str, heading: &str) -> Vec<&'a str> {
    text.lines()
        .skip_while(|l| *l != heading)
        .skip(1)
        .take_while(|l| l.is_empty() || l.starts_with(' '))
        .collect()
}

/// The text of the option `flag`'s entry in a help text: its line and the
/// more indented lines after it.
fn option_help(text: &str, flag: &str) -> String {
    let lines: Vec<&str> = text.lines().collect();
    let at = lines
        .iter()
        .position(|l| {
            l.split_whitespace()
                .any(|w| w.trim_end_matches(',') == flag)
        })
        .unwrap_or_else(|| panic!("no option {flag} in:\n{text}"));
    let mut out = lines[at].to_owned();
    for l in &lines[at + 1..] {
        if l.starts_with("          ") || l.is_empty() {
            out.push(' ');
            out.push_str(l);
        } else {
            break;
        }
    }
    out
}

/// Which of the formats every reading command takes `text` fails to name.
fn formats_missing(text: &str) -> Vec<&'static str> {
    let text = text.split_whitespace().collect::<Vec<_>>().join(" ");
    let lower = text.to_lowercase();
    let mut missing = Vec::new();
    if !lower.contains("mcap") {
        missing.push("MCAP files");
    }
    if !text.contains("rosbag2") {
        missing.push("rosbag2 bag directories");
    }
    if !text.contains(".db3") {
        missing.push("bare .db3 files");
    }
    if !(text.contains("ROS 1") || text.contains(".bag")) {
        missing.push("ROS 1 bags");
    }
    missing
}

/// The subcommands `puma-analyze --help` lists (`help` aside).
fn subcommands(top: &str) -> BTreeSet<String> {
    section(top, "Commands:")
        .iter()
        .filter_map(|l| l.split_whitespace().next())
        .filter(|c| *c != "help")
        .map(str::to_owned)
        .collect()
}

/// The README's command list: each `puma-analyze CMD ...` line of its
/// first `sh` block that runs `puma-analyze info`, comment removed.
fn readme_lines() -> Vec<(String, String)> {
    let block = README
        .split("```sh\n")
        .skip(1)
        .filter_map(|b| b.split("```").next())
        .find(|b| b.contains("puma-analyze info"))
        .expect("README.md has a command list (an sh block running `puma-analyze info`)");
    block
        .lines()
        .filter_map(|l| l.strip_prefix("puma-analyze "))
        .map(|l| {
            let l = l.split(" #").next().unwrap_or(l);
            let cmd = l.split_whitespace().next().unwrap_or_default().to_owned();
            (cmd, l.to_owned())
        })
        .collect()
}

/// The flags of a README line: `-o`, `--topic`, `[--json]` ...
fn flags(line: &str) -> Vec<String> {
    line.split_whitespace()
        .map(|w| w.trim_matches(|c| c == '[' || c == ']'))
        .filter(|w| w.starts_with('-'))
        .map(|w| w.split('=').next().unwrap_or(w).to_owned())
        .collect()
}

/// The flags a help text documents.
fn help_flags(text: &str) -> BTreeSet<String> {
    text.split_whitespace()
        .map(|w| w.trim_end_matches(','))
        .filter(|w| w.starts_with('-') && w.len() > 1)
        .map(str::to_owned)
        .collect()
}

#[test]
fn every_help_names_every_format_it_reads() {
    let top = help(&[]);
    let about = top.split("Usage:").next().unwrap_or_default();
    let missing = formats_missing(about);
    assert!(
        missing.is_empty(),
        "`puma-analyze --help` does not name {missing:?}:\n{about}"
    );
    let commands = subcommands(&top);
    let classified: BTreeSet<String> = READERS
        .iter()
        .map(|(c, _)| *c)
        .chain(NOT_READERS.iter().map(|(c, _)| *c))
        .map(str::to_owned)
        .collect();
    assert_eq!(
        commands, classified,
        "each subcommand must be in READERS or NOT_READERS of this test"
    );
    for (cmd, input) in READERS {
        let text = help(&[cmd]);
        let described = match input {
            Input::Arguments => section(&text, "Arguments:").join(" "),
            Input::Option(flag) => option_help(&text, flag),
        };
        let missing = formats_missing(&described);
        assert!(
            missing.is_empty(),
            "`{cmd} --help` says it reads `{}`, without {missing:?}",
            described.split_whitespace().collect::<Vec<_>>().join(" ")
        );
    }
    let recover = help(&["recover"]);
    assert!(
        section(&recover, "Arguments:").join(" ").contains(".mcap"),
        "`recover --help` says it takes MCAP only:\n{recover}"
    );
}

#[test]
fn readme_lists_every_command_and_only_those() {
    let commands = subcommands(&help(&[]));
    let listed: BTreeSet<String> = readme_lines().into_iter().map(|(c, _)| c).collect();
    let unlisted: Vec<_> = commands.difference(&listed).collect();
    assert!(
        unlisted.is_empty(),
        "README.md's command list lacks {unlisted:?}"
    );
    let unknown: Vec<_> = listed.difference(&commands).collect();
    assert!(
        unknown.is_empty(),
        "README.md's command list has {unknown:?}, which puma-analyze does not"
    );
}

#[test]
fn readme_flags_are_in_each_commands_help() {
    for (cmd, line) in readme_lines() {
        let known = help_flags(&help(&[&cmd]));
        for flag in flags(&line) {
            assert!(
                known.contains(&flag),
                "README.md shows `puma-analyze {line}`, but `{cmd} --help` has no {flag}"
            );
        }
    }
}

/// The helpers above find what they look for (so that the checks cannot pass
/// by finding nothing).
#[test]
fn the_checks_see_what_they_check() {
    assert_eq!(
        formats_missing("An .mcap file or a rosbag2 bag directory"),
        ["bare .db3 files", "ROS 1 bags"]
    );
    assert!(formats_missing("an .mcap, .bag (ROS 1) or .db3 file, or a rosbag2 bag").is_empty());
    assert_eq!(
        flags("cat p2.mcap --topic /joint_states [--json] -o x/ --grid k=1"),
        ["--topic", "--json", "-o", "--grid"]
    );
    let lines = readme_lines();
    assert!(lines.len() >= 10, "{lines:?}");
    assert!(subcommands(&help(&[])).contains("analyze"));
    assert!(help_flags(&help(&["cat"])).contains("--topic"));
}

/// `--max-lag` (shared by `analyze` and `compare`) states its default bound
/// once, in its first line, and still says what bounds a given one.
#[test]
fn max_lag_states_its_default_once() {
    for cmd in ["analyze", "compare"] {
        let text = option_help(&help(&[cmd]), "--max-lag");
        let words = text.split_whitespace().collect::<Vec<_>>().join(" ");
        assert_eq!(
            words.matches("the smallest of 1 s").count(),
            1,
            "{cmd} --max-lag: {words}"
        );
        assert!(
            words.contains("a bound given here is still at most a quarter of the run"),
            "{cmd} --max-lag: {words}"
        );
    }
}
