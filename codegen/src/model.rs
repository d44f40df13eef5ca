//! The kinematic tree the algorithms run on: the floating base as six
//! single-axis joints followed by the legs' bodies, in topological order.

use crate::spatial::{MassProperties, Transform};

/// Generalized velocities: 6 base (Euler rates) + 4 legs × 3 joints.
pub const NV: usize = 18;
/// Number of legs.
pub const LEGS: usize = 4;
/// Support edges `(i, j)` (legs 0-based, edge from foot j to foot i) in the
/// conventions' output order 41, 34, 23, 12.
pub const EDGES: [(usize, usize); 4] = [(3, 0), (2, 3), (1, 2), (0, 1)];
/// Names of the edges in output order.
pub const EDGE_NAMES: [&str; 4] = ["41", "34", "23", "12"];
/// Standard gravity, world frame, m/s².
pub const GRAVITY: [f64; 3] = [0.0, 0.0, -9.81];

/// How a joint moves its body relative to the parent.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum JointMotion {
    /// Rotation about a unit axis of the joint frame.
    Revolute {
        /// Unit axis.
        axis: [f64; 3],
    },
    /// Translation along a unit axis of the joint frame.
    Prismatic {
        /// Unit axis.
        axis: [f64; 3],
    },
}

/// One of the six base joints: composite root joint PX, PY, PZ, RZ, RY, RX.
#[derive(Clone, Copy, Debug)]
pub struct BaseJoint {
    /// `px`, `py`, …
    pub name: &'static str,
    /// Its motion.
    pub motion: JointMotion,
    /// Its coordinate in q: `[x, y, z, roll, pitch, yaw]`.
    pub v_index: usize,
}

/// The base joints from the world inward; yaw is applied first, roll last,
/// so the base rotation is `Rz(yaw)·Ry(pitch)·Rx(roll)`.
pub const BASE_JOINTS: [BaseJoint; 6] = [
    BaseJoint { name: "x", motion: JointMotion::Prismatic { axis: [1.0, 0.0, 0.0] }, v_index: 0 },
    BaseJoint { name: "y", motion: JointMotion::Prismatic { axis: [0.0, 1.0, 0.0] }, v_index: 1 },
    BaseJoint { name: "z", motion: JointMotion::Prismatic { axis: [0.0, 0.0, 1.0] }, v_index: 2 },
    BaseJoint { name: "yaw", motion: JointMotion::Revolute { axis: [0.0, 0.0, 1.0] }, v_index: 5 },
    BaseJoint { name: "pitch", motion: JointMotion::Revolute { axis: [0.0, 1.0, 0.0] }, v_index: 4 },
    BaseJoint { name: "roll", motion: JointMotion::Revolute { axis: [1.0, 0.0, 0.0] }, v_index: 3 },
];

/// A body of the tree with the joint that moves it.
#[derive(Clone, Debug)]
pub struct Body {
    /// The URDF link that gives the body its frame.
    pub name: String,
    /// The joint's name (URDF name, or `x`…`roll` for the base).
    pub joint_name: String,
    /// Parent body index; `None` for the world.
    pub parent: Option<usize>,
    /// Joint frame in the parent body frame at zero joint angle.
    pub placement: Transform,
    /// The joint's motion.
    pub motion: JointMotion,
    /// Index of the joint's coordinate in q and qd.
    pub v_index: usize,
    /// Mass properties in the body frame (folded fixed links included).
    pub mass: MassProperties,
}

/// A foot: its contact point, fixed in a body.
#[derive(Clone, Debug)]
pub struct Foot {
    /// URDF link name of the foot.
    pub name: String,
    /// The body it is fixed to.
    pub body: usize,
    /// The foot point in that body's frame, m: the contact point of a point
    /// foot, the ball's centre of a spherical one.
    pub point: [f64; 3],
    /// Radius of the spherical foot, m (0 = a point foot).
    pub radius: f64,
}

/// A leg: its name and joints, as robot.toml gives them.
#[derive(Clone, Debug)]
pub struct Leg {
    /// `LF`, `LH`, `RH`, `RF` or the robot's own names.
    pub name: String,
    /// URDF joint names HAA, HFE, KFE.
    pub joints: [String; 3],
}

/// The tree: bodies in topological order (parents first), feet and legs.
#[derive(Clone, Debug)]
pub struct Model {
    /// Bodies, parents before children.
    pub bodies: Vec<Body>,
    /// Feet in leg order.
    pub feet: [Foot; LEGS],
    /// Legs in the conventions' order.
    pub legs: [Leg; LEGS],
    /// Bodies with mass: the segments of the edge-moment sum.
    pub segments: Vec<usize>,
}

impl Model {
    /// Assembles a model; the segments are the bodies with mass.
    pub fn new(bodies: Vec<Body>, feet: [Foot; LEGS], legs: [Leg; LEGS]) -> Model {
        let segments = (0..bodies.len()).filter(|&b| bodies[b].mass.mass > 0.0).collect();
        Model { bodies, feet, legs, segments }
    }

    /// Total mass, kg.
    pub fn total_mass(&self) -> f64 {
        self.bodies.iter().map(|b| b.mass.mass).sum()
    }

    /// Bodies on the chain from the world to `body`, `body` last.
    pub fn chain(&self, body: usize) -> Vec<usize> {
        let mut chain = Vec::new();
        let mut current = Some(body);
        while let Some(b) = current {
            chain.push(b);
            current = self.bodies[b].parent;
        }
        chain.reverse();
        chain
    }

    /// Names of the 18 coordinates in q order, for labels: `x … yaw`, then the joints.
    pub fn coordinate_names(&self) -> [String; NV] {
        let mut names: [String; NV] = Default::default();
        for body in &self.bodies {
            names[body.v_index] = body.joint_name.clone();
        }
        names
    }
}
