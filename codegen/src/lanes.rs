//! Leg-parallel grouping: the four legs compute the same expressions with
//! other constants, so each leg's node is grouped with its counterparts in the
//! other legs and the emitter computes the four at once, one lane per leg
//! (superword-level parallelism on the expression graph).
//!
//! Nodes are matched by shape: the operation, its operands' shapes, constants
//! as wildcards, negations and the sign of a difference ignored (each lane
//! carries its sign, [`Group::negated`]), inputs by their place in the leg.
//! A leg's nodes of one shape pair with the other legs' in creation order.
//! Grouping never changes what a lane computes, only which nodes share an
//! instruction: the emitter reads every operand from its own lane.

use crate::sym::{Expr, Graph, Node};
use std::collections::HashMap;

/// Number of lanes: one per leg.
pub const LANES: usize = 4;

/// Four nodes, one per leg (lane = leg index), computed together.
#[derive(Clone, Debug)]
pub struct Group {
    /// The node of each lane.
    pub nodes: [Expr; LANES],
    /// Whether a lane holds the negated value of its node.
    pub negated: [bool; LANES],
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
    /// A node of the same leg, by shape.
    Leg(u32),
    /// Any constant.
    Constant,
    /// A node of the base (or of several legs).
    Shared,
}

/// A node's shape, up to constants and signs.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
enum Shape {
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

/// The leg each node belongs to: `Some(leg)` for the nodes that depend on one
/// leg's inputs, and for the base's nodes that only that leg's nodes use (a
/// hip's position, say); `None` for the rest of the base's nodes and for
/// nodes of several legs.
fn one_leg(graph: &Graph, live: &[Expr], legs: &LegInputs) -> HashMap<Expr, Option<usize>> {
    let mut mask: HashMap<Expr, u8> = HashMap::new();
    let mut users: HashMap<Expr, Vec<Expr>> = HashMap::new();
    for &e in live {
        let m = match graph.node(e) {
            Node::Input(n) => legs[n as usize].map_or(0, |(leg, _)| 1 << leg),
            node => node.operands().iter().fold(0, |m, o| m | mask[o]),
        };
        mask.insert(e, m);
        for o in graph.node(e).operands() {
            users.entry(o).or_default().push(e);
        }
    }
    let mut leg_of: HashMap<Expr, Option<usize>> = HashMap::new();
    for &e in live.iter().rev() {
        let m = mask[&e];
        let leg = match graph.node(e) {
            _ if m.count_ones() == 1 => Some(m.trailing_zeros() as usize),
            Node::Const(_) | Node::Input(_) => None,
            _ if m == 0 => {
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

/// Groups the nodes `live` (topological order) of the four legs.
pub fn group(graph: &Graph, live: &[Expr], legs: &LegInputs) -> Lanes {
    let leg_of = one_leg(graph, live, legs);
    let mut shapes: HashMap<Shape, u32> = HashMap::new();
    let mut shape_of: HashMap<Expr, u32> = HashMap::new();
    // Per leg and shape, the nodes in creation order.
    let mut by_shape: [HashMap<u32, Vec<Expr>>; LANES] = Default::default();
    let mut order: Vec<u32> = Vec::new();
    for &e in live {
        let Some(leg) = leg_of[&e] else { continue };
        let Some(shape) = shape(graph, e, legs, &shape_of, &leg_of) else { continue };
        let next = shapes.len() as u32;
        let id = *shapes.entry(shape).or_insert(next);
        shape_of.insert(e, id);
        let list = by_shape[leg].entry(id).or_default();
        if list.is_empty() && leg == 0 {
            order.push(id);
        }
        list.push(e);
    }
    let mut groups = Vec::new();
    for id in order {
        let lists: [&[Expr]; LANES] =
            std::array::from_fn(|l| by_shape[l].get(&id).map_or(&[][..], |v| v.as_slice()));
        let n = lists.iter().map(|v| v.len()).min().unwrap_or(0);
        groups.extend(
            (0..n).map(|k| Group { nodes: std::array::from_fn(|l| lists[l][k]), negated: [false; LANES] }),
        );
    }
    groups.sort_by_key(|g| g.nodes[0]);
    Lanes::of(groups)
}

impl Lanes {
    /// The lanes of `groups`.
    pub fn of(groups: Vec<Group>) -> Lanes {
        let place = groups
            .iter()
            .enumerate()
            .flat_map(|(g, group)| group.nodes.iter().enumerate().map(move |(l, &e)| (e, (g, l))))
            .collect();
        Lanes { groups, place }
    }

    /// Whether the group computes leaves (inputs, sines and cosines) that are
    /// also scalars, rather than operations.
    pub fn is_leaf(&self, graph: &Graph, g: usize) -> bool {
        matches!(graph.node(self.groups[g].nodes[0]), Node::Input(_) | Node::Sin(_) | Node::Cos(_))
    }
}

/// The shape of a one-leg node; `None` for what the lanes do not compute.
fn shape(
    graph: &Graph,
    e: Expr,
    legs: &LegInputs,
    shape_of: &HashMap<Expr, u32>,
    leg_of: &HashMap<Expr, Option<usize>>,
) -> Option<Shape> {
    let operand = |o: Expr| -> Option<Operand> {
        let (o, _) = strip(graph, o);
        if graph.constant(o).is_some() {
            Some(Operand::Constant)
        } else if leg_of[&o].is_none() {
            Some(Operand::Shared)
        } else {
            shape_of.get(&o).map(|&s| Operand::Leg(s))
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
        Node::Input(n) => legs[n as usize].map(|(_, k)| Shape::Leaf(kind, k)),
        _ => None,
    };
    match graph.node(e) {
        Node::Input(_) => leaf(e, 0),
        Node::Sin(a) => leaf(a, 1),
        Node::Cos(a) => leaf(a, 2),
        Node::Add(a, b) | Node::Sub(a, b) => pair(a, b, true).map(Shape::Sum),
        Node::Mul(a, b) => pair(a, b, true).map(Shape::Product),
        Node::Div(a, b) => pair(a, b, false).map(Shape::Quotient),
        Node::Sqrt(a) => operand(a).map(Shape::Root),
        Node::Neg(_) | Node::Const(_) => None,
    }
}
