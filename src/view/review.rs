//! Review decisions for bootstrapping: accept / reject / skip per scan, kept in
//! `BOOTSTRAP_DIR/review.json` as `{"decisions": {"S01": "accept", ...}, "order": [...],
//! "current": "S03"}` (the format `bodyfit bootstrap --review` reads). Written atomically
//! after every decision; reopening resumes at the first scan without a decision.

use super::content::ReviewItem;
use crate::error::{Error, Result};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// A reviewer's verdict on one registration.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Decision {
    Accept,
    Reject,
    Skip,
}

impl Decision {
    /// The word stored in `review.json`.
    pub fn as_str(self) -> &'static str {
        match self {
            Decision::Accept => "accept",
            Decision::Reject => "reject",
            Decision::Skip => "skip",
        }
    }
}

/// A review session over the registrations of one bootstrap pass, worst first.
pub struct Review {
    /// `review.json`.
    pub path: PathBuf,
    pub items: Vec<ReviewItem>,
    /// Scan name -> "accept" | "reject" | "skip".
    pub decisions: BTreeMap<String, String>,
    /// Index into `items` of the registration on screen.
    pub current: usize,
}

impl Review {
    /// Start or resume the review of `items` (already worst first) with decisions in
    /// `dir/review.json`; a malformed file is an error naming it (never overwritten).
    pub fn open(dir: &Path, items: Vec<ReviewItem>) -> Result<Review> {
        let path = dir.join(crate::ops::bootstrap::files::REVIEW);
        let mut decisions = BTreeMap::new();
        if path.exists() {
            let b = crate::io::atomic::read_limited(&path, 16 << 20)?;
            let v: crate::ops::bootstrap::ReviewFile = serde_json::from_slice(&b).map_err(|e| {
                Error::parse(
                    &path,
                    e.line(),
                    format!("expected {{\"decisions\": {{\"SCAN\": \"accept\"|...}}}}: {e}"),
                )
            })?;
            for (k, d) in v.decisions {
                match d.as_deref() {
                    Some(s @ ("accept" | "reject" | "skip")) => {
                        decisions.insert(k, s.to_string());
                    }
                    _ => {
                        return Err(Error::parse(
                            &path,
                            0,
                            format!(
                                "{k}: decision must be accept, reject or skip, got {}",
                                d.map_or("null".to_string(), |d| format!("{d:?}"))
                            ),
                        ))
                    }
                }
            }
        }
        let current = items
            .iter()
            .position(|it| !decisions.contains_key(&it.name))
            .unwrap_or(items.len().saturating_sub(1));
        Ok(Review {
            path,
            items,
            decisions,
            current,
        })
    }

    /// The registration on screen.
    pub fn item(&self) -> &ReviewItem {
        &self.items[self.current]
    }

    /// The decision taken on the registration on screen, if any.
    pub fn current_decision(&self) -> Option<&str> {
        self.decisions.get(&self.item().name).map(|s| s.as_str())
    }

    /// Record `d` for the registration on screen, write `review.json` atomically, and move to
    /// the next registration (staying on the last).
    pub fn decide(&mut self, d: Decision) -> Result<()> {
        let name = self.item().name.clone();
        self.decisions.insert(name, d.as_str().to_string());
        self.save()?;
        self.forward();
        Ok(())
    }

    /// Move on (no decision); true when it moved.
    pub fn forward(&mut self) -> bool {
        if self.current + 1 < self.items.len() {
            self.current += 1;
            true
        } else {
            false
        }
    }

    /// Move back; true when it moved.
    pub fn back(&mut self) -> bool {
        if self.current > 0 {
            self.current -= 1;
            true
        } else {
            false
        }
    }

    /// How many registrations have a decision.
    pub fn decided(&self) -> usize {
        self.items
            .iter()
            .filter(|it| self.decisions.contains_key(&it.name))
            .count()
    }

    /// Write `review.json` (temp file + rename).
    pub fn save(&self) -> Result<()> {
        let v = crate::ops::bootstrap::ReviewFile {
            decisions: self
                .decisions
                .iter()
                .map(|(k, d)| (k.clone(), Some(d.clone())))
                .collect(),
            order: self.items.iter().map(|it| it.name.clone()).collect(),
            current: Some(self.item().name.clone()),
            note: "bodyfit view --review; read by bodyfit bootstrap --review".into(),
        };
        crate::io::atomic::write_json_atomic(&self.path, &v)
    }
}
