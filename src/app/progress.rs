//! The progress bar of the long-running subcommands.

use indicatif::{ProgressBar, ProgressStyle};

/// A bar of `len` steps drawn with `template` on stderr, or a hidden one when `shown` is
/// false (`--json`, `--quiet`), so stdout carries nothing but the result.
pub fn bar(len: usize, template: &str, shown: bool) -> ProgressBar {
    if !shown {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(len as u64);
    bar.set_style(
        ProgressStyle::with_template(template).unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    bar
}
