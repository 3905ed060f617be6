//! Progress of long operations (batches, validation, population generation), reported to
//! whoever called them: the library never prints; the command line shows a bar on a
//! terminal and one line per item otherwise (`src/cli/progress.rs`).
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
    /// A note with the seconds since `t0`, for operations made of long steps
    /// (`experiment`, `evaluate-model`).
    fn step(&self, t0: std::time::Instant, what: &str) {
        self.note(&format!("[{:.0} s] {what}", t0.elapsed().as_secs_f64()));
    }
}

/// No progress shown (library callers, tests).
pub struct Quiet;

impl Progress for Quiet {}
