//! Sweep spec files (`sweeps/*.toml`): the base scenario, push directions and
//! durations, terrains, controller variants, the bisection bounds and the
//! survival criterion. Unknown keys are rejected; every bad value is reported
//! with its field name and allowed range.

use super::SweepError;
use crate::scenario::Scenario;
use pushrec_control::{StabilityModel, TorqueLaw};
use pushrec_sim::{Terrain, TerrainKind};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Most jobs a spec may expand to.
pub const MAX_JOBS: usize = 1_000_000;

/// A whole sweep spec, as written.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SweepSpec {
    /// Short name, used in titles.
    pub name: String,
    /// Base scenario, relative to the spec's folder: gains, rate, law defaults, push start.
    pub base: PathBuf,
    /// Number of push directions, evenly spaced over the full circle (≥ 16).
    #[serde(default)]
    pub directions: Option<usize>,
    /// Explicit push directions, degrees from +x towards +y (instead of `directions`).
    #[serde(default)]
    pub directions_deg: Option<Vec<f64>>,
    /// Angle of the first of the `directions`, degrees.
    #[serde(default)]
    pub direction_offset_deg: f64,
    /// Push durations, s.
    pub durations: Vec<f64>,
    /// Push start, s (default: the base scenario's, else 0.5).
    #[serde(default)]
    pub push_start: Option<f64>,
    /// Terrains.
    pub terrains: Vec<TerrainSpec>,
    /// Controller variants, listed one by one.
    #[serde(default)]
    pub variants: Vec<VariantSpec>,
    /// Controller variants as products of options (appended after `variants`).
    #[serde(default)]
    pub variant_grid: Vec<VariantGrid>,
    /// Bisection bounds and horizon.
    pub bisection: Bisection,
    /// Survival criterion.
    #[serde(default)]
    pub criterion: Criterion,
    /// Sensor noise of every run (absent: none).
    #[serde(default)]
    pub noise: Option<NoiseSpec>,
    /// The step supervisor's settings for the variants with `stepping = true`
    /// (absent: the base scenario's `[stepping]`, else the defaults).
    #[serde(default)]
    pub stepping: Option<pushrec_gait::StepSettings>,
}

/// A terrain: a scenario file's terrain and/or overrides of the base's.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct TerrainSpec {
    /// Name in the results.
    pub name: String,
    /// Scenario file (relative to the spec) whose terrain and substeps to take.
    #[serde(default)]
    pub scenario: Option<PathBuf>,
    /// Kind override.
    #[serde(default)]
    pub kind: Option<TerrainKind>,
    /// Friction coefficient override.
    #[serde(default)]
    pub mu: Option<f64>,
    /// Slope override, degrees (`incline` only).
    #[serde(default)]
    pub incline_deg: Option<f64>,
    /// Stiffness override, N/m (`soft` only).
    #[serde(default)]
    pub stiffness: Option<f64>,
    /// Damping override, N·s/m (`soft` only).
    #[serde(default)]
    pub damping: Option<f64>,
    /// Integration substeps per tick (default: the scenario's; 10 on soft ground).
    #[serde(default)]
    pub substeps: Option<u32>,
}

/// Gain presets of a variant.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum GainsPreset {
    /// The base scenario's gains.
    Scenario,
    /// Paper Table I (case A): Kp = diag(10,1,10,1,10,1), Kv = Kp/10.
    Low,
    /// Paper Fig. 7 (`gains_high`): ten times the low gains.
    High,
    /// Cases B and C: Kp = 20 I, Kv = 15 I (overdamped in every axis).
    Damped,
}

impl GainsPreset {
    /// `(K_p, K_v)` of the preset (None: the scenario's).
    pub fn gains(self) -> Option<([f64; 6], [f64; 6])> {
        let low = [10.0, 1.0, 10.0, 1.0, 10.0, 1.0];
        let scaled = |k: f64| low.map(|g| g * k);
        match self {
            GainsPreset::Scenario => None,
            GainsPreset::Low => Some((low, scaled(0.1))),
            GainsPreset::High => Some((scaled(10.0), low)),
            GainsPreset::Damped => Some(([20.0; 6], [15.0; 6])),
        }
    }

    fn suffix(self) -> &'static str {
        match self {
            GainsPreset::Scenario => "",
            GainsPreset::Low => "-low",
            GainsPreset::High => "-high",
            GainsPreset::Damped => "-damped",
        }
    }
}

