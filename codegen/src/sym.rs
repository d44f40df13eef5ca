//! A hash-consed symbolic expression graph: the [`Scalar`] that records what
//! the algorithms compute. Identical subexpressions are one node; constants
//! fold, and `x·0`, `x·1`, `x+0`, `x−x`, `−(−x)` simplify as nodes are made.
//!
//! The graph lives in a thread-local arena: [`Graph::begin`] starts a fresh
//! one, and [`Graph::take`] hands it to the emitter. Node indices are a
//! topological order (operands are always created before their users).

use crate::scalar::Scalar;
use std::cell::RefCell;
use std::collections::HashMap;
use std::ops::{Add, Div, Mul, Neg, Sub};

/// A handle to a node of the current thread's graph.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Expr(pub u32);

/// One node: a constant, an input, or an operation on earlier nodes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Node {
    /// A constant (the bits of an `f64`, `-0.0` normalised to `0.0`).
    Const(u64),
    /// Input number n of [`Graph::inputs`].
    Input(u32),
    /// `a + b` (operands ordered).
    Add(Expr, Expr),
    /// `a − b`.
    Sub(Expr, Expr),
    /// `a · b` (operands ordered).
    Mul(Expr, Expr),
    /// `a / b`.
    Div(Expr, Expr),
    /// `−a`.
    Neg(Expr),
    /// `sin a`.
    Sin(Expr),
    /// `cos a`.
    Cos(Expr),
    /// `√a`.
    Sqrt(Expr),
}

impl Node {
    /// The operands of the node.
    pub fn operands(&self) -> Vec<Expr> {
        match *self {
            Node::Const(_) | Node::Input(_) => vec![],
            Node::Add(a, b) | Node::Sub(a, b) | Node::Mul(a, b) | Node::Div(a, b) => vec![a, b],
            Node::Neg(a) | Node::Sin(a) | Node::Cos(a) | Node::Sqrt(a) => vec![a],
        }
    }
}

/// An input of the generated function: its local name and where it is read from.
#[derive(Clone, Debug, PartialEq)]
pub struct Input {
    /// Local variable name, e.g. `q_lf_haa`.
    pub name: String,
    /// Array parameter it comes from, e.g. `q`.
    pub array: String,
    /// Index into that array.
    pub index: usize,
}

/// The expression arena.
#[derive(Default, Debug)]
pub struct Graph {
    /// Nodes in creation (topological) order.
    pub nodes: Vec<Node>,
    /// Human-readable names given with [`Scalar::label`].
    pub labels: HashMap<Expr, String>,
    /// The inputs.
    pub inputs: Vec<Input>,
    interned: HashMap<Node, Expr>,
}

thread_local! {
    static GRAPH: RefCell<Graph> = RefCell::new(Graph::default());
}

impl Graph {
    /// Starts a fresh graph on this thread.
    pub fn begin() {
        GRAPH.with(|g| *g.borrow_mut() = Graph::default());
    }

    /// Takes the graph built on this thread, leaving an empty one.
    pub fn take() -> Graph {
        GRAPH.with(|g| std::mem::take(&mut *g.borrow_mut()))
    }

    /// A new input read from `array[index]`, named `name` in generated code.
    pub fn input(name: &str, array: &str, index: usize) -> Expr {
        GRAPH.with(|g| {
            let mut g = g.borrow_mut();
            let n = g.inputs.len() as u32;
            g.inputs.push(Input { name: name.to_string(), array: array.to_string(), index });
            g.intern(Node::Input(n))
        })
    }

    /// The node behind a handle.
    pub fn node(&self, e: Expr) -> Node {
        self.nodes[e.0 as usize]
    }

    /// The constant value of a node, if it is one.
    pub fn constant(&self, e: Expr) -> Option<f64> {
        match self.node(e) {
            Node::Const(bits) => Some(f64::from_bits(bits)),
            _ => None,
        }
    }

    fn intern(&mut self, node: Node) -> Expr {
        if let Some(&e) = self.interned.get(&node) {
            return e;
        }
        let e = Expr(self.nodes.len() as u32);
        self.nodes.push(node);
        self.interned.insert(node, e);
        e
    }
}

fn with<R>(f: impl FnOnce(&mut Graph) -> R) -> R {
    GRAPH.with(|g| f(&mut g.borrow_mut()))
}

fn constant(v: f64) -> Expr {
    with(|g| g.intern(Node::Const((v + 0.0).to_bits())))
}

fn value(e: Expr) -> Option<f64> {
    with(|g| g.constant(e))
}

fn node(e: Expr) -> Node {
    with(|g| g.node(e))
}

fn make(n: Node) -> Expr {
    with(|g| g.intern(n))
}

fn ordered(a: Expr, b: Expr) -> (Expr, Expr) {
    if a <= b {
        (a, b)
    } else {
        (b, a)
    }
}

// Float comparisons read clearer as guards than as literal patterns.
#[allow(clippy::redundant_guards)]
fn add(a: Expr, b: Expr) -> Expr {
    match (value(a), value(b), node(a), node(b)) {
        (Some(x), Some(y), ..) => constant(x + y),
        (Some(x), ..) if x == 0.0 => b,
        (_, Some(y), ..) if y == 0.0 => a,
        (.., Node::Neg(y)) => sub(a, y),
        (_, _, Node::Neg(x), _) => sub(b, x),
        _ => {
            let (a, b) = ordered(a, b);
            make(Node::Add(a, b))
        }
    }
}

