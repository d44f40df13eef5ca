//! Where feet go on the ground, shared by the step supervisor and the crawl
//! gait: a foot's nominal place around a base position, a foothold clipped to
//! the leg's reach and kept off the other feet, and the base position a set
//! of feet supports best. World x–y in m, yaw in rad.

use crate::plane::{self, Point};
use crate::step::StepGeometry;
use pushrec_control::StanceSet;

/// Foot placement for one robot on one ground.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Placement {
    /// The robot and the ground.
    pub geometry: StepGeometry,
    /// How far short of the leg's longest reach (hip to foot centre) a foothold stays, m.
    pub reach_margin: f64,
    /// The least distance of a foothold from the other feet, m.
    pub keep_out: f64,
}

impl Placement {
    /// `leg`'s nominal place (x–y) with the base at `base`, turned by `yaw`.
    pub fn nominal(&self, leg: usize, base: Point, yaw: f64) -> Point {
        let offset = turn(&self.geometry.legs[leg].nominal_foot, yaw);
        [base[0] + offset[0], base[1] + offset[1]]
    }

    /// The centre of the disc `leg` reaches on the ground (x–y) with the base
    /// at `base`, turned by `yaw`: its hip projected onto the ground along
    /// the ground's normal (straight below it on flat ground).
    pub fn hip(&self, leg: usize, base: Point, yaw: f64) -> Point {
        let hip = &self.geometry.legs[leg].hip;
        let [ox, oy] = turn(hip, yaw);
        let n = self.geometry.ground_normal;
        let depth = self.hip_height([ox, oy, hip[2]]);
        [base[0] + ox - depth * n[0], base[1] + oy - depth * n[1]]
    }

    /// The height above the ground, along its normal, of a hip at `offset`
    /// (world directions) from the base origin at its nominal height, m.
    fn hip_height(&self, offset: [f64; 3]) -> f64 {
        let n = self.geometry.ground_normal;
        self.geometry.base_height + offset[0] * n[0] + offset[1] * n[1] + offset[2] * n[2]
    }

    /// The radius of the disc `leg` reaches on the ground around [`Placement::hip`]
    /// at the nominal base height (full extension less `reach_margin`), m.
    pub fn reach_radius(&self, leg: usize) -> f64 {
        let g = &self.geometry.legs[leg];
        let drop = self.hip_height(g.hip) - g.foot_radius;
        let reach = (g.reach - self.reach_margin).max(0.0);
        (reach * reach - drop * drop).max(0.0).sqrt()
    }

    /// `aim` clipped to the disc `leg` reaches from its hip with the base at
    /// `base` (yaw `yaw`), kept `keep_out` from the other feet of `feet`; on
    /// the ground's plane through the foot's current point.
    pub fn clip(&self, leg: usize, aim: Point, (base, yaw): (Point, f64), feet: &[[f64; 3]; 4]) -> [f64; 3] {
        let (hip, radius) = (self.hip(leg, base, yaw), self.reach_radius(leg));
        let mut p = plane::into_disc(aim, hip, radius);
        for other in (0..4).filter(|&l| l != leg) {
            let foot = [feet[other][0], feet[other][1]];
            p = plane::into_disc(plane::out_of_disc(p, foot, self.keep_out), hip, radius);
        }
        [p[0], p[1], self.ground_height(p, &feet[leg])]
    }

    /// The height of the ground's plane through `point` at `p`, m.
    pub fn ground_height(&self, p: Point, point: &[f64; 3]) -> f64 {
        let n = self.geometry.ground_normal;
        point[2] - (n[0] * (p[0] - point[0]) + n[1] * (p[1] - point[1])) / n[2].max(1e-6)
    }

    /// Where the base should come to rest on `feet` (yaw `yaw`): the base
    /// position whose nominal stance has the feet's centroid.
    pub fn rest_point(&self, feet: &[[f64; 3]; 4], yaw: f64) -> Point {
        let mut centre = [0.0; 2];
        for (leg, foot) in feet.iter().enumerate() {
            let offset = turn(&self.geometry.legs[leg].nominal_foot, yaw);
            for k in 0..2 {
                centre[k] += 0.25 * (foot[k] - offset[k]);
            }
        }
        centre
    }
}

/// A base-frame x–y offset turned by `yaw`.
pub fn turn(v: &[f64; 3], yaw: f64) -> Point {
    let (s, c) = yaw.sin_cos();
    [c * v[0] - s * v[1], s * v[0] + c * v[1]]
}

/// The x–y corners of the stance feet of `set` in cycle order, and their count.
pub fn xy_corners(feet: &[[f64; 3]; 4], set: StanceSet) -> ([Point; 4], usize) {
    let mut corners = [[0.0; 2]; 4];
    let mut count = 0;
    for (_, foot) in feet.iter().enumerate().filter(|(leg, _)| set.in_stance(*leg)) {
        corners[count] = [foot[0], foot[1]];
        count += 1;
    }
    (corners, count)
}

/// The stance set of the three feet other than `leg`.
pub fn without(leg: usize) -> StanceSet {
    let mut feet = [true; 4];
    feet[leg] = false;
    StanceSet::new(feet).expect("three feet")
}
