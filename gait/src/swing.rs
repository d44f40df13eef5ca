//! Minimum-jerk profiles: a quintic from rest to rest, with its rate and
//! acceleration, for the base's weight shift, and the swing foot's path built
//! from them.

use pushrec_control::SwingTarget;

/// `x(t) = x₀ + (x₁ − x₀) s(τ)`, `s = 10τ³ − 15τ⁴ + 6τ⁵`, `τ = (t − t₀)/T`
/// clamped to `[0, 1]`: at rest at both ends, zero acceleration there too.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Quintic {
    /// Start time `t₀`, s.
    pub start: f64,
    /// Duration `T`, s (> 0).
    pub duration: f64,
    /// Value at the start.
    pub from: f64,
    /// Value at the end.
    pub to: f64,
}

impl Quintic {
    /// Value, rate (per s) and acceleration (per s²) at time `t` (s).
    pub fn at(&self, t: f64) -> [f64; 3] {
        let tau = ((t - self.start) / self.duration).clamp(0.0, 1.0);
        let moving = (0.0..1.0).contains(&tau) && t > self.start;
        let span = self.to - self.from;
        let s = tau * tau * tau * (10.0 + tau * (-15.0 + 6.0 * tau));
        let ds = 30.0 * tau * tau * (1.0 - tau) * (1.0 - tau);
        let dds = 60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau);
        let (rate, acc) = match moving {
            true => (span * ds / self.duration, span * dds / (self.duration * self.duration)),
            false => (0.0, 0.0),
        };
        let value = if tau >= 1.0 { self.to } else { self.from + span * s };
        [value, rate, acc]
    }
}

/// A swing foot's path from lift-off to a foothold: a quintic in x–y over
/// the whole swing; in z up to `apex_height` above the higher end in the first
/// half and down to `depth` below the foothold in the second, so the foot
/// meets the ground moving down (the deeper, the faster). World, m.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SwingPath {
    xy: [Quintic; 2],
    rise: Quintic,
    lower: Quintic,
    /// After the lowering, the target keeps going down at this speed, m/s.
    approach_speed: f64,
}

impl SwingPath {
    /// From `from` at `start` (s) to `to` over `duration` (s), rising
    /// `apex_height` (m) and aiming `depth` (m) below `to`.
    pub fn new(
        start: f64,
        duration: f64,
        (from, to): ([f64; 3], [f64; 3]),
        apex_height: f64,
        depth: f64,
    ) -> SwingPath {
        SwingPath::with_travel(start, duration, (from, to), apex_height, depth, 1.0)
    }

    /// [`SwingPath::new`] with the x–y quintic done after `travel` (0–1) of
    /// the swing, so a foot that touches down before the swing's end (it aims
    /// below its foothold) comes down on it without moving across the ground.
    pub fn with_travel(
        start: f64,
        duration: f64,
        (from, to): ([f64; 3], [f64; 3]),
        apex_height: f64,
        depth: f64,
        travel: f64,
    ) -> SwingPath {
        let across = duration * travel.clamp(0.05, 1.0);
        let quintic = |k: usize| Quintic { start, duration: across, from: from[k], to: to[k] };
        let apex = from[2].max(to[2]) + apex_height;
        let half = 0.5 * duration;
        let rise = Quintic { start, duration: half, from: from[2], to: apex };
        let lower = Quintic { start: start + half, duration: half, from: apex, to: to[2] - depth };
        SwingPath { xy: [quintic(0), quintic(1)], rise, lower, approach_speed: 0.0 }
    }

    /// This path with its lowering ending `height` (m) above the foothold
    /// (less the depth) and the target then going on down at `speed` (m/s)
    /// until the foot touches down: the foot meets the ground at about that
    /// speed, however its tracking lags.
    pub fn with_approach(mut self, height: f64, speed: f64) -> SwingPath {
        if height > 0.0 && speed > 0.0 {
            self.lower.to += height;
            self.approach_speed = speed;
        }
        self
    }

    /// The foot's target at time `t` (s).
    pub fn target(&self, t: f64) -> SwingTarget {
        let [x, vx, ax] = self.xy[0].at(t);
        let [y, vy, ay] = self.xy[1].at(t);
        let end = self.lower.start + self.lower.duration;
        let [z, vz, az] = match t {
            _ if t < self.lower.start => self.rise.at(t),
            _ if t > end && self.approach_speed > 0.0 => {
                [self.lower.to - self.approach_speed * (t - end), -self.approach_speed, 0.0]
            }
            _ => self.lower.at(t),
        };
        SwingTarget { position: [x, y, z], velocity: [vx, vy, vz], acceleration: [ax, ay, az] }
    }
}

/// The swing shape's settings that the step supervisor and the crawl gait both
/// have (`apex_height` and `touch_down_depth`, m; `swing_travel`, a fraction of
/// the swing), with their ranges, as [`crate::check_ranges`] takes them.
pub(crate) fn shape_ranges(
    apex_height: f64,
    touch_down_depth: f64,
    swing_travel: f64,
) -> [(&'static str, f64, f64, f64); 3] {
    [
        ("apex_height", apex_height, 0.005, 0.3),
        ("touch_down_depth", touch_down_depth, 0.0, 0.1),
        ("swing_travel", swing_travel, 0.05, 1.0),
    ]
}

#[cfg(test)]
mod tests {
    use super::{Quintic, SwingPath};

    #[test]
    fn after_its_lowering_an_approaching_foot_goes_on_down_at_the_approach_speed() {
        let (from, to) = ([0.0, 0.0, 0.0], [0.1, 0.0, 0.0]);
        let plain = SwingPath::new(1.0, 0.2, (from, to), 0.05, 0.001);
        let path = plain.with_approach(0.003, 0.05);
        let end = 1.2;
        for t in [1.0, 1.05, 1.099] {
            assert_eq!(path.target(t), plain.target(t), "the rise is unchanged at {t}");
        }
        let at_end = path.target(end);
        assert!((at_end.position[2] - 0.002).abs() < 1e-12, "ends 3 mm above the aim: {:?}", at_end.position);
        for dt in [0.01, 0.04, 0.1] {
            let z = path.target(end + dt);
            assert!((z.position[2] - (0.002 - 0.05 * dt)).abs() < 1e-12, "{dt}: {:?}", z.position);
            assert_eq!((z.velocity[2], z.acceleration[2]), (-0.05, 0.0));
            assert_eq!(z.position[..2], to[..2]);
        }
        assert_eq!(plain.target(end + 0.05).position[2], -0.001, "without an approach the target holds");
        assert_eq!(SwingPath::new(1.0, 0.2, (from, to), 0.05, 0.001).with_approach(0.0, 0.05), plain);
    }

    #[test]
    fn rate_and_acceleration_are_the_derivatives() {
        let q = Quintic { start: 0.5, duration: 0.3, from: 0.1, to: -0.2 };
        let h = 1e-6;
        for k in 1..30 {
            let t = 0.5 + 0.01 * k as f64;
            let [_, rate, acc] = q.at(t);
            let fd_rate = (q.at(t + h)[0] - q.at(t - h)[0]) / (2.0 * h);
            let fd_acc = (q.at(t + h)[1] - q.at(t - h)[1]) / (2.0 * h);
            assert!((rate - fd_rate).abs() < 1e-6, "t {t}: {rate} vs {fd_rate}");
            assert!((acc - fd_acc).abs() < 1e-4, "t {t}: {acc} vs {fd_acc}");
        }
        assert_eq!(q.at(0.0), [0.1, 0.0, 0.0]);
        assert_eq!(q.at(1.0), [-0.2, 0.0, 0.0]);
    }
}