/// One controller variant (fields left out keep the base scenario's).
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct VariantSpec {
    /// Name in the results and legends.
    pub name: String,
    /// Torque law.
    #[serde(default)]
    pub torque_law: Option<TorqueLaw>,
    /// Stability model.
    #[serde(default)]
    pub stability: Option<StabilityModel>,
    /// Friction rows in the QP.
    #[serde(default)]
    pub friction_rows: Option<bool>,
    /// Gain preset (not with `kp`/`kv`).
    #[serde(default)]
    pub gains: Option<GainsPreset>,
    /// Explicit `K_p` (with `kv`).
    #[serde(default)]
    pub kp: Option<[f64; 6]>,
    /// Explicit `K_v` (with `kp`).
    #[serde(default)]
    pub kv: Option<[f64; 6]>,
    /// The step supervisor on (with the base scenario's `[stepping]`, or the
    /// defaults) or off (default: as the base scenario).
    #[serde(default)]
    pub stepping: Option<bool>,
}

/// The product of the listed options, one variant each, named
/// `<law>-<stability>-<fr|nofr>[-low|-high]`.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct VariantGrid {
    /// Torque laws.
    pub torque_law: Vec<TorqueLaw>,
    /// Stability models.
    pub stability: Vec<StabilityModel>,
    /// Friction rows on/off (default: on).
    #[serde(default = "friction_default")]
    pub friction_rows: Vec<bool>,
    /// Gain presets (default: the scenario's).
    #[serde(default = "gains_default")]
    pub gains: Vec<GainsPreset>,
}

fn friction_default() -> Vec<bool> {
    vec![true]
}
fn gains_default() -> Vec<GainsPreset> {
    vec![GainsPreset::Scenario]
}

/// Bisection on the push magnitude.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Bisection {
    /// Lower force bound, N (tested first; if it fails, the result is 0).
    #[serde(default)]
    pub lower: f64,
    /// Upper force bound, N (if it is survived, the result is this bound).
    pub upper: f64,
    /// Stop when the bracket is at most this wide, N.
    pub tolerance: f64,
    /// Simulated time after the push ends, s.
    pub horizon: f64,
}

/// When a run counts as survived.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Criterion {
    /// Recovery band of base x, y, z, m.
    #[serde(default = "band_default")]
    pub position: f64,
    /// Recovery band of roll, pitch, yaw, rad.
    #[serde(default = "band_default")]
    pub angle: f64,
    /// The base must be inside the band for (at least) this last part of the horizon, s.
    #[serde(default = "dwell_default")]
    pub dwell: f64,
    /// Let the simulator stop at the first true-force violation (it fails the run anyway).
    #[serde(default = "yes")]
    pub stop_at_violation: bool,
    /// If set, the robot must also stand on four feet with its base slower
    /// than this for the last `dwell`, m/s (the stepping envelope's rule).
    #[serde(default)]
    pub speed: Option<f64>,
}

fn band_default() -> f64 {
    0.01
}
fn dwell_default() -> f64 {
    0.5
}
fn yes() -> bool {
    true
}

impl Default for Criterion {
    fn default() -> Self {
        Criterion { position: 0.01, angle: 0.01, dwell: 0.5, stop_at_violation: true, speed: None }
    }
}

impl Criterion {
    /// One line describing the criterion, for the outputs.
    pub fn describe(&self) -> String {
        format!(
            "survived = no fall (base {} m lower or {} rad tilted), no true-force friction-cone \
             violation (slip or lift-off, compute_metrics cone_true), no knee through straight \
             (full extension), and the base within {} m / {} rad of its target for the last {} s of the horizon{}",
            crate::run::FALL_HEIGHT,
            crate::run::FALL_TILT,
            self.position,
            self.angle,
            self.dwell,
            self.speed.map_or(String::new(), |v| format!(", standing on four feet with the base slower than {v} m/s"))
        )
    }
}

/// Sensor noise added to every run's measurements.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct NoiseSpec {
    /// Standard deviation on q (m or rad).
    #[serde(default)]
    pub q: f64,
    /// Standard deviation on q̇ (m/s or rad/s).
    #[serde(default)]
    pub qd: f64,
    /// Seed.
    #[serde(default)]
    pub seed: u64,
}

/// A terrain ready to run: name, ground and substeps.
#[derive(Debug, Clone, PartialEq)]
pub struct ResolvedTerrain {
    /// Name.
    pub name: String,
    /// The ground.
    pub terrain: Terrain,
    /// Integration substeps per control tick.
    pub substeps: u32,
}

