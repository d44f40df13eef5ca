//! Progress of one run on stderr: a percentage updated in place on a
//! terminal; elsewhere (CI logs, pipes) nothing until the run ends, then one line.

use std::io::IsTerminal;

/// The progress line of one run.
pub struct RunProgress {
    label: String,
    terminal: bool,
    last: f64,
}

impl RunProgress {
    /// A progress line for the run named `label`.
    pub fn new(label: impl Into<String>) -> RunProgress {
        RunProgress { label: label.into(), terminal: std::io::stderr().is_terminal(), last: -1.0 }
    }

    /// Reports the fraction done (0 to 1); on a terminal every quarter is shown.
    pub fn update(&mut self, fraction: f64) {
        if self.terminal && (fraction - self.last >= 0.25 || fraction >= 1.0) {
            eprint!("\r  {:<36} {:>3.0}%", self.label, 100.0 * fraction);
            self.last = fraction;
        }
    }

    /// Ends the line with the run's outcome (`done`, or why it ended early).
    pub fn finish(&self, outcome: &str) {
        match self.terminal {
            true => eprintln!("  {outcome}"),
            false => eprintln!("  {:<36} {outcome}", self.label),
        }
    }
}
