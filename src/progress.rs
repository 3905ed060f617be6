//! Progress of long operations (batches, validation, population generation), reported to
//! whoever called them: the library never prints; the command line shows a bar on a
//! terminal and one line per item otherwise (`cli_progress` in `src/progress_cli.rs`).
//! Items may finish on several threads at once.

/// A receiver of progress events. Every method has a do-nothing default.
pub trait Progress: Sync {
    /// `total` items of `what` are about to run.
    fn begin(&self, _what: &str, _total: usize) {}
    /// One item finished: its name and a short outcome ("ok", "FAILED: ...").
    fn item(&self, _name: &str, _outcome: &str) {}
    /// Something the user should know while it runs ("resuming: 3 of 16 items already
    /// finished").
    fn note(&self, _text: &str) {}
    /// The items of the last `begin` are all done.
    fn end(&self) {}
}

/// No progress shown (library callers, tests).
pub struct Quiet;

impl Progress for Quiet {}
