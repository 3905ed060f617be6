//! The command line's progress display: an indicatif bar with the count, the last item and
//! an ETA when stderr is a terminal; otherwise one line per finished item
//! (`[k/n] what: item outcome (elapsed, ETA)`), which logs and CI keep readable; of more
//! than [`EVERY_ITEM_UP_TO`] items (a 1,000-body population), a line per 5% and each
//! failure.

use bodyfit::progress::Progress;
use std::io::IsTerminal;
use std::sync::Mutex;
use std::time::Instant;

/// Up to this many items every finished item gets a line when stderr is not a terminal.
pub const EVERY_ITEM_UP_TO: usize = 40;

/// The command line's [`Progress`]: a bar on a terminal, lines otherwise.
pub struct CliProgress {
    bar: Option<indicatif::ProgressBar>,
    state: Mutex<State>,
}

struct State {
    what: String,
    total: usize,
    done: usize,
    start: Instant,
}

impl CliProgress {
    /// A display on stderr: a bar when it is a terminal.
    pub fn new() -> CliProgress {
        let bar = std::io::stderr().is_terminal().then(|| {
            let b = indicatif::ProgressBar::hidden();
            b.set_draw_target(indicatif::ProgressDrawTarget::stderr());
            b.set_style(
                indicatif::ProgressStyle::with_template(
                    "{prefix} [{bar:30}] {pos}/{len} {msg} (elapsed {elapsed}, ETA {eta})",
                )
                .expect("a valid template")
                .progress_chars("#>."),
            );
            b
        });
        CliProgress {
            bar,
            state: Mutex::new(State {
                what: String::new(),
                total: 0,
                done: 0,
                start: Instant::now(),
            }),
        }
    }
}

impl Progress for CliProgress {
    fn begin(&self, what: &str, total: usize) {
        let mut s = self.state.lock().unwrap_or_else(|e| e.into_inner());
        *s = State {
            what: what.to_string(),
            total,
            done: 0,
            start: Instant::now(),
        };
        if let Some(b) = &self.bar {
            b.reset();
            b.set_length(total as u64);
            b.set_position(0);
            b.set_prefix(what.to_string());
            b.set_message("");
        }
    }

    fn item(&self, name: &str, outcome: &str) {
        let mut s = self.state.lock().unwrap_or_else(|e| e.into_inner());
        s.done += 1;
        let line = format!("{name} {outcome}");
        match &self.bar {
            Some(b) => {
                if outcome.starts_with("FAILED") {
                    b.println(format!("{}: {line}", s.what));
                }
                b.set_message(line);
                b.inc(1);
            }
            None => {
                let step = s.total.div_ceil(20).max(1);
                let quiet = s.total > EVERY_ITEM_UP_TO
                    && !s.done.is_multiple_of(step)
                    && s.done != s.total
                    && !outcome.starts_with("FAILED");
                if quiet {
                    return;
                }
                let el = s.start.elapsed().as_secs_f64();
                let eta = el / s.done as f64 * s.total.saturating_sub(s.done) as f64;
                eprintln!(
                    "[{}/{}] {}: {line} (elapsed {el:.0} s, ETA {eta:.0} s)",
                    s.done, s.total, s.what
                );
            }
        }
    }

    fn note(&self, text: &str) {
        match &self.bar {
            Some(b) => b.println(text),
            None => eprintln!("{text}"),
        }
    }

    fn end(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}
