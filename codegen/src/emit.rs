//! The emitter: records every kernel in one expression graph, then prints
//! each as a straight-line Rust function (`quote` → `syn::File` →
//! `prettyplease`), under a `tera`-rendered provenance header.

use crate::algo;
use crate::lanes::{self, Lanes, LegInputs, LANES};
use crate::linalg::Vec3;
use crate::model::{EDGE_NAMES, GRAVITY, LEGS, NV};
use crate::robot::Robot;
use crate::sym::{Expr, Graph, Node, OpCounts};
use proc_macro2::{Ident, Literal, Span, TokenStream};
use quote::quote;
use std::collections::{HashMap, HashSet};
use std::path::Path;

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

/// An output slot of a kernel, assigned an expression.
#[derive(Clone)]
struct Output {
    target: TokenStream,
    expr: Expr,
}

/// One function to emit.
struct KernelSpec {
    name: &'static str,
    doc: String,
    params: TokenStream,
    /// The parameter names, to pass them on.
    args: TokenStream,
    outputs: Vec<Output>,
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

/// The recorded outputs of the kernels for optimal control.
struct Optimal {
    mass_matrix_inverse: Vec<Vec<Expr>>,
    forward_dynamics: Vec<Expr>,
    rnea: algo::RneaDerivatives<Expr>,
    contact_force: Vec<Vec<Expr>>,
}

/// Records `M⁻¹`, the forward dynamics and the derivatives, with the new
/// inputs `tau` and `forces` (12 each, leg order) and `qdd` (18).
fn record_optimal(robot: &Robot, q: &[Expr], qd: &[Expr], normals: &[Vec3<Expr>; LEGS]) -> Optimal {
    let model = &robot.model;
    let names = model.coordinate_names();
    let tau: Vec<Expr> =
        (0..12).map(|i| Graph::input(&format!("tau_{}", ident_text(&names[6 + i])), "tau", &[i])).collect();
    let forces: Vec<Expr> = (0..12)
        .map(|i| {
            let leg = ident_text(&model.legs[i / 3].name);
            Graph::input(&format!("f_{leg}_{}", ["x", "y", "z"][i % 3]), "forces", &[i])
        })
        .collect();
    let qdd: Vec<Expr> =
        (0..NV).map(|i| Graph::input(&format!("qdd_{}", ident_text(&names[i])), "qdd", &[i])).collect();
    Optimal {
        mass_matrix_inverse: algo::mass_matrix_inverse(model, q),
        forward_dynamics: algo::forward_dynamics(model, q, qd, &tau, &forces, normals).qdd,
        rnea: algo::rnea_derivatives(model, q, qd, &qdd, GRAVITY),
        contact_force: algo::contact_force_derivatives(model, q, &forces, normals),
    }
}

/// `out[i][j] = rows[i][j]` for every entry.
fn matrix_outputs(prefix: TokenStream, rows: &[Vec<Expr>]) -> Vec<Output> {
    rows.iter()
        .enumerate()
        .flat_map(|(i, row)| {
            let prefix = prefix.clone();
            row.iter().enumerate().map(move |(j, &e)| {
                let (i, j) = (Literal::usize_unsuffixed(i), Literal::usize_unsuffixed(j));
                Output { target: quote!(#prefix[#i][#j]), expr: e }
            })
        })
        .collect()
}

/// `out[i] = v[i]` for every entry.
fn vector_outputs(prefix: TokenStream, v: &[Expr]) -> Vec<Output> {
    v.iter()
        .enumerate()
        .map(|(i, &e)| {
            let i = Literal::usize_unsuffixed(i);
            Output { target: quote!(#prefix[#i]), expr: e }
        })
        .collect()
}

fn optimal_specs(o: &Optimal) -> Vec<KernelSpec> {
    let q_param = quote!(q: &[f64; 18]);
    let qd_param = quote!(qd: &[f64; 18]);
    let n_param = quote!(normals: &[[f64; 3]; 4]);
    let load = quote!(tau: &[f64; 12], forces: &[f64; 12]);
    let r = &o.rnea;
    vec![
        KernelSpec {
            name: "mass_matrix_inverse",
            doc: "`M(q)⁻¹` (18×18), from the sparse `LᵀDL` factors of `M`.".into(),
            params: quote!(#q_param, out: &mut [[f64; 18]; 18]),
            args: quote!(q, out),
            outputs: matrix_outputs(quote!(out), &o.mass_matrix_inverse),
        },
        KernelSpec {
            name: "forward_dynamics",
            doc: "Forward dynamics `q̈` (18) from `M q̈ + V + G = [0₆; τ] + Jᵀ F`: joint torques `tau` (12, N·m), contact forces `forces` (12, N, world, leg order).".into(),
            params: quote!(#q_param, #qd_param, #load, #n_param, out: &mut [f64; 18]),
            args: quote!(q, qd, tau, forces, normals, out),
            outputs: vector_outputs(quote!(out), &o.forward_dynamics),
        },
        KernelSpec {
            name: "rnea_derivatives",
            doc: "Inverse dynamics `τ(q, q̇, q̈)` (18) with `∂τ/∂q` and `∂τ/∂q̇` (18×18), by dual numbers.".into(),
            params: quote!(#q_param, #qd_param, qdd: &[f64; 18], out: &mut pushrec_codegen::RneaDerivativeOutputs),
            args: quote!(q, qd, qdd, out),
            outputs: [
                vector_outputs(quote!(out.tau), &r.tau),
                matrix_outputs(quote!(out.dtau_dq), &r.dtau_dq),
                matrix_outputs(quote!(out.dtau_dqd), &r.dtau_dqd),
            ]
            .concat(),
        },
        KernelSpec {
            name: "contact_force_derivatives",
            doc: "`∂(Jᵀ F)/∂q` (18×18) for contact forces `forces` (12, N, world, leg order) held fixed in the world.".into(),
            params: quote!(#q_param, forces: &[f64; 12], #n_param, out: &mut [[f64; 18]; 18]),
            args: quote!(q, forces, normals, out),
            outputs: matrix_outputs(quote!(out), &o.contact_force),
        },
    ]
}

fn kernel_specs(d: &algo::Dynamics<Expr>) -> Vec<KernelSpec> {
    let q_param = quote!(q: &[f64; 18]);
    let qd_param = quote!(qd: &[f64; 18]);
    let n_param = quote!(normals: &[[f64; 3]; 4]);
    let matrix = |prefix: TokenStream, rows: &[Vec<Expr>]| -> Vec<Output> {
        rows.iter()
            .enumerate()
            .flat_map(|(i, row)| {
                let prefix = prefix.clone();
                row.iter().enumerate().map(move |(j, &e)| {
                    let (i, j) = (Literal::usize_unsuffixed(i), Literal::usize_unsuffixed(j));
                    Output { target: quote!(#prefix[#i][#j]), expr: e }
                })
            })
            .collect()
    };
    let vector = |prefix: TokenStream, v: &[Expr]| -> Vec<Output> {
        v.iter()
            .enumerate()
            .map(|(i, &e)| {
                let i = Literal::usize_unsuffixed(i);
                Output { target: quote!(#prefix[#i]), expr: e }
            })
            .collect()
    };
    let feet: Vec<Vec<Expr>> = d.feet.iter().map(|f| f.0.to_vec()).collect();
    let s_rows: Vec<Vec<Expr>> = d.stance_map.iter().map(|r| r.to_vec()).collect();
    let gain_rows: Vec<Vec<Expr>> = d.edge_gain.iter().map(|r| r.to_vec()).collect();
    let all_outputs = [
        matrix(quote!(out.mass_matrix), &d.mass_matrix),
        vector(quote!(out.coriolis), &d.coriolis),
        vector(quote!(out.gravity), &d.gravity),
        matrix(quote!(out.feet), &feet),
        matrix(quote!(out.foot_jacobian), &d.foot_jacobian),
        vector(quote!(out.foot_bias), &d.foot_bias),
        matrix(quote!(out.stance_map), &s_rows),
        vector(quote!(out.stance_offset), &d.stance_offset),
        matrix(quote!(out.edge_gain), &gain_rows),
        vector(quote!(out.edge_offset), &d.edge_offset),
    ]
    .concat();
    let edges = EDGE_NAMES.join(", ");
    vec![
        KernelSpec {
            name: "mass_matrix",
            doc: "Mass matrix `M(q)` (18×18) in the conventions' coordinates.".into(),
            params: quote!(#q_param, out: &mut [[f64; 18]; 18]),
            args: quote!(q, out),
            outputs: matrix(quote!(out), &d.mass_matrix),
        },
        KernelSpec {
            name: "coriolis",
            doc: "Coriolis and centrifugal terms `V(q, q̇) = C q̇` (18), gravity excluded.".into(),
            params: quote!(#q_param, #qd_param, out: &mut [f64; 18]),
            args: quote!(q, qd, out),
            outputs: vector(quote!(out), &d.coriolis),
        },
        KernelSpec {
            name: "gravity",
            doc: "Gravity terms `G(q)` (18) for g = (0, 0, −9.81) m/s².".into(),
            params: quote!(#q_param, out: &mut [f64; 18]),
            args: quote!(q, out),
            outputs: vector(quote!(out), &d.gravity),
        },
        KernelSpec {
            name: "feet",
            doc: "Foot contact points in the world frame (m), leg order, for the ground normals `normals` (unit, world).".into(),
            params: quote!(#q_param, #n_param, out: &mut [[f64; 3]; 4]),
            args: quote!(q, normals, out),
            outputs: matrix(quote!(out), &feet),
        },
        KernelSpec {
            name: "foot_jacobian",
            doc: "Contact Jacobians `J` (12×18): world velocity of each foot's material contact point (`J_v + r [n]× J_ω`).".into(),
            params: quote!(#q_param, #n_param, out: &mut [[f64; 18]; 12]),
            args: quote!(q, normals, out),
            outputs: matrix(quote!(out), &d.foot_jacobian),
        },
        KernelSpec {
            name: "foot_bias",
            doc: "`J̇ q̇` (12, m/s², world) of the contact Jacobians, the ground normals held fixed.".into(),
            params: quote!(#q_param, #qd_param, #n_param, out: &mut [f64; 12]),
            args: quote!(q, qd, normals, out),
            outputs: vector(quote!(out), &d.foot_bias),
        },
        KernelSpec {
            name: "stance_map",
            doc: "Stance map `S` (18×6) and offset `c` (18): `q̈ = S β̈ + c` with all feet held.".into(),
            params: quote!(#q_param, #qd_param, #n_param, s: &mut [[f64; 6]; 18], c: &mut [f64; 18]),
            args: quote!(q, qd, normals, s, c),
            outputs: [matrix(quote!(s), &s_rows), vector(quote!(c), &d.stance_offset)].concat(),
        },
        KernelSpec {
            name: "edge_rows",
            doc: format!(
                "Edge-moment rows `L¹` (4×6) and `L²` (4, N·m), edges {edges}: `M_e = L¹_e β̈ + L²_e`."
            ),
            params: quote!(#q_param, #qd_param, #n_param, gain: &mut [[f64; 6]; 4], offset: &mut [f64; 4]),
            args: quote!(q, qd, normals, gain, offset),
            outputs: [matrix(quote!(gain), &gain_rows), vector(quote!(offset), &d.edge_offset)].concat(),
        },
        KernelSpec {
            name: "all",
            doc: "Every kernel at once, sharing the kinematics between them.".into(),
            params: quote!(#q_param, #qd_param, #n_param, out: &mut pushrec_codegen::KernelOutputs),
            args: quote!(q, qd, normals, out),
            outputs: all_outputs,
        },
    ]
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
    };
    for item in body.order(&live) {
        match item {
            Item::Node(e) => body.emit_node(e),
            Item::Group(g) => body.emit_group(g),
        }
    }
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

/// A lane group's value: its variable, or a product written inline at its one user.
#[derive(Clone)]
struct LaneValue {
    tokens: TokenStream,
    product: Option<(TokenStream, TokenStream)>,
}

/// An operand slot of a lane group: the four lanes' operands as one vector.
enum Slot {
    /// Another group's vector; per lane whether it holds the operand negated.
    Group(usize, Vec<bool>),
    /// The left (`false`) or right (`true`) half of a 4-lane group, for a 2-lane one.
    Half(usize, bool, Vec<bool>),
    /// A node outside the legs, the same in every lane; per lane its sign.
    Shared(Expr, Vec<bool>),
    /// A constant per lane (signs applied).
    Constant(Vec<f64>),
    /// Anything else: the four operands' values gathered into a vector.
    Gather(Vec<TokenStream>),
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
    fn store(&mut self, e: Expr, value: &TokenStream) {
        for o in self.stored_here.remove(&e).unwrap_or_default() {
            let target = &o.target;
            self.lets.push(quote!(#target = #value;));
        }
    }

    fn emit_group(&mut self, g: usize) {
        let nodes = self.lanes.groups[g].nodes.clone();
        let ident = self.names.unique(&lane_name(self.graph, &nodes));
        if self.lanes.is_leaf(self.graph, g) {
            let values = nodes.iter().map(|e| self.rendered[e].tokens.clone());
            let ty = lane_type(nodes.len());
            self.lets.push(quote!(let #ident = #ty::new([#(#values),*]);));
            self.lane_values.insert(g, LaneValue { tokens: quote!(#ident), product: None });
            return;
        }
        let (value, negated) = self.lane_expression(g);
        self.lanes.groups[g].negated = negated.clone();
        let inline = value.product.is_some()
            && nodes.iter().all(|e| self.uses.get(e) == Some(&1) && !self.stored_here.contains_key(e));
        let value = if inline {
            let tokens = value.tokens;
            LaneValue { tokens: quote!((#tokens)), product: value.product }
        } else {
            let tokens = value.tokens;
            self.lets.push(quote!(let #ident = #tokens;));
            LaneValue { tokens: quote!(#ident), product: None }
        };
        for (l, &e) in nodes.iter().enumerate() {
            let lane = Literal::usize_unsuffixed(l);
            let v = &value.tokens;
            let tokens = if negated[l] { quote!(-#v.lanes()[#lane]) } else { quote!(#v.lanes()[#lane]) };
            let precedence = if negated[l] { UNARY } else { ATOM };
            self.store(e, &tokens);
            self.rendered.insert(e, Rendered { tokens, precedence, size: 0, product: None });
        }
        self.lane_values.insert(g, value);
    }

    /// Each lane's operands of the group's nodes as `(operand, negated)`, negations stripped.
    fn lane_operands(&self, e: Expr) -> Vec<(Expr, bool)> {
        let graph = self.graph;
        let strip = |o: Expr, minus: bool| {
            let (x, n) = lanes::strip(graph, o);
            (x, n != minus)
        };
        match graph.node(e) {
            Node::Sub(a, b) => vec![strip(a, false), strip(b, true)],
            node => node.operands().into_iter().map(|o| strip(o, false)).collect(),
        }
    }

    /// The operand slots of group `g`, commutative operands ordered alike in every lane.
    fn slots(&self, g: usize) -> Vec<Slot> {
        let graph = self.graph;
        let nodes = &self.lanes.groups[g].nodes;
        let key = |x: Expr| -> (u8, u64) {
            match (self.lanes.place.get(&x), graph.constant(x)) {
                (Some(&(h, _)), _) => (0, h as u64),
                (None, Some(_)) => (2, 0),
                (None, None) => (1, x.0 as u64),
            }
        };
        let commutative = matches!(graph.node(nodes[0]), Node::Add(..) | Node::Sub(..) | Node::Mul(..));
        let per_lane: Vec<Vec<(Expr, bool)>> = nodes
            .iter()
            .map(|&e| {
                let mut ops = self.lane_operands(e);
                if commutative {
                    ops.sort_by_key(|&(x, _)| key(x));
                }
                ops
            })
            .collect();
        (0..per_lane[0].len()).map(|i| self.slot(per_lane.iter().map(|ops| ops[i]).collect(), &key)).collect()
    }

    /// One operand slot from each lane's `(operand, negated)`.
    fn slot(&self, lane: Vec<(Expr, bool)>, key: &dyn Fn(Expr) -> (u8, u64)) -> Slot {
        let graph = self.graph;
        let keys: Vec<(u8, u64)> = lane.iter().map(|&(x, _)| key(x)).collect();
        let same = keys.iter().all(|k| *k == keys[0]);
        let signs: Vec<bool> = lane.iter().map(|&(_, s)| s).collect();
        // An operand group lines up when each lane's operand is its own lane
        // of it (shifted by `offset`: the right half of a 4-lane group).
        let n = lane.len();
        let aligned = |h: usize, offset: usize| {
            lane.iter().enumerate().all(|(l, (x, _))| self.lanes.place[x] == (h, l + offset))
        };
        let held = |h: usize, offset: usize| -> Vec<bool> {
            let held = &self.lanes.groups[h].negated[offset..];
            signs.iter().zip(held).map(|(s, h)| s != h).collect()
        };
        let width = |h: usize| self.lanes.groups[h].nodes.len();
        match (same, keys[0].0) {
            (true, 0) if width(keys[0].1 as usize) == n && aligned(keys[0].1 as usize, 0) => {
                let h = keys[0].1 as usize;
                Slot::Group(h, held(h, 0))
            }
            (true, 0) if width(keys[0].1 as usize) == LANES && n == 2 => {
                let h = keys[0].1 as usize;
                match (aligned(h, 0), aligned(h, 2)) {
                    (true, _) => Slot::Half(h, false, held(h, 0)),
                    (_, true) => Slot::Half(h, true, held(h, 2)),
                    _ => self.gather(&lane),
                }
            }
            (true, 1) => Slot::Shared(lane[0].0, signs),
            (true, 2) => {
                let c: Vec<f64> =
                    lane.iter().map(|&(x, _)| graph.constant(x).expect("a constant slot")).collect();
                Slot::Constant(signed(&c, &signs))
            }
            _ => self.gather(&lane),
        }
    }

    /// The lanes' operands gathered from their scalar values into a vector.
    fn gather(&self, lane: &[(Expr, bool)]) -> Slot {
        let value = |&(x, s): &(Expr, bool)| {
            let r = &self.rendered[&x];
            if s {
                negated(r)
            } else {
                r.tokens.clone()
            }
        };
        Slot::Gather(lane.iter().map(value).collect())
    }

    /// The slot's vector as held (its per-lane signs aside), and those signs.
    fn slot_vector(&self, slot: &Slot, n: usize) -> (TokenStream, Vec<bool>) {
        let ty = lane_type(n);
        match slot {
            Slot::Group(h, signs) => (self.lane_values[h].tokens.clone(), signs.clone()),
            Slot::Half(h, right, signs) => {
                let v = &self.lane_values[h].tokens;
                let half = if *right { quote!(right) } else { quote!(left) };
                (quote!(#v.#half()), signs.clone())
            }
            Slot::Shared(x, signs) => {
                let t = &self.rendered[x].tokens;
                (quote!(#ty::splat(#t)), signs.clone())
            }
            Slot::Constant(c) => (lane_constant(c), vec![false; n]),
            Slot::Gather(values) => (quote!(#ty::new([#(#values),*])), vec![false; n]),
        }
    }

    /// Group `g` as a vector expression, and which lanes it holds negated.
    fn lane_expression(&self, g: usize) -> (LaneValue, Vec<bool>) {
        let slots = self.slots(g);
        let n = self.lanes.groups[g].nodes.len();
        let node = self.graph.node(self.lanes.groups[g].nodes[0]);
        let plain = |tokens| (LaneValue { tokens, product: None }, vec![false; n]);
        match (node, &slots[..]) {
            (Node::Sqrt(_), [a]) => {
                let (x, s) = self.slot_vector(a, n);
                if s.iter().any(|&m| m) {
                    let k = lane_constant(&signed(&vec![1.0; n], &s));
                    plain(quote!((#x * #k).sqrt()))
                } else {
                    plain(quote!(#x.sqrt()))
                }
            }
            (Node::Mul(..), [a, b]) | (Node::Div(..), [a, b]) => {
                let div = matches!(node, Node::Div(..));
                let ((x, sx), (y, sy)) = (self.slot_vector(a, n), self.slot_vector(b, n));
                let (x, y, negated) = match (a, b) {
                    (Slot::Constant(c), _) => (lane_constant(&signed(c, &sy)), y, vec![false; n]),
                    (_, Slot::Constant(c)) => (x, lane_constant(&signed(c, &sx)), vec![false; n]),
                    _ => (x, y, sx.iter().zip(&sy).map(|(p, q)| p != q).collect()),
                };
                if div {
                    (LaneValue { tokens: quote!(#x / #y), product: None }, negated)
                } else {
                    (LaneValue { tokens: quote!(#x * #y), product: Some((x, y)) }, negated)
                }
            }
            (_, [a, b]) => self.lane_sum(a, b, n),
            _ => unreachable!("lane groups are sums, products, quotients or roots"),
        }
    }

    /// `±x ± y` of two slots.
    fn lane_sum(&self, a: &Slot, b: &Slot, n: usize) -> (LaneValue, Vec<bool>) {
        let ((x, sx), (y, sy)) = (self.slot_vector(a, n), self.slot_vector(b, n));
        let product = |s: &Slot| match s {
            Slot::Group(h, _) => self.lane_values[h].product.clone(),
            _ => None,
        };
        let plus = vec![false; n];
        // With a constant, the lanes hold the other slot's sign: `±c + y`.
        let (x, sx, y, sy, pa, pb, negated) = match (a, b) {
            (Slot::Constant(c), _) => {
                (lane_constant(&signed(c, &sy)), plus.clone(), y, plus, None, product(b), sy)
            }
            (_, Slot::Constant(c)) => {
                (x, plus.clone(), lane_constant(&signed(c, &sx)), plus, product(a), None, sx)
            }
            _ => (x, sx.clone(), y, sy, product(a), product(b), sx),
        };
        let minus: Vec<bool> = sx.iter().zip(&sy).map(|(p, q)| p != q).collect();
        let ty = lane_type(n);
        let tokens = if minus.iter().all(|&m| !m) {
            match (pa, pb) {
                (_, Some((p, q))) => quote!(#ty::madd(#p, #q, #x)),
                (Some((p, q)), _) => quote!(#ty::madd(#p, #q, #y)),
                _ => quote!(#x + #y),
            }
        } else if minus.iter().all(|&m| m) {
            match (pa, pb) {
                (_, Some((p, q))) => quote!(#ty::madd(-#p, #q, #x)),
                (Some((p, q)), _) => quote!(#ty::madd(#p, #q, -#y)),
                _ => quote!(#x - #y),
            }
        } else {
            let k = lane_constant(&signed(&vec![1.0; n], &minus));
            quote!(#ty::madd(#y, #k, #x))
        };
        (LaneValue { tokens, product: None }, negated)
    }
}

/// `c` with the lanes `negated` negated.
fn signed(c: &[f64], negated: &[bool]) -> Vec<f64> {
    c.iter().zip(negated).map(|(&c, &n)| if n { -c } else { c }).collect()
}

/// The vector type of `n` lanes: `F4::<F>` or `F2::<F>`.
fn lane_type(n: usize) -> TokenStream {
    match n {
        4 => quote!(F4::<F>),
        _ => quote!(F2::<F>),
    }
}

/// The name of a group's vector: what its nodes' labels have in common
/// (`s_haa` for `s_lf_haa`, `s_lh_haa`, …; `p_thigh_x` for `p_lf_thigh_x`, …),
/// `v` and the first node's number otherwise.
fn lane_name(graph: &Graph, nodes: &[Expr]) -> String {
    let fallback = format!("v{}", nodes[0].0);
    let labels: Vec<Vec<String>> = nodes
        .iter()
        .filter_map(|&e| match graph.node(e) {
            Node::Input(n) => Some(graph.inputs[n as usize].name.clone()),
            _ => graph.labels.get(&e).map(|l| ident_text(l)),
        })
        .map(|l| l.split('_').map(String::from).collect())
        .collect();
    if labels.len() < nodes.len() || labels.iter().any(|l| l.len() != labels[0].len()) {
        return fallback;
    }
    let common: Vec<&str> = (0..labels[0].len())
        .filter(|&i| labels.iter().all(|l| l[i] == labels[0][i]))
        .map(|i| labels[0][i].as_str())
        .filter(|t| !t.is_empty())
        .collect();
    if common.len() + 1 != labels[0].len() {
        return fallback;
    }
    let side = if nodes.len() == LANES { "" } else { "_pair" };
    format!("{}{side}", common.join("_"))
}

/// A vector constant.
fn lane_constant(c: &[f64]) -> TokenStream {
    let ty = lane_type(c.len());
    if c.iter().all(|&v| v.to_bits() == c[0].to_bits()) {
        let v = literal(c[0]).tokens;
        return quote!(#ty::splat(#v));
    }
    let values = c.iter().map(|&v| literal(v).tokens);
    quote!(#ty::new([#(#values),*]))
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

fn constants(robot: &Robot, kernels: &[KernelReport], toml_text: &str, urdf_text: &str) -> TokenStream {
    let name = &robot.name;
    let coords = robot.model.coordinate_names();
    let coords = coords.iter().map(|c| c.as_str());
    let toml_path = absolute(&robot.toml_path);
    let urdf_path = absolute(&robot.urdf_path);
    let (toml_hash, urdf_hash) = (fnv1a(toml_text), fnv1a(urdf_text));
    let counts = kernels.iter().map(|k| {
        let n = &k.name;
        let o = k.ops;
        let (a, m, d, g, t, s, l, v) = (o.adds, o.muls, o.divs, o.negs, o.trig, o.sqrts, k.lines, k.in_lanes);
        quote!(pushrec_codegen::KernelCost { name: #n, adds: #a, muls: #m, divs: #d, negs: #g, trig: #t, sqrts: #s, lines: #l, in_lanes: #v })
    });
    let n_kernels = kernels.len();
    quote! {
        /// Name of the robot (URDF `<robot name>`).
        pub const ROBOT_NAME: &str = #name;
        /// The 18 coordinates in q order.
        pub const COORDINATES: [&str; 18] = [#(#coords),*];
        /// Path of the robot.toml the kernels were generated from.
        pub const ROBOT_TOML_PATH: &str = #toml_path;
        /// Path of the URDF the kernels were generated from.
        pub const URDF_PATH: &str = #urdf_path;
        /// The robot.toml text the kernels were generated from.
        pub const ROBOT_TOML: &str = include_str!(#toml_path);
        /// The URDF text the kernels were generated from.
        pub const URDF: &str = include_str!(#urdf_path);
        /// FNV-1a 64-bit hashes of robot.toml and the URDF.
        pub const SOURCE_HASHES: [u64; 2] = [#toml_hash, #urdf_hash];
        /// Version of pushrec-codegen that wrote this file.
        pub const GENERATOR_VERSION: &str = #GENERATOR_VERSION;
        /// Operation counts and generated lines of each kernel.
        pub const KERNEL_COSTS: [pushrec_codegen::KernelCost; #n_kernels] = [#(#counts),*];
    }
}

fn absolute(path: &Path) -> String {
    std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf()).display().to_string()
}

/// FNV-1a, 64 bit: a stable content hash for the provenance header.
pub fn fnv1a(text: &str) -> u64 {
    text.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3))
}

const HEADER: &str = r#"// @generated by pushrec-codegen {{ version }} — DO NOT EDIT.
//
// Dynamics kernels of robot `{{ robot }}`, straight-line code from the
// expression graph of pushrec-codegen's generic algorithms (CRBA, RNEA,
// point Jacobians, stance map, edge moments, the LᵀDL forward dynamics and
// M⁻¹, dual-number derivatives), shared subexpressions computed once.
//
// Sources:
//   {{ toml }}  (FNV-1a {{ toml_hash }})
//   {{ urdf }}  (FNV-1a {{ urdf_hash }})
//
// `cargo build` regenerates this file when a source or the generator changes.
// Print it with `pushrec codegen --print`.
//
// kernel          adds   muls   divs   negs   trig   sqrt  lines  lanes
// (lanes: operations computed in lanes, four or two legs at a time)
{% for k in kernels %}// {{ k.name | truncate(length=14, end="") }}{{ k.pad }}{{ k.counts }}
{% endfor %}"#;

fn header(robot: &Robot, toml_text: &str, urdf_text: &str, kernels: &[KernelReport]) -> String {
    let rows: Vec<HashMap<&str, String>> = kernels
        .iter()
        .map(|k| {
            let o = k.ops;
            let counts: String = [o.adds, o.muls, o.divs, o.negs, o.trig, o.sqrts, k.lines, k.in_lanes]
                .iter()
                .map(|c| format!("{c:>7}"))
                .collect();
            let pad = " ".repeat(14usize.saturating_sub(k.name.len()));
            HashMap::from([("name", k.name.clone()), ("pad", pad), ("counts", counts)])
        })
        .collect();
    let mut context = tera::Context::new();
    context.insert("version", GENERATOR_VERSION);
    context.insert("robot", &robot.name);
    context.insert("toml", &absolute(&robot.toml_path));
    context.insert("urdf", &absolute(&robot.urdf_path));
    context.insert("toml_hash", &format!("{:016x}", fnv1a(toml_text)));
    context.insert("urdf_hash", &format!("{:016x}", fnv1a(urdf_text)));
    context.insert("kernels", &rows);
    tera::Tera::one_off(HEADER, &context, false).expect("the header template renders")
}

/// Loads `robot.toml` and generates its kernels; the error names the file at fault.
pub fn generate_from_file(toml_path: &Path) -> Result<Generated, crate::RobotError> {
    let sources = crate::load::Sources::read(toml_path)?;
    let robot = sources.robot()?;
    Ok(generate(&robot, &sources.toml_text, &sources.urdf_text))
}
