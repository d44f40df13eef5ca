//! The emitter: records every kernel in one expression graph, then prints
//! each as a straight-line Rust function (`quote` → `syn::File` →
//! `prettyplease`), under a `tera`-rendered provenance header.

mod header;
mod lane_code;
mod specs;
mod stores;

pub use header::fnv1a;

use crate::algo;
use crate::lanes::{self, Lanes, LegInputs};
use crate::linalg::Vec3;
use crate::model::{LEGS, NV};
use crate::robot::Robot;
use crate::sym::{Expr, Graph, Node, OpCounts};
use header::{constants, header};
use lane_code::LaneValue;
use proc_macro2::{Ident, Literal, Span, TokenStream};
use quote::quote;
use specs::{kernel_specs, optimal_specs, record_optimal, KernelSpec, Output};
use std::collections::{HashMap, HashSet};
use std::path::Path;
use stores::Stores;

/// Version of the generator, written into every generated file.
pub const GENERATOR_VERSION: &str = env!("CARGO_PKG_VERSION");

/// Largest number of operations folded into one expression before a `let`.
const MAX_INLINE: usize = 6;

/// The generated source and what went into it.
#[derive(Debug, Clone)]
pub struct Generated {
    /// Formatted Rust source of the kernels module.
    pub source: String,
    /// Per kernel: name, operation counts, lines of generated code.
    pub kernels: Vec<KernelReport>,
}

/// What one generated function costs.
#[derive(Debug, Clone)]
pub struct KernelReport {
    /// Function name.
    pub name: String,
    /// Operations in its body (each shared subexpression counted once).
    pub ops: OpCounts,
    /// Lines of formatted code.
    pub lines: usize,
    /// Of the operations, those computed in lanes (four or two legs at a time).
    pub in_lanes: usize,
}

