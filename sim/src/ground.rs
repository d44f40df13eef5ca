//! Ground geometry shared by the controller (contact frames) and the simulator.

use crate::settings::{Terrain, TerrainKind};
use nalgebra::{Matrix3, Vector3};
use pushrec_generated::Normals;

/// The ground plane through the origin and its contact properties.
#[derive(Debug, Clone, PartialEq)]
pub struct Ground {
    /// Shape and compliance.
    pub kind: TerrainKind,
    /// Contact frame, world: columns are tangent 1 (up the slope, +x on flat),
    /// tangent 2 (+y) and the outward normal.
    pub frame: Matrix3<f64>,
    /// Coulomb friction coefficient.
    pub mu: f64,
    /// Vertical stiffness per foot, N/m (soft ground).
    pub stiffness: f64,
    /// Vertical damping per foot, N·s/m (soft ground).
    pub damping: f64,
}

impl Ground {
    /// The ground a scenario describes.
    pub fn new(terrain: &Terrain) -> Ground {
        let a = terrain.incline_deg.to_radians();
        let (s, c) = a.sin_cos();
        let frame = Matrix3::from_columns(&[
            Vector3::new(c, 0.0, s),
            Vector3::new(0.0, 1.0, 0.0),
            Vector3::new(-s, 0.0, c),
        ]);
        Ground {
            kind: terrain.kind,
            frame,
            mu: terrain.mu,
            stiffness: terrain.stiffness,
            damping: terrain.damping,
        }
    }

    /// Outward unit normal, world.
    pub fn normal(&self) -> Vector3<f64> {
        self.frame.column(2).into_owned()
    }

    /// The normal under each of the four feet, for the kernels (ball feet touch
    /// the plane at `p_centre − r n`).
    pub fn normals(&self) -> Normals {
        [self.normal().into(); 4]
    }

    /// Signed height of a point above the ground along the normal, m.
    pub fn height(&self, p: &Vector3<f64>) -> f64 {
        self.normal().dot(p)
    }

    /// Base pitch that aligns the body with the slope (0 on level ground), rad.
    pub fn base_pitch(&self) -> f64 {
        -self.frame[(2, 0)].atan2(self.frame[(0, 0)])
    }
}