// Float comparisons read clearer as guards than as literal patterns.
#[allow(clippy::redundant_guards)]
fn sub(a: Expr, b: Expr) -> Expr {
    match (value(a), value(b), node(b)) {
        (Some(x), Some(y), _) => constant(x - y),
        (_, Some(y), _) if y == 0.0 => a,
        (Some(x), ..) if x == 0.0 => neg(b),
        _ if a == b => constant(0.0),
        (.., Node::Neg(y)) => add(a, y),
        _ => make(Node::Sub(a, b)),
    }
}

// Float comparisons read clearer as guards than as literal patterns.
#[allow(clippy::redundant_guards)]
fn mul(a: Expr, b: Expr) -> Expr {
    match (value(a), value(b), node(a), node(b)) {
        (Some(x), Some(y), ..) => constant(x * y),
        (Some(x), ..) | (_, Some(x), ..) if x == 0.0 => constant(0.0),
        (Some(x), ..) if x == 1.0 => b,
        (_, Some(y), ..) if y == 1.0 => a,
        (Some(x), ..) if x == -1.0 => neg(b),
        (_, Some(y), ..) if y == -1.0 => neg(a),
        (_, _, Node::Neg(x), _) => neg(mul(x, b)),
        (.., Node::Neg(y)) => neg(mul(a, y)),
        _ => {
            let (a, b) = ordered(a, b);
            make(Node::Mul(a, b))
        }
    }
}

// Float comparisons read clearer as guards than as literal patterns.
#[allow(clippy::redundant_guards)]
fn div(a: Expr, b: Expr) -> Expr {
    match (value(a), value(b)) {
        (Some(x), Some(y)) => constant(x / y),
        (Some(x), _) if x == 0.0 => constant(0.0),
        (_, Some(y)) if y == 1.0 => a,
        _ => make(Node::Div(a, b)),
    }
}

fn neg(a: Expr) -> Expr {
    match (value(a), node(a)) {
        (Some(x), _) => constant(-x),
        (_, Node::Neg(x)) => x,
        (_, Node::Sub(x, y)) => sub(y, x),
        _ => make(Node::Neg(a)),
    }
}

fn unary(a: Expr, fold: fn(f64) -> f64, wrap: fn(Expr) -> Node) -> Expr {
    match value(a) {
        Some(x) => constant(fold(x)),
        None => make(wrap(a)),
    }
}

impl Add for Expr {
    type Output = Expr;
    fn add(self, o: Expr) -> Expr {
        add(self, o)
    }
}
impl Sub for Expr {
    type Output = Expr;
    fn sub(self, o: Expr) -> Expr {
        sub(self, o)
    }
}
impl Mul for Expr {
    type Output = Expr;
    fn mul(self, o: Expr) -> Expr {
        mul(self, o)
    }
}
impl Div for Expr {
    type Output = Expr;
    fn div(self, o: Expr) -> Expr {
        div(self, o)
    }
}
impl Neg for Expr {
    type Output = Expr;
    fn neg(self) -> Expr {
        neg(self)
    }
}

impl Scalar for Expr {
    fn from_f64(v: f64) -> Self {
        constant(v)
    }
    fn sin(self) -> Self {
        unary(self, f64::sin, Node::Sin)
    }
    fn cos(self) -> Self {
        unary(self, f64::cos, Node::Cos)
    }
    fn sqrt(self) -> Self {
        unary(self, f64::sqrt, Node::Sqrt)
    }
    fn label(self, name: &str) -> Self {
        with(|g| {
            if !matches!(g.node(self), Node::Const(_) | Node::Input(_)) {
                g.labels.entry(self).or_insert_with(|| name.to_string());
            }
        });
        self
    }
}

/// Operation counts of a set of nodes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct OpCounts {
    /// Additions and subtractions.
    pub adds: usize,
    /// Multiplications.
    pub muls: usize,
    /// Divisions.
    pub divs: usize,
    /// Negations.
    pub negs: usize,
    /// Sines and cosines.
    pub trig: usize,
    /// Square roots.
    pub sqrts: usize,
}

impl OpCounts {
    /// Counts the operation nodes among `nodes`.
    pub fn of(graph: &Graph, nodes: impl IntoIterator<Item = Expr>) -> OpCounts {
        let mut c = OpCounts::default();
        for e in nodes {
            match graph.node(e) {
                Node::Add(..) | Node::Sub(..) => c.adds += 1,
                Node::Mul(..) => c.muls += 1,
                Node::Div(..) => c.divs += 1,
                Node::Neg(_) => c.negs += 1,
                Node::Sin(_) | Node::Cos(_) => c.trig += 1,
                Node::Sqrt(_) => c.sqrts += 1,
                Node::Const(_) | Node::Input(_) => {}
            }
        }
        c
    }

    /// All floating-point operations.
    pub fn total(&self) -> usize {
        self.adds + self.muls + self.divs + self.negs + self.trig + self.sqrts
    }
}
