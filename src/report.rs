//! `PREFIX.report.json`: what a run made, measured and checked. Keys are documented in
//! `docs/formats.md`; `timings` (seconds per stage) is the only part that differs between two
//! runs with the same inputs.

use foamexport_api::CheckOutcome;
use serde::Serialize;
use serde_json::{Map, Value};
use std::time::Instant;

/// The report under construction: a JSON object with sorted keys.
#[derive(Debug, Default)]
pub struct Report {
    fields: Map<String, Value>,
    checks: Vec<CheckOutcome>,
    timings: Map<String, Value>,
}

impl Report {
    /// Empty report.
    pub fn new() -> Self {
        Self::default()
    }

    /// Set a top-level key to any serialisable value.
    pub fn set(&mut self, key: &str, value: impl Serialize) {
        let v = serde_json::to_value(value).unwrap_or(Value::Null);
        self.fields.insert(key.to_string(), v);
    }

    /// A top-level value set earlier, if any.
    pub fn get(&self, key: &str) -> Option<&Value> {
        self.fields.get(key)
    }

    /// Record check outcomes.
    pub fn add_checks(&mut self, checks: impl IntoIterator<Item = CheckOutcome>) {
        self.checks.extend(checks);
    }

    /// The checks recorded so far.
    pub fn checks(&self) -> &[CheckOutcome] {
        &self.checks
    }

    /// Whether every recorded check passed.
    pub fn all_passed(&self) -> bool {
        self.checks.iter().all(|c| c.passed)
    }

    /// Time a stage: runs `f` and stores its wall time (seconds) under `timings.<stage>`.
    pub fn time<T>(&mut self, stage: &str, f: impl FnOnce() -> T) -> T {
        let t0 = Instant::now();
        let r = f();
        self.record_time(stage, t0.elapsed().as_secs_f64());
        r
    }

    /// Store a stage's wall time, seconds.
    pub fn record_time(&mut self, stage: &str, seconds: f64) {
        self.timings.insert(stage.to_string(), Value::from(seconds));
    }

    /// The finished JSON text (pretty, sorted keys, trailing newline).
    pub fn to_json(&self) -> String {
        let mut m = self.fields.clone();
        m.insert(
            "checks".into(),
            serde_json::to_value(&self.checks).unwrap_or(Value::Null),
        );
        m.insert("timings".into(), Value::Object(self.timings.clone()));
        let mut s = serde_json::to_string_pretty(&Value::Object(m)).unwrap_or_default();
        s.push('\n');
        s
    }
}
