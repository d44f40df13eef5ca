//! Stance sets (conventions, *Stance sets*): which feet are on the ground, the
//! independent coordinates `β` (the base, then each swing leg's joints), and
//! that set's stance map `q̈ = S_P β̈ + c_P` and edge rows `M_e = L¹_P β̈ + L²_P`.
//!
//! Nothing here is generated: a stance leg's rows of `S_P` are the four-foot
//! kernel's (they depend on that leg's Jacobian alone), a swing leg's are the
//! identity on its own entries of `β`, and the edge moments of any foot pair
//! follow from the segments' wrench map, which the `all` kernel computes
//! ([`KernelOutputs::wrench_gain`]). With all four feet down the rows are the
//! four-foot kernel's outputs themselves, bit for bit.

use crate::kernels::KernelOutputs;
use crate::linalg::Mat3;
use crate::model::{EDGES, LEGS, NV};
use std::fmt;

/// Most entries of `β`: the base and two swing legs (a two-foot stance).
pub const MAX_BETA: usize = 12;
/// Most support edges (four feet down).
pub const MAX_EDGES: usize = 4;

/// The feet in contact, leg order (`true` = in stance). At least two feet.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct StanceSet([bool; LEGS]);

/// Why a stance set was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum StanceError {
    /// Fewer than two feet on the ground: no support to balance on.
    #[error("a stance set needs at least two feet on the ground, this one has {0}")]
    TooFewFeet(usize),
    /// A written set with a character that is not a leg number 1–4, or a repeated leg.
    #[error(
        "`{0}` is not a stance set: write the legs on the ground as digits 1–4 in cycle order, e.g. `123`"
    )]
    Unreadable(char),
}

impl StanceSet {
    /// All four feet down.
    pub const ALL: StanceSet = StanceSet([true; LEGS]);

    /// The set with the feet `feet` on the ground (leg order).
    pub fn new(feet: [bool; LEGS]) -> Result<StanceSet, StanceError> {
        let set = StanceSet(feet);
        match set.count() {
            n if n < 2 => Err(StanceError::TooFewFeet(n)),
            _ => Ok(set),
        }
    }

    /// The feet in stance, leg order.
    pub fn feet(self) -> [bool; LEGS] {
        self.0
    }

    /// Whether leg `leg` (0-based, leg order) is in stance.
    pub fn in_stance(self, leg: usize) -> bool {
        self.0[leg]
    }

    /// Number of feet on the ground.
    pub fn count(self) -> usize {
        self.0.iter().filter(|&&s| s).count()
    }

    /// Whether all four feet are down.
    pub fn is_all(self) -> bool {
        self == StanceSet::ALL
    }

    /// Entries of `β`: `6 + 3 ·` (swing legs).
    pub fn dim(self) -> usize {
        6 + 3 * (LEGS - self.count())
    }

    /// The first entry of `β` holding swing leg `leg`'s joints, `None` for a stance leg.
    pub fn beta_column(self, leg: usize) -> Option<usize> {
        let before = (0..leg).filter(|&l| !self.0[l]).count();
        (!self.0[leg]).then_some(6 + 3 * before)
    }

    /// The support edges `(i, j)` (edge `ij` from foot j to foot i, 0-based legs)
    /// in the conventions' output order `(s_m s_1), (s_{m−1} s_m), …, (s_1 s_2)`,
    /// and how many there are. With all four feet, [`EDGES`].
    pub fn edges(self) -> ([(usize, usize); MAX_EDGES], usize) {
        let mut stance = [0; LEGS];
        let m = (0..LEGS).filter(|&l| self.0[l]).fold(0, |n, l| {
            stance[n] = l;
            n + 1
        });
        let mut edges = [(0, 0); MAX_EDGES];
        for (e, edge) in edges.iter_mut().enumerate().take(m) {
            *edge = (stance[(2 * m - 1 - e) % m], stance[(2 * m - e) % m]);
        }
        (edges, m)
    }
}

impl Default for StanceSet {
    fn default() -> Self {
        StanceSet::ALL
    }
}

impl fmt::Display for StanceSet {
    /// The legs on the ground as digits in cycle order, e.g. `123`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for leg in (0..LEGS).filter(|&l| self.0[l]) {
            write!(f, "{}", leg + 1)?;
        }
        Ok(())
    }
}

