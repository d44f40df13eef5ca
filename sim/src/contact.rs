//! Judging the true contact forces: lift-off, slip, and their intervals.

use serde::Serialize;

/// How the feet interact with the ground.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ContactModel {
    /// No contact at all: the robot flies (for tests).
    Free,
    /// Rigid ground: every foot held in all three directions (bilateral,
    /// Baumgarte-stabilised), as in the paper's simulation.
    Held,
    /// Soft ground: a unilateral spring-damper along the normal under each
    /// foot, the two tangential directions held (bilateral, Baumgarte).
    Soft,
}

/// Whether a foot is on the ground (held, or on its spring) or in the air.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum FootPhase {
    /// On the ground: held at its anchor (rigid ground) or on its spring with
    /// its tangential directions held (soft ground); its force is judged.
    #[default]
    Stance,
    /// In the air: no contact force, not judged, until it touches down.
    Swing,
}

/// A swing foot meeting the ground: the plastic impact that stopped it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Impact {
    /// Simulated time at the end of the integration step in which the foot reached the ground, s.
    pub time: f64,
    /// Foot, 0-based in leg order (LF, LH, RH, RF).
    pub foot: usize,
    /// The foot's contact-point velocity just before, world, m/s.
    pub velocity_before: [f64; 3],
    /// The impulse the ground gave that foot, world, N·s.
    pub impulse: [f64; 3],
    /// Where it is held from now on (its contact point projected on the ground), world, m.
    pub anchor: [f64; 3],
}

/// The verdict on one foot's contact force.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct Verdict {
    /// The normal force is not positive (`f_n ≤ 0`): a held foot pulls, or a
    /// soft-ground spring is slack.
    pub lift_off: bool,
    /// The tangential force leaves the circular friction cone (`|f_t| > μ f_n`).
    pub slip: bool,
}

impl Verdict {
    /// Lift-off or slip.
    pub fn violated(&self) -> bool {
        self.lift_off || self.slip
    }
}

/// Rounding allowance of the cone test, N. The inscribed pyramid's corners
/// touch the circular cone, so a force the controller put on a corner must not
/// count as a slip for the last bits of its rounding.
pub const CONE_SLACK: f64 = 1e-6;

/// Judges a force given in the contact frame `[f_t1, f_t2, f_n]` (N) against
/// the friction coefficient `mu`, with [`CONE_SLACK`].
pub fn judge(local: &[f64; 3], mu: f64) -> Verdict {
    judge_with_slack(local, mu, CONE_SLACK)
}

/// [`judge`] with an explicit allowance `slack` (N): slip if
/// `|f_t| > μ f_n + slack`; lift-off if `f_n < −slack`, or if `f_n` is exactly
/// zero (a slack soft-ground spring: a held foot's constraint force is never
/// exactly zero in floating point).
pub fn judge_with_slack(local: &[f64; 3], mu: f64, slack: f64) -> Verdict {
    let tangential = local[0].hypot(local[1]);
    Verdict { lift_off: local[2] < -slack || local[2] == 0.0, slip: tangential > mu * local[2] + slack }
}

/// A change of a foot's contact verdict.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ContactEvent {
    /// Simulated time of the integration step at which it was judged, s.
    pub time: f64,
    /// Foot, 0-based in leg order (LF, LH, RH, RF).
    pub foot: usize,
    /// The new verdict.
    pub verdict: Verdict,
    /// The force that gave it, contact frame `[t1, t2, n]`, N.
    pub force_local: [f64; 3],
}

/// A maximal run of integration steps in which one foot's contact was violated.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ViolationInterval {
    /// Foot, 0-based in leg order (LF, LH, RH, RF).
    pub foot: usize,
    /// Time of the first violating integration step, s.
    pub start: f64,
    /// Time of the first clean step after it (or the current time if still open), s.
    pub end: f64,
    /// `end − start`, s.
    pub duration: f64,
    /// Whether the foot pulled (`f_n ≤ 0`) at some step of the interval.
    pub lift_off: bool,
    /// Whether the foot left the friction cone at some step of the interval.
    pub slip: bool,
    /// Largest `|f_t| / f_n` over the steps with `f_n > 0` (None if there were none).
    pub peak_friction_ratio: Option<f64>,
    /// Smallest normal force of the interval, N.
    pub min_normal: f64,
    /// Whether the interval was still running when it was read.
    pub open: bool,
}

