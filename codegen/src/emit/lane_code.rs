//! Leg-parallel emission: a group of [`crate::lanes`] as one `F4<F>` (or
//! `F2<F>`) operation, its operands gathered into slots, the lanes' signs
//! carried per lane.

use super::{ident_text, literal, negated, Body, Rendered, ATOM, UNARY};
use crate::lanes::{self, LANES};
use crate::sym::{Expr, Graph, Node};
use proc_macro2::{Literal, TokenStream};
use quote::quote;

/// A lane group's value: its variable, or a product written inline at its one user.
#[derive(Clone)]
pub(super) struct LaneValue {
    tokens: TokenStream,
    product: Option<(TokenStream, TokenStream)>,
}

/// An operand slot of a lane group: the four lanes' operands as one vector.
pub(super) enum Slot {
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

impl LaneValue {
    /// The vector's tokens.
    pub(super) fn tokens(&self) -> TokenStream {
        self.tokens.clone()
    }
}

impl<'a> Body<'a> {
    pub(super) fn emit_group(&mut self, g: usize) {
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
        // Before the stores: a paired store reads the group's vector.
        self.lane_values.insert(g, value.clone());
        for (l, &e) in nodes.iter().enumerate() {
            let lane = Literal::usize_unsuffixed(l);
            let v = &value.tokens;
            let tokens = if negated[l] { quote!(-#v.lanes()[#lane]) } else { quote!(#v.lanes()[#lane]) };
            let precedence = if negated[l] { UNARY } else { ATOM };
            self.store(e, &tokens);
            self.rendered.insert(e, Rendered { tokens, precedence, size: 0, product: None });
        }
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
