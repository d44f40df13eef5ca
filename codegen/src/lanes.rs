//! Leg-parallel grouping: the legs compute the same expressions with other
//! constants, so each leg's node is grouped with its counterparts in the
//! other legs and the emitter computes them at once, one lane per leg
//! (superword-level parallelism on the expression graph).
//!
//! Groups grow from the leaves up. The legs' inputs (and their sines and
//! cosines) form the first groups. A node then joins a group with the nodes
//! of the other legs that do the same operation on operands of the same
//! groups, constants and the base's nodes counting as alike (they become a
//! vector of constants, or a vector gathered from scalars), negations and the
//! sign of a difference ignored (each lane carries its sign,
//! [`Group::negated`]). All four legs make a 4-lane group; where the left
//! and the right legs differ (a URDF whose mirrored frames differ in a
//! rounding-sized rotation entry), the two left legs and the two right legs
//! make 2-lane groups. Grouping never changes what a lane computes: the
//! emitter reads every operand from its own lane.

use crate::sym::{Expr, Graph, Node};
use std::collections::HashMap;

/// The most lanes of a group: one per leg.
pub const LANES: usize = 4;

/// The leg sets of 2-lane groups: the left legs (LF, LH) and the right legs (RH, RF).
const PAIRS: [[usize; 2]; 2] = [[0, 1], [2, 3]];

/// Nodes of different legs (one per lane, legs in increasing order), computed together.
#[derive(Clone, Debug)]
pub struct Group {
    /// The node of each lane.
    pub nodes: Vec<Expr>,
    /// Whether a lane holds the negated value of its node.
    pub negated: Vec<bool>,
}

/// The groups of a kernel and where each node sits in them.
#[derive(Clone, Debug, Default)]
pub struct Lanes {
    /// Groups, ordered by the creation of their first node.
    pub groups: Vec<Group>,
    /// Group and lane of each grouped node.
    pub place: HashMap<Expr, (usize, usize)>,
}

/// Where the leg inputs are: for each input of the graph, its leg and its
/// place among that leg's inputs (`None` for the base's inputs).
pub type LegInputs = Vec<Option<(usize, u32)>>;

/// An operand of a one-leg node, up to its sign.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
enum Operand {
    /// A node of a group.
    Group(usize),
    /// Any constant.
    Constant,
    /// A node of the base (or of several legs).
    Shared,
}

/// What makes nodes of different legs alike.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
enum Key {
    /// A leg input (by its place in the leg), or its sine (1) or cosine (2).
    Leaf(u8, u32),
    /// `±a ± b`, operands sorted.
    Sum([Operand; 2]),
    /// `a · b`, operands sorted.
    Product([Operand; 2]),
    /// `a / b`.
    Quotient([Operand; 2]),
    /// `√a`.
    Root(Operand),
}

/// An operand with its negations stripped: `(node, negated)`.
pub fn strip(graph: &Graph, mut e: Expr) -> (Expr, bool) {
    let mut negated = false;
    while let Node::Neg(x) = graph.node(e) {
        e = x;
        negated = !negated;
    }
    (e, negated)
}