/// A variant ready to run.
#[derive(Debug, Clone, PartialEq)]
pub struct ResolvedVariant {
    /// Name.
    pub name: String,
    /// Torque law.
    pub torque_law: TorqueLaw,
    /// Stability model.
    pub stability: StabilityModel,
    /// Friction rows.
    pub friction_rows: bool,
    /// `K_p`.
    pub kp: [f64; 6],
    /// `K_v`.
    pub kv: [f64; 6],
    /// The step supervisor's settings (`None`: standing only).
    pub stepping: Option<pushrec_gait::StepSettings>,
}

fn spec_err(file: &str, message: impl Into<String>) -> SweepError {
    SweepError::Spec { file: file.to_string(), message: message.into() }
}

fn check(field: &str, value: f64, lo: f64, hi: f64) -> Result<(), String> {
    if value.is_finite() && (lo..=hi).contains(&value) {
        Ok(())
    } else {
        Err(format!("{field} = {value} is out of range [{lo}, {hi}]"))
    }
}

impl SweepSpec {
    /// Reads and checks a spec file.
    pub fn load(path: &Path) -> Result<SweepSpec, SweepError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| spec_err(&file, format!("cannot read: {e}")))?;
        Self::parse(&text, &file)
    }

    /// Parses and checks spec text; `file` names it in errors.
    pub fn parse(text: &str, file: &str) -> Result<SweepSpec, SweepError> {
        let spec: SweepSpec = toml::from_str(text).map_err(|e| spec_err(file, e.to_string()))?;
        spec.validate().map_err(|m| spec_err(file, m))?;
        Ok(spec)
    }

    /// The push directions, degrees.
    pub fn direction_list(&self) -> Vec<f64> {
        match (&self.directions_deg, self.directions) {
            (Some(list), _) => list.clone(),
            (None, Some(n)) => {
                (0..n).map(|k| self.direction_offset_deg + 360.0 * k as f64 / n as f64).collect()
            }
            (None, None) => vec![],
        }
    }

    /// Every variant, the listed ones first, then the grids'.
    pub fn variant_list(&self) -> Vec<VariantSpec> {
        let mut out = self.variants.clone();
        for g in &self.variant_grid {
            for &(law, stab, fr, gains) in &grid_product(g) {
                out.push(VariantSpec {
                    name: format!(
                        "{}-{}-{}{}",
                        law_name(law),
                        stability_name(stab),
                        fr_name(fr),
                        gains.suffix()
                    ),
                    torque_law: Some(law),
                    stability: Some(stab),
                    friction_rows: Some(fr),
                    gains: Some(gains),
                    kp: None,
                    kv: None,
                    stepping: None,
                });
            }
        }
        out
    }

    /// Number of (terrain, duration, variant, direction) jobs.
    pub fn job_count(&self) -> usize {
        let n = [
            self.terrains.len(),
            self.durations.len(),
            self.variant_list().len(),
            self.direction_list().len(),
        ];
        n.iter().fold(1usize, |a, &b| a.saturating_mul(b))
    }

    fn validate(&self) -> Result<(), String> {
        check_name("name", &self.name)?;
        self.validate_directions()?;
        if self.durations.is_empty() || self.durations.len() > 64 {
            return Err("durations must list 1 to 64 push durations".into());
        }
        for (i, &d) in self.durations.iter().enumerate() {
            check(&format!("durations[{i}]"), d, 1e-3, 10.0)?;
        }
        if let Some(s) = self.push_start {
            check("push_start", s, 0.0, 60.0)?;
        }
        self.validate_terrains()?;
        self.validate_variants()?;
        self.validate_bisection()?;
        if let Some(n) = &self.noise {
            check("noise.q", n.q, 0.0, 1.0)?;
            check("noise.qd", n.qd, 0.0, 10.0)?;
        }
        if let Some(stepping) = &self.stepping {
            stepping.validate().map_err(|e| e.0)?;
        }
        if self.job_count() > MAX_JOBS {
            return Err(format!("the spec expands to {} jobs, more than {MAX_JOBS}", self.job_count()));
        }
        Ok(())
    }

    fn validate_directions(&self) -> Result<(), String> {
        check("direction_offset_deg", self.direction_offset_deg, -360.0, 360.0)?;
        match (&self.directions_deg, self.directions) {
            (Some(_), Some(_)) => {
                Err("give either directions (a count) or directions_deg (a list), not both".into())
            }
            (None, None) => Err("missing directions (a count ≥ 16) or directions_deg (a list)".into()),
            (None, Some(n)) if !(16..=3600).contains(&n) => {
                Err(format!("directions = {n} is out of range [16, 3600] (use directions_deg for a few)"))
            }
            (Some(list), None) if list.is_empty() || list.len() > 3600 => {
                Err("directions_deg must list 1 to 3600 angles".into())
            }
            (Some(list), None) => list
                .iter()
                .enumerate()
                .try_for_each(|(i, &a)| check(&format!("directions_deg[{i}]"), a, -360.0, 360.0)),
            (None, Some(_)) => Ok(()),
        }
    }

    fn validate_terrains(&self) -> Result<(), String> {
        if self.terrains.is_empty() || self.terrains.len() > 64 {
            return Err("terrains must list 1 to 64 terrains".into());
        }
        for (i, t) in self.terrains.iter().enumerate() {
            let f = |k: &str| format!("terrains[{i}].{k}");
            check_name(&f("name"), &t.name)?;
            let checks = [
                ("mu", t.mu, 0.0, 10.0),
                ("incline_deg", t.incline_deg, -45.0, 45.0),
                ("stiffness", t.stiffness, 1.0, 1e9),
                ("damping", t.damping, 0.0, 1e7),
            ];
            for (key, value, lo, hi) in checks {
                if let Some(v) = value {
                    check(&f(key), v, lo, hi)?;
                }
            }
            if let Some(s) = t.substeps.filter(|s| !(1..=1000).contains(s)) {
                return Err(format!("{} = {s} is out of range [1, 1000]", f("substeps")));
            }
        }
        unique_names("terrains", self.terrains.iter().map(|t| t.name.as_str()))
    }

    fn validate_variants(&self) -> Result<(), String> {
        for (i, g) in self.variant_grid.iter().enumerate() {
            if g.torque_law.is_empty()
                || g.stability.is_empty()
                || g.friction_rows.is_empty()
                || g.gains.is_empty()
            {
                return Err(format!("variant_grid[{i}]: every option list must be non-empty"));
            }
        }
        let variants = self.variant_list();
        if variants.is_empty() || variants.len() > 256 {
            return Err("variants and variant_grid must give 1 to 256 variants".into());
        }
        for (i, v) in self.variants.iter().enumerate() {
            validate_variant(v, i)?;
        }
        unique_names("variants", variants.iter().map(|v| v.name.as_str()))
    }

    fn validate_bisection(&self) -> Result<(), String> {
        let b = &self.bisection;
        check("bisection.lower", b.lower, 0.0, 1e5)?;
        check("bisection.upper", b.upper, b.lower, 1e5)?;
        check("bisection.tolerance", b.tolerance, 1e-3, 1e5)?;
        check("bisection.horizon", b.horizon, 0.01, 600.0)?;
        if b.upper <= b.lower {
            return Err(format!("bisection.upper = {} must be above bisection.lower = {}", b.upper, b.lower));
        }
        let c = &self.criterion;
        check("criterion.position", c.position, 1e-6, 1.0)?;
        check("criterion.angle", c.angle, 1e-6, 1.0)?;
        if let Some(speed) = c.speed {
            check("criterion.speed", speed, 1e-6, 10.0)?;
        }
        check("criterion.dwell", c.dwell, 0.0, b.horizon)
    }

    /// Resolves the terrains against the base scenario (`file`: the spec file,
    /// whose folder the scenario paths are relative to).
    pub fn resolve_terrains(&self, base: &Scenario, file: &Path) -> Result<Vec<ResolvedTerrain>, SweepError> {
        self.terrains.iter().map(|t| resolve_terrain(t, base, file)).collect()
    }

    /// Resolves the variants against the base scenario.
    pub fn resolve_variants(&self, base: &Scenario) -> Vec<ResolvedVariant> {
        self.variant_list().iter().map(|v| resolve_variant(v, base, self.stepping)).collect()
    }
}