/// Generates the kernels of `robot`. `toml_text` and `urdf_text` are the
/// exact sources (hashed into the header and embedded for the runtime).
pub fn generate(robot: &Robot, toml_text: &str, urdf_text: &str) -> Generated {
    Graph::begin();
    let names = robot.model.coordinate_names();
    let q: Vec<Expr> =
        (0..NV).map(|i| Graph::input(&format!("q_{}", ident_text(&names[i])), "q", &[i])).collect();
    let qd: Vec<Expr> =
        (0..NV).map(|i| Graph::input(&format!("qd_{}", ident_text(&names[i])), "qd", &[i])).collect();
    let normals = normal_inputs(robot);
    let dynamics = algo::dynamics(&robot.model, &q, &qd, &normals);
    // The kernels for optimal control come after: recording them adds nodes
    // and inputs behind those of `dynamics`, which keeps their numbers, so
    // the kernels above are emitted exactly as without them.
    let optimal = record_optimal(robot, &q, &qd, &normals);
    let graph = Graph::take();
    let mut specs = kernel_specs(&dynamics);
    specs.extend(optimal_specs(&optimal));
    let legs = leg_inputs(robot, &graph);
    let mut items = Vec::new();
    let mut kernels = Vec::new();
    for spec in &specs {
        let (tokens, ops, in_lanes) = emit_function(&graph, spec, &legs);
        let lines =
            prettyplease::unparse(&syn::parse2(tokens.clone()).expect("emitted code parses")).lines().count();
        kernels.push(KernelReport { name: spec.name.to_string(), ops, lines, in_lanes });
        items.push(tokens);
    }
    let constants = constants(robot, &kernels, toml_text, urdf_text);
    // The lane types the code uses (identifiers in the code are lower case).
    let code: String = items.iter().map(|t| t.to_string()).collect();
    let lane_types =
        ["F2", "F4"].into_iter().filter(|t| code.contains(t)).map(|t| Ident::new(t, Span::call_site()));
    let uses = quote!(use pushrec_codegen::kernels::{madd #(, #lane_types)*};);
    let file: syn::File = syn::parse2(quote!(#uses #constants #(#items)*)).expect("emitted code parses");
    let body = prettyplease::unparse(&file);
    let header = header(robot, toml_text, urdf_text, &kernels);
    Generated { source: format!("{header}\n{body}"), kernels }
}

/// The ground normals as inputs `n_<leg>_x…z` (read from `normals[leg][axis]`)
/// for the ball feet. A point foot does not use its normal, so it gets no input
/// and point-foot robots record exactly the graph they did before normals existed.
fn normal_inputs(robot: &Robot) -> [Vec3<Expr>; LEGS] {
    std::array::from_fn(|l| {
        if robot.model.feet[l].radius == 0.0 {
            return Vec3::constant([0.0, 0.0, 1.0]);
        }
        let leg = ident_text(&robot.model.legs[l].name);
        Vec3(std::array::from_fn(|a| {
            Graph::input(&format!("n_{leg}_{}", ["x", "y", "z"][a]), "normals", &[l, a])
        }))
    })
}

/// Each input's leg and place in the leg (`q`, `q̇`, the normal, `τ`, the contact force, `q̈`),
/// for the leg-parallel code.
fn leg_inputs(robot: &Robot, graph: &Graph) -> LegInputs {
    let mut coordinate = [None; NV];
    for (l, leg) in robot.model.legs.iter().enumerate() {
        for (k, joint) in leg.joints.iter().enumerate() {
            if let Some(b) = robot.model.bodies.iter().find(|b| &b.joint_name == joint) {
                coordinate[b.v_index] = Some((l, k as u32));
            }
        }
    }
    graph
        .inputs
        .iter()
        .map(|input| match (input.array.as_str(), &input.index[..]) {
            ("q", &[i]) => coordinate[i],
            ("qd", &[i]) => coordinate[i].map(|(l, k)| (l, 3 + k)),
            ("normals", &[l, a]) => Some((l, 6 + a as u32)),
            ("tau", &[i]) => coordinate[6 + i].map(|(l, k)| (l, 9 + k)),
            ("forces", &[i]) => Some((i / 3, 12 + (i % 3) as u32)),
            ("qdd", &[i]) => coordinate[i].map(|(l, k)| (l, 15 + k)),
            _ => None,
        })
        .collect()
}

/// How a node appears in the function: its tokens and their precedence.
#[derive(Clone)]
struct Rendered {
    tokens: TokenStream,
    precedence: u8,
    /// Operations folded into `tokens`.
    size: usize,
    /// The factors of a product written inline, for a fused multiply-add by its user.
    product: Option<(TokenStream, TokenStream)>,
}

const ADD: u8 = 1;
const MUL: u8 = 2;
const UNARY: u8 = 3;
const ATOM: u8 = 4;

/// One kernel's function, its operation counts and how many of them run in lanes.
fn emit_function(graph: &Graph, spec: &KernelSpec, legs: &LegInputs) -> (TokenStream, OpCounts, usize) {
    let live = reachable(graph, spec.outputs.iter().map(|o| o.expr));
    let mut uses: HashMap<Expr, usize> = HashMap::new();
    for &e in &live {
        for operand in graph.node(e).operands() {
            *uses.entry(operand).or_default() += 1;
        }
    }
    for output in &spec.outputs {
        *uses.entry(output.expr).or_default() += 2;
    }
    let mut stored_here: HashMap<Expr, Vec<&Output>> = HashMap::new();
    for o in &spec.outputs {
        stored_here.entry(o.expr).or_default().push(o);
    }
    let mut body = Body {
        graph,
        live_set: live.iter().copied().collect(),
        lanes: lanes::group(graph, &live, legs),
        uses,
        names: Names::default(),
        rendered: HashMap::new(),
        lane_values: HashMap::new(),
        inputs: Vec::new(),
        lets: Vec::new(),
        trig: Vec::new(),
        stored_here,
        stores: Stores::default(),
    };
    let order = body.order(&live);
    body.stores = Stores::plan(graph, &spec.outputs, &body.lanes);
    for item in order {
        match item {
            Item::Node(e) => body.emit_node(e),
            Item::Group(g) => body.emit_group(g),
        }
    }
    assert!(body.stores.all_written(), "every paired store written");
    let in_lanes = (0..body.lanes.groups.len())
        .filter(|&g| !body.lanes.is_leaf(graph, g))
        .flat_map(|g| body.lanes.groups[g].nodes.clone())
        .collect::<Vec<_>>();
    let in_lanes = OpCounts::of(graph, in_lanes).total();
    let Body { inputs, mut lets, trig, stored_here, rendered, .. } = body;
    if !trig.is_empty() {
        let (s, c, angles) =
            (trig.iter().map(|t| &t.0), trig.iter().map(|t| &t.1), trig.iter().map(|t| &t.2));
        lets.insert(0, quote!(let [#((#s, #c)),*] = pushrec_codegen::trig::sin_cos::<F, _>([#(#angles),*]);));
    }
    // Outputs not stored beside a `let` (constants, inputs, sines and cosines), at the end.
    let assignments = spec.outputs.iter().filter(|o| stored_here.contains_key(&o.expr)).map(|o| {
        let target = &o.target;
        let value = &rendered[&o.expr].tokens;
        quote!(#target = #value;)
    });
    let ops = OpCounts::of(graph, live.iter().copied());
    let (name, doc, params) = (Ident::new(spec.name, Span::call_site()), &spec.doc, &spec.params);
    let body = Ident::new(&format!("{}_body", spec.name), Span::call_site());
    let avx = Ident::new(&format!("{}_avx_fma", spec.name), Span::call_site());
    let portable = Ident::new(&format!("{}_portable", spec.name), Span::call_site());
    let portable_doc =
        format!("`{}` as `a * b + c`, without target features (what CPUs without FMA run).", spec.name);
    let args = &spec.args;
    let takes_normals = spec.args.to_string().contains("normals");
    let reads_normals = graph_reads(graph, &live, "normals");
    let unused = if takes_normals && !reads_normals { quote!(let _ = normals;) } else { quote!() };
    let tokens = quote! {
        #[doc = #doc]
        ///
        /// Runs the AVX + FMA build of the code (fused multiply-adds) when the
        /// CPU has both, the portable build otherwise.
        #[inline(never)]
        pub fn #name(#params) {
            #[cfg(target_arch = "x86_64")]
            if std::is_x86_feature_detected!("avx") && std::is_x86_feature_detected!("fma") {
                // SAFETY: the CPU supports AVX and FMA, checked just above.
                return unsafe { #avx(#args) };
            }
            #portable(#args)
        }

        #[doc = #portable_doc]
        #[inline(never)]
        pub fn #portable(#params) {
            // SAFETY: the portable build needs no target feature.
            unsafe { #body::<false>(#args) }
        }

        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = "avx,fma")]
        unsafe fn #avx(#params) {
            #body::<true>(#args)
        }

        /// # Safety
        /// With `F`, the CPU must have AVX and FMA.
        #[inline(always)]
        unsafe fn #body<const F: bool>(#params) {
            #unused
            #(#inputs)*
            #(#lets)*
            #(#assignments)*
        }
    };
    (tokens, ops, in_lanes)
}

/// A statement-level unit of a function: one node, or a group of four computed together.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
enum Item {
    Node(Expr),
    Group(usize),
}

/// The state of one function's emission.
struct Body<'a> {
    graph: &'a Graph,
    live_set: HashSet<Expr>,
    lanes: Lanes,
    uses: HashMap<Expr, usize>,
    names: Names,
    rendered: HashMap<Expr, Rendered>,
    lane_values: HashMap<usize, LaneValue>,
    inputs: Vec<TokenStream>,
    lets: Vec<TokenStream>,
    // (sine, cosine, angle) of every angle that is an input, computed together up front.
    trig: Vec<(Ident, Ident, TokenStream)>,
    // The outputs of each node, until they are stored.
    stored_here: HashMap<Expr, Vec<&'a Output>>,
    // The outputs stored two columns at a time.
    stores: Stores,
}

impl<'a> Body<'a> {
    fn item(&self, e: Expr) -> Item {
        match self.lanes.place.get(&e) {
            Some(&(g, _)) if !self.lanes.is_leaf(self.graph, g) => Item::Group(g),
            _ => Item::Node(e),
        }
    }

    /// What an item reads: its nodes' operands, and the leaf groups a group's slots read.
    fn dependencies(&self, item: Item) -> Vec<Item> {
        let nodes = match item {
            Item::Node(e) => vec![e],
            // A leaf group gathers its nodes' scalars.
            Item::Group(g) if self.lanes.is_leaf(self.graph, g) => {
                return self.lanes.groups[g].nodes.iter().map(|&e| Item::Node(e)).collect();
            }
            Item::Group(g) => self.lanes.groups[g].nodes.to_vec(),
        };
        let mut deps = Vec::new();
        for e in nodes {
            for o in self.graph.node(e).operands() {
                deps.push(self.item(o));
                let (x, _) = lanes::strip(self.graph, o);
                if let (Item::Group(_), Some(&(h, _))) = (item, self.lanes.place.get(&x)) {
                    if self.lanes.is_leaf(self.graph, h) {
                        deps.push(Item::Group(h));
                    }
                }
            }
        }
        deps
    }

    /// The items in an order that computes each before its users (depth first
    /// from the nodes in creation order). A group whose lanes would wait on
    /// each other is split back into its nodes.
    fn order(&mut self, live: &[Expr]) -> Vec<Item> {
        loop {
            match self.try_order(live) {
                Ok(order) => return order,
                Err(g) => {
                    let mut groups = std::mem::take(&mut self.lanes.groups);
                    groups.remove(g);
                    self.lanes = Lanes::of(groups);
                }
            }
        }
    }

    fn try_order(&self, live: &[Expr]) -> Result<Vec<Item>, usize> {
        // 1: on the stack, 2: done.
        let mut state: HashMap<Item, u8> = HashMap::new();
        let mut order = Vec::new();
        for &root in live {
            let root = self.item(root);
            if state.contains_key(&root) {
                continue;
            }
            let mut stack = vec![(root, self.dependencies(root), 0usize)];
            state.insert(root, 1);
            while let Some((item, deps, next)) = stack.last_mut() {
                if *next == deps.len() {
                    state.insert(*item, 2);
                    order.push(*item);
                    stack.pop();
                    continue;
                }
                let dep = deps[*next];
                *next += 1;
                match state.get(&dep) {
                    Some(2) => {}
                    Some(_) => {
                        let on_stack = stack.iter().rev().map(|s| s.0).chain([dep]);
                        let group =
                            on_stack.filter_map(|i| if let Item::Group(g) = i { Some(g) } else { None });
                        return Err(group.max().expect("a cycle goes through a group"));
                    }
                    None => {
                        state.insert(dep, 1);
                        let d = self.dependencies(dep);
                        stack.push((dep, d, 0));
                    }
                }
            }
        }
        Ok(order)
    }

    fn emit_node(&mut self, e: Expr) {
        let graph = self.graph;
        if self.rendered.contains_key(&e) {
            return;
        }
        if let Some((sin, cos)) = trig_pair(graph, e, &self.live_set) {
            let (s, c, angle) = sin_cos(graph, sin, cos, &mut self.names, &mut self.rendered);
            match graph.node(angle) {
                Node::Input(_) => self.trig.push((s, c, self.rendered[&angle].tokens.clone())),
                _ => {
                    let a = &self.rendered[&angle].tokens;
                    self.lets.push(quote!(let (#s, #c) = (#a).sin_cos();));
                }
            }
            return;
        }
        let r = render(graph, e, &self.rendered);
        let keep_inline = matches!(graph.node(e), Node::Const(_))
            || (!matches!(graph.node(e), Node::Input(_))
                && self.uses.get(&e) == Some(&1)
                && !graph.labels.contains_key(&e)
                && r.size <= MAX_INLINE);
        if keep_inline {
            self.rendered.insert(e, r);
            return;
        }
        let name = match graph.node(e) {
            Node::Input(n) => graph.inputs[n as usize].name.clone(),
            _ => graph.labels.get(&e).map(|l| ident_text(l)).unwrap_or_else(|| format!("t{}", e.0)),
        };
        let ident = self.names.unique(&name);
        match graph.node(e) {
            Node::Input(n) => {
                let input = &graph.inputs[n as usize];
                let array = Ident::new(&input.array, Span::call_site());
                let index = input.index.iter().map(|&i| Literal::usize_unsuffixed(i));
                self.inputs.push(quote!(let #ident = #array #([#index])*;));
            }
            _ => {
                let value = r.tokens;
                self.lets.push(quote!(let #ident = #value;));
                self.store(e, &quote!(#ident));
            }
        }
        self.rendered
            .insert(e, Rendered { tokens: quote!(#ident), precedence: ATOM, size: 0, product: None });
    }

    /// Stores `value` into the outputs of `e`, as soon as it is computed:
    /// shorter live ranges, less spill code.
    /// Outputs of lane values in adjacent columns wait for their pair ([`Stores`]).
    fn store(&mut self, e: Expr, value: &TokenStream) {
        for o in self.stored_here.remove(&e).unwrap_or_default() {
            match &o.cell {
                Some(cell) if self.stores.is_paired(cell) => {
                    let (lane_values, groups) = (&self.lane_values, &self.lanes.groups);
                    let vector = |g: usize| lane_values[&g].tokens();
                    if let Some(code) = self.stores.ready(cell, vector, |g, l| groups[g].negated[l]) {
                        self.lets.push(code);
                    }
                }
                _ => {
                    let target = &o.target;
                    self.lets.push(quote!(#target = #value;));
                }
            }
        }
    }
}

/// Whether any of the nodes `live` is an input read from `array`.
fn graph_reads(graph: &Graph, live: &[Expr], array: &str) -> bool {
    live.iter().any(|&e| matches!(graph.node(e), Node::Input(n) if graph.inputs[n as usize].array == array))
}

/// For a live `sin a` or `cos a` whose partner is live too: `(sin a, cos a)`.
fn trig_pair(graph: &Graph, e: Expr, live: &HashSet<Expr>) -> Option<(Expr, Expr)> {
    let (sin, cos) = match graph.node(e) {
        Node::Sin(a) => (e, graph.existing(Node::Cos(a))?),
        Node::Cos(a) => (graph.existing(Node::Sin(a))?, e),
        _ => return None,
    };
    (live.contains(&sin) && live.contains(&cos)).then_some((sin, cos))
}

/// Names the nodes `sin a` and `cos a`: `(sine, cosine, a)`.
fn sin_cos(
    graph: &Graph,
    sin: Expr,
    cos: Expr,
    names: &mut Names,
    rendered: &mut HashMap<Expr, Rendered>,
) -> (Ident, Ident, Expr) {
    let Node::Sin(angle) = graph.node(sin) else { unreachable!("sin_cos of a sine node") };
    let mut ident = |e: Expr| {
        let name = graph.labels.get(&e).map(|l| ident_text(l)).unwrap_or_else(|| format!("t{}", e.0));
        let ident = names.unique(&name);
        rendered.insert(e, Rendered { tokens: quote!(#ident), precedence: ATOM, size: 0, product: None });
        ident
    };
    (ident(sin), ident(cos), angle)
}

/// Nodes reachable from `roots`, in topological (index) order.
fn reachable(graph: &Graph, roots: impl Iterator<Item = Expr>) -> Vec<Expr> {
    let mut seen = vec![false; graph.nodes.len()];
    let mut stack: Vec<Expr> = roots.collect();
    while let Some(e) = stack.pop() {
        if !std::mem::replace(&mut seen[e.0 as usize], true) {
            stack.extend(graph.node(e).operands());
        }
    }
    (0..graph.nodes.len()).filter(|&i| seen[i]).map(|i| Expr(i as u32)).collect()
}

fn render(graph: &Graph, e: Expr, done: &HashMap<Expr, Rendered>) -> Rendered {
    let wrap = |operand: Expr, min: u8| -> (TokenStream, usize) {
        let r = &done[&operand];
        let t = &r.tokens;
        if r.precedence < min {
            (quote!((#t)), r.size)
        } else {
            (t.clone(), r.size)
        }
    };
    let binary = |a: Expr, b: Expr, op: TokenStream, prec: u8| {
        let ((ta, sa), (tb, sb)) = (wrap(a, prec), wrap(b, prec + 1));
        Rendered { tokens: quote!(#ta #op #tb), precedence: prec, size: sa + sb + 1, product: None }
    };
    let method = |a: Expr, name: &str| {
        let (ta, sa) = wrap(a, ATOM);
        let m = Ident::new(name, Span::call_site());
        Rendered { tokens: quote!(#ta.#m()), precedence: ATOM, size: sa + 1, product: None }
    };
    match graph.node(e) {
        Node::Const(bits) => literal(f64::from_bits(bits)),
        Node::Input(n) => {
            let ident = Ident::new(&graph.inputs[n as usize].name, Span::call_site());
            Rendered { tokens: quote!(#ident), precedence: ATOM, size: 0, product: None }
        }
        Node::Add(a, b) => fused(a, b, false, done).unwrap_or_else(|| binary(a, b, quote!(+), ADD)),
        Node::Sub(a, b) => fused(a, b, true, done).unwrap_or_else(|| binary(a, b, quote!(-), ADD)),
        Node::Mul(a, b) => Rendered {
            product: Some((done[&a].tokens.clone(), done[&b].tokens.clone())),
            ..binary(a, b, quote!(*), MUL)
        },
        Node::Div(a, b) => binary(a, b, quote!(/), MUL),
        Node::Neg(a) => {
            let (ta, sa) = wrap(a, ATOM);
            Rendered { tokens: quote!(-#ta), precedence: UNARY, size: sa + 1, product: None }
        }
        Node::Sin(a) => method(a, "sin"),
        Node::Cos(a) => method(a, "cos"),
        Node::Sqrt(a) => method(a, "sqrt"),
    }
}

/// `a ± b` as `madd::<F>(x, y, ±b)` (or `madd::<F>(±x, y, a)`) when `a` (or `b`)
/// is a product `x·y` written inline.
fn fused(a: Expr, b: Expr, minus: bool, done: &HashMap<Expr, Rendered>) -> Option<Rendered> {
    let (ra, rb) = (&done[&a], &done[&b]);
    let size = ra.size + rb.size + 1;
    let tokens = if let Some((x, y)) = &ra.product {
        let c = if minus { negated(rb) } else { rb.tokens.clone() };
        quote!(madd::<F>(#x, #y, #c))
    } else if let Some((x, y)) = &rb.product {
        let c = &ra.tokens;
        let x = if minus { negated_tokens(x) } else { x.clone() };
        quote!(madd::<F>(#x, #y, #c))
    } else {
        return None;
    };
    Some(Rendered { tokens, precedence: ATOM, size, product: None })
}

/// `−r`, in brackets where `r` binds less tightly than a negation.
fn negated(r: &Rendered) -> TokenStream {
    let t = &r.tokens;
    if r.precedence < ATOM {
        quote!(-(#t))
    } else {
        quote!(-#t)
    }
}

fn negated_tokens(t: &TokenStream) -> TokenStream {
    quote!(-(#t))
}

fn literal(v: f64) -> Rendered {
    let text = format!("{:?}", v.abs());
    let lit = syn::LitFloat::new(&text, Span::call_site());
    if v.is_sign_negative() {
        Rendered { tokens: quote!(-#lit), precedence: UNARY, size: 0, product: None }
    } else {
        Rendered { tokens: quote!(#lit), precedence: ATOM, size: 0, product: None }
    }
}

/// Unique local names.
#[derive(Default)]
struct Names {
    taken: HashSet<String>,
}

impl Names {
    fn unique(&mut self, base: &str) -> Ident {
        let mut name = base.to_string();
        let mut n = 2;
        while !self.taken.insert(name.clone()) {
            name = format!("{base}_{n}");
            n += 1;
        }
        Ident::new(&name, Span::call_site())
    }
}

/// A Rust identifier made from a URDF name: lower case, `_` for anything else.
pub fn ident_text(name: &str) -> String {
    let mut s: String =
        name.chars().map(|c| if c.is_ascii_alphanumeric() { c.to_ascii_lowercase() } else { '_' }).collect();
    if s.is_empty() || s.starts_with(|c: char| c.is_ascii_digit()) {
        s.insert(0, '_');
    }
    s
}

/// Loads `robot.toml` and generates its kernels; the error names the file at fault.
pub fn generate_from_file(toml_path: &Path) -> Result<Generated, crate::RobotError> {
    let sources = crate::load::Sources::read(toml_path)?;
    let robot = sources.robot()?;
    Ok(generate(&robot, &sources.toml_text, &sources.urdf_text))
}