impl std::str::FromStr for StanceSet {
    type Err = StanceError;
    /// Reads `1234`, `123`, `24`, …
    fn from_str(s: &str) -> Result<StanceSet, StanceError> {
        let mut feet = [false; LEGS];
        for ch in s.trim().chars() {
            let leg = match ch.to_digit(10) {
                Some(d @ 1..=4) => d as usize - 1,
                _ => return Err(StanceError::Unreadable(ch)),
            };
            if feet[leg] {
                return Err(StanceError::Unreadable(ch));
            }
            feet[leg] = true;
        }
        StanceSet::new(feet)
    }
}

/// The stance map and edge rows of one stance set at one state. Columns past
/// [`StanceRows::dim`] and edges past [`StanceRows::edge_count`] are zero.
#[derive(Clone, Debug, PartialEq)]
pub struct StanceRows {
    /// The stance set.
    pub set: StanceSet,
    /// Entries of `β` in use.
    pub dim: usize,
    /// `S_P`, 18 × `dim` (of [`MAX_BETA`] columns).
    pub stance_map: [[f64; MAX_BETA]; NV],
    /// `c_P`, 18 (0 in a swing leg's rows).
    pub stance_offset: [f64; NV],
    /// The support edges, as [`StanceSet::edges`].
    pub edges: [(usize, usize); MAX_EDGES],
    /// Support edges in use.
    pub edge_count: usize,
    /// `L¹_P`, `edge_count` × `dim`, N·m per unit β̈.
    pub edge_gain: [[f64; MAX_BETA]; MAX_EDGES],
    /// `L²_P`, `edge_count`, N·m.
    pub edge_offset: [f64; MAX_EDGES],
}

impl Default for StanceRows {
    fn default() -> Self {
        StanceRows {
            set: StanceSet::ALL,
            dim: 6,
            stance_map: [[0.0; MAX_BETA]; NV],
            stance_offset: [0.0; NV],
            edges: EDGES,
            edge_count: MAX_EDGES,
            edge_gain: [[0.0; MAX_BETA]; MAX_EDGES],
            edge_offset: [0.0; MAX_EDGES],
        }
    }
}

impl StanceRows {
    /// The rows of `set` from the `all` kernel's outputs `k`.
    pub fn new(k: &KernelOutputs, set: StanceSet) -> StanceRows {
        let mut rows = StanceRows::default();
        rows.update(k, set);
        rows
    }

    /// The rows of `set` from the `all` kernel's outputs `k`, in place (no allocation).
    pub fn update(&mut self, k: &KernelOutputs, set: StanceSet) {
        *self = StanceRows { set, dim: set.dim(), ..StanceRows::default() };
        (self.edges, self.edge_count) = set.edges();
        self.write_stance_map(k);
        if set.is_all() {
            for e in 0..MAX_EDGES {
                self.edge_gain[e][..6].copy_from_slice(&k.edge_gain[e]);
            }
            self.edge_offset = k.edge_offset;
        } else {
            self.write_edge_rows(k);
        }
    }

    /// `S_P` and `c_P`: the base rows the identity, a stance leg's rows the four-foot
    /// map's, a swing leg's rows the identity on its own entries of `β`.
    fn write_stance_map(&mut self, k: &KernelOutputs) {
        for (v, row) in self.stance_map.iter_mut().enumerate() {
            let leg = v.checked_sub(6).map(|a| a / 3);
            match leg.and_then(|l| self.set.beta_column(l)) {
                Some(first) => row[first + (v - 6) % 3] = 1.0,
                None => {
                    row[..6].copy_from_slice(&k.stance_map[v]);
                    self.stance_offset[v] = k.stance_offset[v];
                }
            }
        }
    }

    /// Damps the stance feet's motion: `c_P` then keeps each stance foot's
    /// acceleration at `−damping · v_foot` (`v_foot = J q̇`, world, m/s;
    /// `damping` 1/s) instead of 0, and the edge rows follow. A held foot
    /// (`v_foot = 0`) is unchanged; a foot on a compliant ground gets a damper
    /// against its spring. Call after [`StanceRows::update`].
    pub fn damp_feet(&mut self, k: &KernelOutputs, qd: &[f64; NV], damping: f64) {
        for leg in (0..LEGS).filter(|&l| self.set.in_stance(l)) {
            let rows = &k.foot_jacobian[3 * leg..3 * leg + 3];
            let velocity: [f64; 3] =
                std::array::from_fn(|r| rows[r].iter().zip(qd).map(|(j, v)| j * v).sum());
            let block = Mat3(std::array::from_fn(|r| std::array::from_fn(|c| rows[r][6 + 3 * leg + c])));
            let inverse = block.inverse().0;
            for (i, row) in inverse.iter().enumerate() {
                let change: f64 = row.iter().zip(&velocity).map(|(a, v)| -damping * a * v).sum();
                self.stance_offset[6 + 3 * leg + i] += change;
            }
        }
        self.write_edge_rows(k);
    }