fn validate_variant(v: &VariantSpec, i: usize) -> Result<(), String> {
    let f = |k: &str| format!("variants[{i}].{k}");
    check_name(&f("name"), &v.name)?;
    match (v.gains, v.kp, v.kv) {
        (Some(_), Some(_), _) | (Some(_), _, Some(_)) => {
            return Err(format!("{}: give either gains or kp/kv, not both", f("gains")))
        }
        (None, Some(_), None) | (None, None, Some(_)) => {
            return Err(format!("{}: kp and kv go together", f("kp")))
        }
        _ => {}
    }
    for (key, gains) in [("kp", v.kp), ("kv", v.kv)] {
        for (k, g) in gains.iter().flatten().enumerate() {
            check(&format!("{}[{k}]", f(key)), *g, 0.0, 1e6)?;
        }
    }
    Ok(())
}

/// Names go into CSV cells and file names: letters, digits and `_ . + -` only.
fn check_name(field: &str, name: &str) -> Result<(), String> {
    let ok = |c: char| c.is_ascii_alphanumeric() || "_.+-".contains(c);
    if name.is_empty() || name.len() > 64 || !name.chars().all(ok) {
        return Err(format!("{field} = {name:?} must be 1 to 64 of A-Z a-z 0-9 _ . + -"));
    }
    Ok(())
}

