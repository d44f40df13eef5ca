//! What the simulator is told: the ground, the push and the integration settings.
//! They deserialize from the scenario files' `[terrain]`, `[push]` and `[sim]` tables.

use serde::Deserialize;

/// The ground.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Terrain {
    /// Its shape and compliance.
    pub kind: TerrainKind,
    /// Slope angle, degrees, rising along +x (`incline` only).
    #[serde(default)]
    pub incline_deg: f64,
    /// Coulomb friction coefficient μ.
    pub mu: f64,
    /// Vertical stiffness per foot, N/m (`soft` only).
    #[serde(default = "default_stiffness")]
    pub stiffness: f64,
    /// Vertical damping per foot, N·s/m (`soft` only).
    #[serde(default = "default_damping")]
    pub damping: f64,
}

/// Terrain kinds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum TerrainKind {
    /// Rigid level ground.
    Flat,
    /// Rigid plane rising along +x by `incline_deg`.
    Incline,
    /// Level ground with a vertical spring-damper under each foot.
    Soft,
}

/// A push on the body.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Push {
    /// Magnitude, N.
    pub force: f64,
    /// Direction, world frame (normalised on load).
    pub direction: [f64; 3],
    /// Point of application in the base frame, m.
    #[serde(default)]
    pub point: [f64; 3],
    /// Start time, s.
    pub start: f64,
    /// Duration, s.
    pub duration: f64,
}

/// Integration settings.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimSettings {
    /// Integration steps per control tick.
    #[serde(default = "default_substeps")]
    pub substeps: u32,
    /// Baumgarte natural frequency of the held feet, Hz (ω = 2π·this).
    #[serde(default = "default_baumgarte")]
    pub baumgarte_hz: f64,
    /// Standard deviation of noise added to measured q (rad or m).
    #[serde(default)]
    pub noise_q: f64,
    /// Standard deviation of noise added to measured qd (rad/s or m/s).
    #[serde(default)]
    pub noise_qd: f64,
    /// Seed of the noise.
    #[serde(default)]
    pub seed: u64,
    /// What the simulator does when a held foot pulls on the ground or leaves
    /// its friction cone: keep holding it (default, as the paper) or stop the run.
    #[serde(default)]
    pub on_violation: OnViolation,
}

/// The simulator's response to a contact violation (lift-off or slip).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum OnViolation {
    /// Keep the feet held; the violation is only recorded.
    #[default]
    Hold,
    /// Record the violation and report the run as failed; `step` refuses to go on.
    Stop,
}

impl Default for SimSettings {
    fn default() -> Self {
        SimSettings {
            substeps: 1,
            baumgarte_hz: default_baumgarte(),
            noise_q: 0.0,
            noise_qd: 0.0,
            seed: 0,
            on_violation: OnViolation::Hold,
        }
    }
}

fn default_stiffness() -> f64 {
    1e5
}
fn default_damping() -> f64 {
    50.0
}
fn default_substeps() -> u32 {
    1
}
fn default_baumgarte() -> f64 {
    20.0
}