    /// `L¹_P`, `L²_P` from the wrench map: `W = W_q (S_P β̈ + c_P) + W_0`, then
    /// each edge `ij` takes `e_ij · (M_o − P_j × F)`.
    fn write_edge_rows(&mut self, k: &KernelOutputs) {
        let mut gain = [[0.0; MAX_BETA]; 6];
        let mut offset = k.wrench_offset;
        for (r, row) in k.wrench_gain.iter().enumerate() {
            for (v, &w) in row.iter().enumerate() {
                for (g, s) in gain[r].iter_mut().zip(&self.stance_map[v]) {
                    *g += w * s;
                }
                offset[r] += w * self.stance_offset[v];
            }
        }
        for e in 0..self.edge_count {
            let (i, j) = self.edges[e];
            let (pi, pj) = (k.feet[i], k.feet[j]);
            let d = [pi[0] - pj[0], pi[1] - pj[1], pi[2] - pj[2]];
            let length = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            let dir = d.map(|x| x / length);
            let about_foot = |w: [f64; 6]| {
                let f = [w[0], w[1], w[2]];
                let m = [w[3], w[4], w[5]];
                let moment = [
                    m[0] - (pj[1] * f[2] - pj[2] * f[1]),
                    m[1] - (pj[2] * f[0] - pj[0] * f[2]),
                    m[2] - (pj[0] * f[1] - pj[1] * f[0]),
                ];
                dir[0] * moment[0] + dir[1] * moment[1] + dir[2] * moment[2]
            };
            for (b, g) in self.edge_gain[e][..self.dim].iter_mut().enumerate() {
                *g = about_foot(std::array::from_fn(|r| gain[r][b]));
            }
            self.edge_offset[e] = about_foot(offset);
        }
    }

    /// `M_e = L¹_e β̈ + L²_e` for edge `e` at `β̈` (its first [`StanceRows::dim`] entries).
    pub fn edge_moment(&self, e: usize, beta_acc: &[f64]) -> f64 {
        self.edge_gain[e][..self.dim].iter().zip(beta_acc).map(|(g, a)| g * a).sum::<f64>()
            + self.edge_offset[e]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn edges_follow_the_conventions() {
        let name = |set: &str| {
            let set: StanceSet = set.parse().unwrap();
            let (edges, m) = set.edges();
            edges[..m].iter().map(|(i, j)| format!("{}{}", i + 1, j + 1)).collect::<Vec<_>>().join(" ")
        };
        assert_eq!(name("1234"), "41 34 23 12");
        assert_eq!(name("123"), "31 23 12");
        assert_eq!(name("134"), "41 34 13");
        assert_eq!(name("124"), "41 24 12");
        assert_eq!(name("234"), "42 34 23");
        assert_eq!(name("13"), "31 13");
        assert_eq!(name("24"), "42 24");
        assert_eq!(StanceSet::ALL.edges(), (EDGES, 4));
    }

    #[test]
    fn beta_holds_the_swing_legs_in_leg_order() {
        let set: StanceSet = "13".parse().unwrap();
        assert_eq!(set.dim(), 12);
        assert_eq!([0, 1, 2, 3].map(|l| set.beta_column(l)), [None, Some(6), None, Some(9)]);
        assert_eq!(set.to_string(), "13");
    }

    #[test]
    fn bad_sets_are_refused() {
        assert_eq!("1".parse::<StanceSet>(), Err(StanceError::TooFewFeet(1)));
        assert_eq!("".parse::<StanceSet>(), Err(StanceError::TooFewFeet(0)));
        assert_eq!("125".parse::<StanceSet>(), Err(StanceError::Unreadable('5')));
        assert_eq!("112".parse::<StanceSet>(), Err(StanceError::Unreadable('1')));
    }
}
