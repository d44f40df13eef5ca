//! Small fixed-size vectors and matrices over any [`Scalar`]: just what the
//! algorithms need, written so that a symbolic scalar records clean graphs.

use crate::scalar::Scalar;

/// A 3-vector.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Vec3<S>(pub [S; 3]);

/// A 3×3 matrix, row-major: `Mat3(m)[i][j]` is row i, column j.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mat3<S>(pub [[S; 3]; 3]);

impl<S: Scalar> Vec3<S> {
    /// The zero vector.
    pub fn zero() -> Self {
        Vec3([S::zero(); 3])
    }
    /// A constant vector.
    pub fn constant(v: [f64; 3]) -> Self {
        Vec3(v.map(S::from_f64))
    }
    /// Component i.
    pub fn at(&self, i: usize) -> S {
        self.0[i]
    }
    /// Sum.
    pub fn add(&self, o: &Self) -> Self {
        Vec3([self.0[0] + o.0[0], self.0[1] + o.0[1], self.0[2] + o.0[2]])
    }
    /// Difference.
    pub fn sub(&self, o: &Self) -> Self {
        Vec3([self.0[0] - o.0[0], self.0[1] - o.0[1], self.0[2] - o.0[2]])
    }
    /// Scaled by s.
    pub fn scale(&self, s: S) -> Self {
        Vec3(self.0.map(|x| x * s))
    }
    /// Negated.
    pub fn neg(&self) -> Self {
        Vec3(self.0.map(|x| -x))
    }
    /// Dot product.
    pub fn dot(&self, o: &Self) -> S {
        self.0[0] * o.0[0] + self.0[1] * o.0[1] + self.0[2] * o.0[2]
    }
    /// Cross product `self × o`.
    pub fn cross(&self, o: &Self) -> Self {
        let [a, b, c] = self.0;
        let [x, y, z] = o.0;
        Vec3([b * z - c * y, c * x - a * z, a * y - b * x])
    }
    /// Labels each component `name_x`, `name_y`, `name_z` for generated code.
    pub fn label(&self, name: &str) -> Self {
        let [x, y, z] = self.0;
        Vec3([x.label(&format!("{name}_x")), y.label(&format!("{name}_y")), z.label(&format!("{name}_z"))])
    }
}

impl<S: Scalar> Mat3<S> {
    /// The identity.
    pub fn identity() -> Self {
        let (o, z) = (S::one(), S::zero());
        Mat3([[o, z, z], [z, o, z], [z, z, o]])
    }
    /// A constant matrix.
    pub fn constant(m: [[f64; 3]; 3]) -> Self {
        Mat3(m.map(|r| r.map(S::from_f64)))
    }
    /// Transpose.
    pub fn transpose(&self) -> Self {
        let m = &self.0;
        Mat3([0, 1, 2].map(|i| [m[0][i], m[1][i], m[2][i]]))
    }
    /// Matrix × vector.
    pub fn mul_vec(&self, v: &Vec3<S>) -> Vec3<S> {
        Vec3(self.0.map(|row| Vec3(row).dot(v)))
    }
    /// Transpose × vector, without forming the transpose.
    pub fn tr_mul_vec(&self, v: &Vec3<S>) -> Vec3<S> {
        self.transpose().mul_vec(v)
    }
    /// Matrix product.
    pub fn mul(&self, o: &Self) -> Self {
        let t = o.transpose();
        Mat3(self.0.map(|row| t.0.map(|col| Vec3(row).dot(&Vec3(col)))))
    }
    /// Column j.
    pub fn column(&self, j: usize) -> Vec3<S> {
        Vec3([self.0[0][j], self.0[1][j], self.0[2][j]])
    }
    /// Sum.
    pub fn add(&self, o: &Self) -> Self {
        Mat3([0, 1, 2].map(|i| [0, 1, 2].map(|j| self.0[i][j] + o.0[i][j])))
    }
    /// Difference.
    pub fn sub(&self, o: &Self) -> Self {
        Mat3([0, 1, 2].map(|i| [0, 1, 2].map(|j| self.0[i][j] - o.0[i][j])))
    }
    /// The skew matrix `[v]×`, with `[v]× w = v × w`.
    pub fn skew(v: &Vec3<S>) -> Self {
        let [x, y, z] = v.0;
        let o = S::zero();
        Mat3([[o, -z, y], [z, o, -x], [-y, x, o]])
    }
    /// Rotation by an angle about the unit axis `a` (Rodrigues), given its
    /// sine and cosine so that each joint angle gets one `sin` and one `cos`:
    /// `R = a aᵀ + (I − a aᵀ) cos + [a]× sin`, constants folded per entry.
    pub fn axis_angle(a: [f64; 3], sin: S, cos: S) -> Self {
        let k = [[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]];
        Mat3([0, 1, 2].map(|i| {
            [0, 1, 2].map(|j| {
                let outer = a[i] * a[j];
                let identity = if i == j { 1.0 } else { 0.0 };
                S::from_f64(outer) + S::from_f64(identity - outer) * cos + S::from_f64(k[i][j]) * sin
            })
        }))
    }
    /// Inverse in closed form (adjugate over determinant).
    pub fn inverse(&self) -> Self {
        let m = &self.0;
        let cof = |r0: usize, r1: usize, c0: usize, c1: usize| m[r0][c0] * m[r1][c1] - m[r0][c1] * m[r1][c0];
        let adj = Mat3([
            [cof(1, 2, 1, 2), -cof(0, 2, 1, 2), cof(0, 1, 1, 2)],
            [-cof(1, 2, 0, 2), cof(0, 2, 0, 2), -cof(0, 1, 0, 2)],
            [cof(1, 2, 0, 1), -cof(0, 2, 0, 1), cof(0, 1, 0, 1)],
        ]);
        let det = m[0][0] * adj.0[0][0] + m[0][1] * adj.0[1][0] + m[0][2] * adj.0[2][0];
        let inv_det = S::one() / det;
        Mat3(adj.0.map(|row| row.map(|x| x * inv_det)))
    }
}