fn unique_names<'a>(what: &str, names: impl Iterator<Item = &'a str>) -> Result<(), String> {
    let mut seen = std::collections::BTreeSet::new();
    for n in names {
        if !seen.insert(n) {
            return Err(format!("{what}: the name {n:?} is used twice"));
        }
    }
    Ok(())
}

fn grid_product(g: &VariantGrid) -> Vec<(TorqueLaw, StabilityModel, bool, GainsPreset)> {
    let mut out = vec![];
    for &law in &g.torque_law {
        for &stab in &g.stability {
            for &fr in &g.friction_rows {
                for &gains in &g.gains {
                    out.push((law, stab, fr, gains));
                }
            }
        }
    }
    out
}

/// `paper`, `consistent`, `optimal`.
pub fn law_name(law: TorqueLaw) -> &'static str {
    match law {
        TorqueLaw::Paper => "paper",
        TorqueLaw::Consistent => "consistent",
        TorqueLaw::Optimal => "optimal",
    }
}

/// `full`, `zmp`, `none`.
pub fn stability_name(s: StabilityModel) -> &'static str {
    match s {
        StabilityModel::Full => "full",
        StabilityModel::Zmp => "zmp",
        StabilityModel::None => "none",
    }
}

fn fr_name(fr: bool) -> &'static str {
    if fr {
        "fr"
    } else {
        "nofr"
    }
}

fn resolve_terrain(t: &TerrainSpec, base: &Scenario, file: &Path) -> Result<ResolvedTerrain, SweepError> {
    let (mut terrain, mut substeps) = match &t.scenario {
        Some(path) => {
            let s = Scenario::load(&spec_dir(file).join(path))?;
            (s.terrain, s.sim.substeps)
        }
        None => (base.terrain.clone(), base.sim.substeps),
    };
    if let Some(kind) = t.kind {
        if kind != terrain.kind && kind != TerrainKind::Incline {
            terrain.incline_deg = 0.0;
        }
        if kind == TerrainKind::Soft && terrain.kind != TerrainKind::Soft && t.substeps.is_none() {
            substeps = substeps.max(10);
        }
        terrain.kind = kind;
    }
    terrain.mu = t.mu.unwrap_or(terrain.mu);
    terrain.incline_deg = t.incline_deg.unwrap_or(terrain.incline_deg);
    terrain.stiffness = t.stiffness.unwrap_or(terrain.stiffness);
    terrain.damping = t.damping.unwrap_or(terrain.damping);
    if terrain.kind != TerrainKind::Incline && terrain.incline_deg != 0.0 {
        let message = format!("terrain {:?}: incline_deg is only allowed with kind = \"incline\"", t.name);
        return Err(spec_err(&file.display().to_string(), message));
    }
    Ok(ResolvedTerrain { name: t.name.clone(), terrain, substeps: t.substeps.unwrap_or(substeps) })
}

/// The folder relative paths of the spec at `file` are taken from.
pub fn spec_dir(file: &Path) -> &Path {
    file.parent().unwrap_or(Path::new("."))
}

fn resolve_variant(
    v: &VariantSpec,
    base: &Scenario,
    stepping: Option<pushrec_gait::StepSettings>,
) -> ResolvedVariant {
    let c = &base.control;
    let (kp, kv) = match (v.kp, v.kv) {
        (Some(kp), Some(kv)) => (kp, kv),
        _ => v.gains.and_then(GainsPreset::gains).unwrap_or((c.kp, c.kv)),
    };
    ResolvedVariant {
        name: v.name.clone(),
        torque_law: v.torque_law.unwrap_or(c.torque_law),
        stability: v.stability.unwrap_or(c.stability),
        friction_rows: v.friction_rows.unwrap_or(c.friction_rows),
        kp,
        kv,
        stepping: match v.stepping {
            Some(true) => Some(stepping.or(base.stepping).unwrap_or_default()),
            Some(false) => None,
            None => base.stepping,
        },
    }
}
