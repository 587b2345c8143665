//! The progress bar of every command that shows one (`convert`, `export`,
//! `analyze`, `report`, `sweep`): on stderr, hidden under `--quiet` and
//! when stderr is not a terminal, so that a pipe or a log file gets no bar.

use std::io::IsTerminal;

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

/// A bar of `len` steps drawn with the indicatif `template`, or a hidden
/// one when `quiet` or stderr is not a terminal.
pub fn bar(len: u64, quiet: bool, template: &str) -> ProgressBar {
    bar_on(std::io::stderr().is_terminal(), len, quiet, template)
}

/// [`bar`], told whether stderr is a terminal.
fn bar_on(terminal: bool, len: u64, quiet: bool, template: &str) -> ProgressBar {
    if quiet || !terminal {
        return ProgressBar::hidden();
    }
    let b = ProgressBar::with_draw_target(Some(len), ProgressDrawTarget::stderr());
    b.set_style(
        ProgressStyle::with_template(template)
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    b
}

#[cfg(test)]
mod tests {
    use super::bar_on;

    #[test]
    fn hidden_when_quiet_or_not_a_terminal() {
        let t = "{prefix} [{bar:30}] {pos}/{len}";
        assert!(bar_on(false, 10, false, t).is_hidden());
        assert!(bar_on(true, 10, true, t).is_hidden());
        // Shown on a terminal (indicatif itself then asks whether stderr is
        // one, so only the length and style are checked here).
        let shown = bar_on(true, 10, false, t);
        assert_eq!(shown.length(), Some(10));
    }
}
