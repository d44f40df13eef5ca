//! A hash-consed symbolic expression graph: the [`Scalar`] that records what
//! the algorithms compute. Identical subexpressions are one node; constants
//! fold, and `x·0`, `x·1`, `x+0`, `x−x`, `−(−x)` simplify as nodes are made.
//! Constants collect through sums (`k + (c − x) = (k + c) − x`) and products
//! (`k·(c·x) = (kc)·x`), like terms merge (`a·x + b·x = (a+b)·x`), a cancelling
//! term drops (`(x + y) − x = y`), and `y − x` is the negation of an existing
//! `x − y`, whose sign its users absorb (`z + −w = z − w`, `(−u)·v = −(u·v)`).
//! These rewrites reassociate, so results differ from the f64 algorithms by rounding.
//!
//! The graph lives in a thread-local arena: [`Graph::begin`] starts a fresh
//! one, and [`Graph::take`] hands it to the emitter. Node indices are a
//! topological order (operands are always created before their users).

use crate::scalar::Scalar;
use std::cell::RefCell;
use std::collections::{HashMap, HashSet};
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
    /// Indices into that array, one per dimension (`[i]` or `[leg, axis]`).
    pub index: Vec<usize>,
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

    /// A new input read from `array[index[0]][index[1]]…`, named `name` in generated code.
    pub fn input(name: &str, array: &str, index: &[usize]) -> Expr {
        GRAPH.with(|g| {
            let mut g = g.borrow_mut();
            let n = g.inputs.len() as u32;
            g.inputs.push(Input { name: name.to_string(), array: array.to_string(), index: index.to_vec() });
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

    /// The handle of `node` if the graph has it.
    pub fn existing(&self, node: Node) -> Option<Expr> {
        self.interned.get(&node).copied()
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

/// The node `n` if it already exists.
fn existing(n: Node) -> Option<Expr> {
    with(|g| g.existing(n))
}

/// `e` as `c · x` with `c` a constant: `(c, x)` for `Mul(c, x)` and `−(c·x)`,
/// `(1, e)` otherwise. Like terms `a·x + b·x` merge through it.
fn scaled(e: Expr) -> (f64, Expr) {
    let split = |e: Expr| match node(e) {
        Node::Mul(a, b) => match (value(a), value(b)) {
            (Some(c), _) => (c, b),
            (_, Some(c)) => (c, a),
            _ => (1.0, e),
        },
        _ => (1.0, e),
    };
    match node(e) {
        Node::Neg(x) => {
            let (c, y) = split(x);
            (-c, y)
        }
        _ => split(e),
    }
}

/// `k + e` with the constant `k` collected into a constant term of `e`
/// (`k + (c + x) = (k + c) + x`, `k + (c − x) = (k + c) − x`), if `e` has one.
fn shift(k: f64, e: Expr) -> Option<Expr> {
    match node(e) {
        Node::Add(a, b) => match (value(a), value(b)) {
            (Some(c), _) => Some(add(constant(k + c), b)),
            (_, Some(c)) => Some(add(constant(k + c), a)),
            _ => None,
        },
        Node::Sub(a, b) => value(a).map(|c| sub(constant(k + c), b)),
        _ => None,
    }
}

// Float comparisons read clearer as guards than as literal patterns.
#[allow(clippy::redundant_guards)]
fn add(a: Expr, b: Expr) -> Expr {
    match (value(a), value(b), node(a), node(b)) {
        (Some(x), Some(y), ..) => return constant(x + y),
        (Some(x), ..) if x == 0.0 => return b,
        (_, Some(y), ..) if y == 0.0 => return a,
        (.., Node::Neg(y)) => return sub(a, y),
        (_, _, Node::Neg(x), _) => return sub(b, x),
        _ => {}
    }
    let collected = match (value(a), value(b)) {
        (Some(k), _) => shift(k, b),
        (_, Some(k)) => shift(k, a),
        _ => None,
    };
    if let Some(e) = collected {
        return e;
    }
    match (node(a), node(b)) {
        (Node::Sub(x, y), _) if y == b => return x,
        (_, Node::Sub(x, y)) if y == a => return x,
        _ => {}
    }
    let ((ca, x), (cb, y)) = (scaled(a), scaled(b));
    if x == y {
        return mul(constant(ca + cb), x);
    }
    let (a, b) = ordered(a, b);
    make(Node::Add(a, b))
}

/// `a − b` when a term cancels: `(x + y) − x = y`, `(x − y) − x = −y`,
/// `x − (x + y) = −y`, `x − (x − y) = y`.
fn cancelled(a: Expr, b: Expr) -> Option<Expr> {
    match (node(a), node(b)) {
        (Node::Add(x, y), _) if x == b => Some(y),
        (Node::Add(x, y), _) if y == b => Some(x),
        (Node::Sub(x, y), _) if x == b => Some(neg(y)),
        (_, Node::Add(x, y)) if x == a => Some(neg(y)),
        (_, Node::Add(x, y)) if y == a => Some(neg(x)),
        (_, Node::Sub(x, y)) if x == a => Some(y),
        _ => None,
    }
}

// Float comparisons read clearer as guards than as literal patterns.
#[allow(clippy::redundant_guards)]
fn sub(a: Expr, b: Expr) -> Expr {
    match (value(a), value(b), node(a), node(b)) {
        (Some(x), Some(y), ..) => return constant(x - y),
        (_, Some(y), ..) => return add(a, constant(-y)),
        (Some(x), ..) if x == 0.0 => return neg(b),
        _ if a == b => return constant(0.0),
        (.., Node::Neg(y)) => return add(a, y),
        (_, _, Node::Neg(x), _) => return neg(add(x, b)),
        (Some(k), _, _, Node::Add(p, q)) => match (value(p), value(q)) {
            (Some(c), _) => return sub(constant(k - c), q),
            (_, Some(c)) => return sub(constant(k - c), p),
            _ => {}
        },
        (Some(k), _, _, Node::Sub(p, q)) => {
            if let Some(c) = value(p) {
                return add(constant(k - c), q);
            }
        }
        _ => {}
    }
    if let Some(e) = cancelled(a, b) {
        return e;
    }
    let ((ca, x), (cb, y)) = (scaled(a), scaled(b));
    if x == y {
        return mul(constant(ca - cb), x);
    }
    if value(a).is_none() {
        if let Some(e) = existing(Node::Sub(b, a)) {
            return make(Node::Neg(e));
        }
    }
    make(Node::Sub(a, b))
}

// Float comparisons read clearer as guards than as literal patterns.
#[allow(clippy::redundant_guards)]
fn mul(a: Expr, b: Expr) -> Expr {
    match (value(a), value(b), node(a), node(b)) {
        (Some(x), Some(y), ..) => constant(x * y),
        (Some(x), ..) | (_, Some(x), ..) if x == 0.0 => constant(0.0),
        (Some(x), ..) if x == 1.0 => b,
        (_, Some(y), ..) if y == 1.0 => a,
        (_, Some(_), ..) => mul(b, a),
        (Some(x), ..) if x < 0.0 => neg(mul(constant(-x), b)),
        (_, _, Node::Neg(x), _) => neg(mul(x, b)),
        (.., Node::Neg(y)) => neg(mul(a, y)),
        (Some(k), ..) if scaled(b).0 != 1.0 => {
            let (c, x) = scaled(b);
            mul(constant(k * c), x)
        }
        _ => {
            let (a, b) = ordered(a, b);
            make(Node::Mul(a, b))
        }
    }
}

// Float comparisons read clearer as guards than as literal patterns.
#[allow(clippy::redundant_guards)]
fn div(a: Expr, b: Expr) -> Expr {
    match (value(a), value(b), node(a), node(b)) {
        (Some(x), Some(y), ..) => constant(x / y),
        (Some(x), ..) if x == 0.0 => constant(0.0),
        (_, Some(y), ..) if y == 1.0 => a,
        (_, _, Node::Neg(x), _) => neg(div(x, b)),
        (.., Node::Neg(y)) => neg(div(a, y)),
        _ => make(Node::Div(a, b)),
    }
}

fn neg(a: Expr) -> Expr {
    match (value(a), node(a)) {
        (Some(x), _) => constant(-x),
        (_, Node::Neg(x)) => x,
        (_, Node::Sub(x, y)) => existing(Node::Sub(y, x)).unwrap_or_else(|| make(Node::Neg(a))),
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
    /// Sine and cosine evaluations (a `sin_cos` pair counts once).
    pub trig: usize,
    /// Square roots.
    pub sqrts: usize,
}

impl OpCounts {
    /// Counts the operation nodes among `nodes`; `sin a` and `cos a` together
    /// are one `sin_cos` call, counted once.
    pub fn of(graph: &Graph, nodes: impl IntoIterator<Item = Expr>) -> OpCounts {
        let nodes: HashSet<Expr> = nodes.into_iter().collect();
        let mut c = OpCounts::default();
        for &e in &nodes {
            match graph.node(e) {
                Node::Cos(a) if graph.existing(Node::Sin(a)).is_some_and(|s| nodes.contains(&s)) => {}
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