/// The leg each node belongs to: `Some(leg)` for the nodes whose operands
/// of the legs are all that leg's (the base's nodes, even those that depend on
/// every leg, such as the base's factors of `M`, count as shared), and for
/// the base's nodes that depend on no leg and that only that leg's nodes use
/// (a hip's position, say); `None` for the rest of the base's nodes and for
/// nodes of several legs.
fn one_leg(graph: &Graph, live: &[Expr], legs: &LegInputs) -> HashMap<Expr, Option<usize>> {
    // Per node: the legs it depends on, and the leg of its own (if any).
    let mut mask: HashMap<Expr, u8> = HashMap::new();
    let mut own: HashMap<Expr, Option<usize>> = HashMap::new();
    let mut users: HashMap<Expr, Vec<Expr>> = HashMap::new();
    for &e in live {
        let (m, leg) = match graph.node(e) {
            Node::Input(n) => {
                let leg = legs[n as usize].map(|(leg, _)| leg);
                (leg.map_or(0, |l| 1 << l), leg)
            }
            node => {
                let operands = node.operands();
                let m = operands.iter().fold(0, |m, o| m | mask[o]);
                // The legs of the operands that are a leg's own.
                let of_legs = operands.iter().filter_map(|o| own[o]).fold(0u8, |m, l| m | 1 << l);
                let leg = (of_legs.count_ones() == 1).then(|| of_legs.trailing_zeros() as usize);
                (m, leg)
            }
        };
        mask.insert(e, m);
        own.insert(e, leg);
        for o in graph.node(e).operands() {
            users.entry(o).or_default().push(e);
        }
    }
    let mut leg_of: HashMap<Expr, Option<usize>> = HashMap::new();
    for &e in live.iter().rev() {
        let leg = match graph.node(e) {
            _ if own[&e].is_some() => own[&e],
            Node::Const(_) | Node::Input(_) => None,
            _ if mask[&e] == 0 => {
                let mut user_legs = users.get(&e).into_iter().flatten().map(|u| leg_of[u]);
                let first = user_legs.next().flatten();
                first.filter(|&l| user_legs.all(|u| u == Some(l)))
            }
            _ => None,
        };
        leg_of.insert(e, leg);
    }
    leg_of
}

/// Groups the nodes `live` (topological order) of the legs.
pub fn group(graph: &Graph, live: &[Expr], legs: &LegInputs) -> Lanes {
    let leg_of = one_leg(graph, live, legs);
    // The legs' users of each node, negations looked through.
    let mut users: HashMap<Expr, Vec<Expr>> = HashMap::new();
    for &e in live {
        if leg_of[&e].is_some() && !matches!(graph.node(e), Node::Neg(_)) {
            for o in graph.node(e).operands() {
                users.entry(strip(graph, o).0).or_default().push(e);
            }
        }
    }
    let mut lanes = Lanes::default();
    let mut frontier: Vec<Expr> = live.iter().copied().filter(|e| leg_of[e].is_some()).collect();
    while !frontier.is_empty() {
        // Per key, each leg's ready nodes in creation order.
        let mut buckets: HashMap<Key, [Vec<Expr>; LANES]> = HashMap::new();
        let mut keys_in_order = Vec::new();
        for &e in &frontier {
            // The frontier holds unplaced leg nodes, each once.
            let Some(leg) = leg_of[&e] else { continue };
            let Some(key) = key(graph, e, legs, &lanes, &leg_of) else { continue };
            let bucket = buckets.entry(key.clone()).or_insert_with(|| {
                keys_in_order.push(key);
                Default::default()
            });
            bucket[leg].push(e);
        }
        let before = lanes.groups.len();
        for key in keys_in_order {
            let lists = &buckets[&key];
            // The k-th ready node of each leg in `legs`.
            let column = |legs: &[usize], k: usize| legs.iter().map(|&l| lists[l][k]).collect::<Vec<_>>();
            let quads = lists.iter().map(Vec::len).min().unwrap_or(0);
            (0..quads).for_each(|k| lanes.push(column(&[0, 1, 2, 3], k)));
            for pair in PAIRS {
                let n = pair.iter().map(|&l| lists[l].len()).min().unwrap_or(0);
                (quads..n).for_each(|k| lanes.push(column(&pair, k)));
            }
        }
        let mut next: Vec<Expr> = lanes.groups[before..]
            .iter()
            .flat_map(|g| g.nodes.iter().flat_map(|e| users.get(e).into_iter().flatten().copied()))
            .filter(|u| !lanes.place.contains_key(u))
            .collect();
        next.sort();
        next.dedup();
        frontier = next;
    }
    let mut groups = std::mem::take(&mut lanes.groups);
    groups.sort_by_key(|g| g.nodes[0]);
    Lanes::of(groups)
}