/// Tracks verdicts per foot and builds the events and intervals.
#[derive(Debug, Clone, Default)]
pub(crate) struct Monitor {
    state: [Verdict; 4],
    open: [Option<ViolationInterval>; 4],
    closed: Vec<ViolationInterval>,
    events: Vec<ContactEvent>,
}

impl Monitor {
    /// Records the forces of one integration step at time `t`; returns the
    /// verdicts. A swing foot is not in contact: it gets the clean verdict.
    pub fn record(&mut self, t: f64, local: &[[f64; 3]; 4], mu: f64, phase: &[FootPhase; 4]) -> [Verdict; 4] {
        let verdicts: [Verdict; 4] = std::array::from_fn(|f| match phase[f] {
            FootPhase::Stance => judge(&local[f], mu),
            FootPhase::Swing => Verdict::default(),
        });
        for foot in 0..4 {
            self.update(foot, t, &local[foot], verdicts[foot]);
        }
        verdicts
    }

    fn update(&mut self, foot: usize, t: f64, force: &[f64; 3], verdict: Verdict) {
        if verdict != self.state[foot] {
            self.events.push(ContactEvent { time: t, foot, verdict, force_local: *force });
            self.state[foot] = verdict;
        }
        match (verdict.violated(), self.open[foot].take()) {
            (true, Some(mut open)) => {
                extend(&mut open, t, force, verdict);
                self.open[foot] = Some(open);
            }
            (true, None) => self.open[foot] = Some(start(foot, t, force, verdict)),
            (false, Some(mut open)) => {
                open.end = t;
                open.duration = t - open.start;
                open.open = false;
                self.closed.push(open);
            }
            (false, None) => {}
        }
    }

    /// Every interval so far, closed ones first (by end), then the open ones
    /// ending at `now`.
    pub fn intervals(&self, now: f64) -> Vec<ViolationInterval> {
        let open = self.open.iter().flatten().map(|i| ViolationInterval {
            end: now,
            duration: now - i.start,
            ..i.clone()
        });
        self.closed.iter().cloned().chain(open).collect()
    }

    /// The verdict changes so far.
    pub fn events(&self) -> &[ContactEvent] {
        &self.events
    }
}

fn ratio(force: &[f64; 3]) -> Option<f64> {
    (force[2] > 0.0).then(|| force[0].hypot(force[1]) / force[2])
}

fn start(foot: usize, t: f64, force: &[f64; 3], verdict: Verdict) -> ViolationInterval {
    ViolationInterval {
        foot,
        start: t,
        end: t,
        duration: 0.0,
        lift_off: verdict.lift_off,
        slip: verdict.slip,
        peak_friction_ratio: ratio(force),
        min_normal: force[2],
        open: true,
    }
}

fn extend(open: &mut ViolationInterval, t: f64, force: &[f64; 3], verdict: Verdict) {
    open.end = t;
    open.duration = t - open.start;
    open.lift_off |= verdict.lift_off;
    open.slip |= verdict.slip;
    open.min_normal = open.min_normal.min(force[2]);
    open.peak_friction_ratio = match (open.peak_friction_ratio, ratio(force)) {
        (Some(a), Some(b)) => Some(a.max(b)),
        (a, b) => a.or(b),
    };
}

#[cfg(test)]
mod tests {
    use super::{FootPhase, Monitor};

    /// A violation still running when the intervals are read ends "now": its
    /// end and duration are taken at the reading time, not at its last step.
    #[test]
    fn an_open_interval_ends_when_it_is_read() {
        let (slipping, held) = ([10.0, 0.0, 1.0], [0.0, 0.0, 100.0]);
        let mut monitor = Monitor::default();
        for t in [0.1, 0.2] {
            monitor.record(t, &[slipping, held, held, held], 0.5, &[FootPhase::Stance; 4]);
        }
        let intervals = monitor.intervals(0.35);
        assert_eq!(intervals.len(), 1);
        let open = &intervals[0];
        assert!(open.open && open.slip && !open.lift_off);
        assert_eq!((open.foot, open.start, open.end), (0, 0.1, 0.35));
        assert!((open.duration - 0.25).abs() < 1e-15, "duration {}", open.duration);
        monitor.record(0.4, &[held; 4], 0.5, &[FootPhase::Stance; 4]);
        let closed = &monitor.intervals(0.5)[0];
        assert!(!closed.open);
        assert_eq!((closed.end, closed.duration), (0.4, 0.4 - 0.1));
    }
}