impl Lanes {
    /// The lanes of `groups`.
    pub fn of(groups: Vec<Group>) -> Lanes {
        let mut lanes = Lanes::default();
        for g in groups {
            lanes.push(g.nodes);
        }
        lanes
    }

    fn push(&mut self, nodes: Vec<Expr>) {
        let g = self.groups.len();
        for (l, &e) in nodes.iter().enumerate() {
            self.place.insert(e, (g, l));
        }
        let negated = vec![false; nodes.len()];
        self.groups.push(Group { nodes, negated });
    }

    /// Whether the group computes leaves (inputs, sines and cosines) that are
    /// also scalars, rather than operations.
    pub fn is_leaf(&self, graph: &Graph, g: usize) -> bool {
        matches!(graph.node(self.groups[g].nodes[0]), Node::Input(_) | Node::Sin(_) | Node::Cos(_))
    }
}

/// What a one-leg node has in common with its counterparts in the other legs;
/// `None` while an operand of its leg is in no group, and for what the lanes
/// do not compute.
fn key(
    graph: &Graph,
    e: Expr,
    legs: &LegInputs,
    lanes: &Lanes,
    leg_of: &HashMap<Expr, Option<usize>>,
) -> Option<Key> {
    let operand = |o: Expr| -> Option<Operand> {
        let (o, _) = strip(graph, o);
        if graph.constant(o).is_some() {
            Some(Operand::Constant)
        } else if leg_of[&o].is_none() {
            Some(Operand::Shared)
        } else {
            lanes.place.get(&o).map(|&(g, _)| Operand::Group(g))
        }
    };
    let pair = |a: Expr, b: Expr, sorted: bool| -> Option<[Operand; 2]> {
        let mut p = [operand(a)?, operand(b)?];
        if sorted {
            p.sort();
        }
        Some(p)
    };
    let leaf = |input: Expr, kind: u8| match graph.node(input) {
        Node::Input(n) => legs[n as usize].map(|(_, k)| Key::Leaf(kind, k)),
        _ => None,
    };
    match graph.node(e) {
        Node::Input(_) => leaf(e, 0),
        Node::Sin(a) => leaf(a, 1),
        Node::Cos(a) => leaf(a, 2),
        Node::Add(a, b) | Node::Sub(a, b) => pair(a, b, true).map(Key::Sum),
        Node::Mul(a, b) => pair(a, b, true).map(Key::Product),
        Node::Div(a, b) => pair(a, b, false).map(Key::Quotient),
        Node::Sqrt(a) => operand(a).map(Key::Root),
        Node::Neg(_) | Node::Const(_) => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scalar::Scalar;

    /// Per leg `k_l · sin q_l + (x − j_l) · cos q_l`, the base input `x`
    /// shared; `extra` adds `1e-12 · q_l` to the legs it names (as a URDF
    /// rounding would). Returns the graph, all its nodes and the leg inputs.
    fn legs_graph(extra: &[usize]) -> (Graph, Vec<Expr>, LegInputs) {
        Graph::begin();
        let x = Graph::input("x", "q", &[0]);
        for l in 0..LANES {
            let q = Graph::input(&format!("q{l}"), "q", &[1 + l]);
            let (k, j) = (Expr::from_f64(0.1 + l as f64), Expr::from_f64(0.3 * (l as f64 - 1.5)));
            let y = k * q.sin() + (x - j) * q.cos();
            if extra.contains(&l) {
                let _ = y + Expr::from_f64(1e-12) * q;
            }
        }
        let graph = Graph::take();
        let live = (0..graph.nodes.len() as u32).map(Expr).collect();
        // Input 0 is the base's `x`, input 1 + l leg l's angle.
        let legs = (0..=LANES).map(|n| (n > 0).then(|| (n - 1, 0))).collect();
        (graph, live, legs)
    }

    /// Each group holds one node per lane, of its own leg, all the same operation.
    fn assert_well_formed(graph: &Graph, lanes: &Lanes, leg_of: &HashMap<Expr, Option<usize>>) {
        for g in &lanes.groups {
            let legs: Vec<usize> = g.nodes.iter().map(|e| leg_of[e].expect("a leg's node")).collect();
            assert!(legs == [0, 1, 2, 3] || legs == [0, 1] || legs == [2, 3], "lanes {legs:?}");
            let kind = |e: &Expr| std::mem::discriminant(&graph.node(*e));
            let sum = |e: &Expr| matches!(graph.node(*e), Node::Add(..) | Node::Sub(..));
            assert!(g.nodes.iter().all(|e| kind(e) == kind(&g.nodes[0]) || (sum(e) && sum(&g.nodes[0]))));
        }
    }

    #[test]
    fn alike_legs_make_four_lane_groups_of_every_operation() {
        let (graph, live, legs) = legs_graph(&[]);
        let lanes = group(&graph, &live, &legs);
        let leg_of = one_leg(&graph, &live, &legs);
        assert_well_formed(&graph, &lanes, &leg_of);
        assert!(lanes.groups.iter().all(|g| g.nodes.len() == LANES));
        let ops = |e: &Expr| !matches!(graph.node(*e), Node::Const(_) | Node::Neg(_));
        let leg_nodes = live.iter().filter(|e| leg_of[e].is_some() && ops(e)).count();
        assert_eq!(lanes.place.len(), leg_nodes, "every leg node in a group");
    }

    #[test]
    fn leg_nodes_that_read_a_sum_over_every_leg_stay_in_the_lanes() {
        // Per leg `y_l` as in `legs_graph`, their sum `s` over the legs (a base
        // node that depends on every leg), then per leg `y_l · s + q_l`.
        Graph::begin();
        let x = Graph::input("x", "q", &[0]);
        let (mut ys, mut qs) = (Vec::new(), Vec::new());
        for l in 0..LANES {
            let q = Graph::input(&format!("q{l}"), "q", &[1 + l]);
            let k = Expr::from_f64(0.1 + l as f64);
            ys.push(k * q.sin() + x * q.cos());
            qs.push(q);
        }
        let sum = ys[1..].iter().fold(ys[0], |acc, &y| acc + y);
        let zs: Vec<Expr> = ys.iter().zip(&qs).map(|(&y, &q)| y * sum + q).collect();
        let graph = Graph::take();
        let live: Vec<Expr> = (0..graph.nodes.len() as u32).map(Expr).collect();
        let legs: LegInputs = (0..=LANES).map(|n| (n > 0).then(|| (n - 1, 0))).collect();
        let lanes = group(&graph, &live, &legs);
        assert_well_formed(&graph, &lanes, &one_leg(&graph, &live, &legs));
        let places: Vec<_> = zs.iter().map(|z| lanes.place.get(z).copied()).collect();
        let g = places[0].expect("leg 0's last node in a group").0;
        assert_eq!(places, (0..LANES).map(|l| Some((g, l))).collect::<Vec<_>>());
        assert_eq!(one_leg(&graph, &live, &legs)[&sum], None, "the sum over the legs is the base's");
    }

    #[test]
    fn left_and_right_legs_that_differ_make_two_lane_groups() {
        let (graph, live, legs) = legs_graph(&[0, 1]);
        let lanes = group(&graph, &live, &legs);
        assert_well_formed(&graph, &lanes, &one_leg(&graph, &live, &legs));
        let pairs = lanes.groups.iter().filter(|g| g.nodes.len() == 2).count();
        assert!(pairs >= 2, "the extra term and its sum pair the left legs: {pairs} pairs");
        assert!(lanes.groups.iter().any(|g| g.nodes.len() == LANES), "the common part stays 4-lane");
    }
}
