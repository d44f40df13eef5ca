//! Paired stores: outputs in adjacent columns of a matrix that are lanes of
//! the leg vectors, written two columns at a time.
//!
//! A row's entries `(i, j)` and `(i, j + 1)` that are lane `a` of one group
//! and lane `b` of another (`a`, `b` in the vectors' low half), with another
//! row's `(i', j')` and `(i', j' + 1)` that are lanes `a + 2` and `b + 2` of
//! the same groups, make a [`Quad`]: one in-half shuffle of the two vectors
//! ([`crate::kernels::F4::pairs`]) and two 16-byte stores, instead of four
//! lane extractions and four 8-byte stores. The leg-base blocks of `M⁻¹`
//! are made of them (a base row's leg columns, a leg row's base columns).

use super::specs::{Cell, Output};
use crate::lanes::{Lanes, LANES};
use crate::sym::{Expr, Graph};
use proc_macro2::{Literal, TokenStream};
use quote::quote;
use std::collections::HashMap;

/// Four outputs written together: `(i, j)`, `(i, j + 1)` from the low halves,
/// `(i', j')`, `(i', j' + 1)` from the high halves.
#[derive(Clone, Debug)]
struct Quad {
    /// The four cells, in lane order of the shuffled vector.
    cells: [Cell; 4],
    /// The groups of the first and the second column, and their lanes in the low half.
    groups: [usize; 2],
    lanes: [usize; 2],
    /// Which of the four cells have their value (their group emitted).
    ready: [bool; 4],
}

/// The paired stores of a function, and which of them wait for values.
#[derive(Default)]
pub(super) struct Stores {
    quads: Vec<Quad>,
    /// Each paired cell's quad and place in it.
    slot: HashMap<Cell, (usize, usize)>,
}

impl Stores {
    /// Pairs the matrix outputs `outputs` that lanes of 4-lane groups compute.
    pub(super) fn plan(graph: &Graph, outputs: &[Output], lanes: &Lanes) -> Stores {
        let vector = |e: Expr| -> Option<(usize, usize)> {
            let &(g, l) = lanes.place.get(&e)?;
            (lanes.groups[g].nodes.len() == LANES && !lanes.is_leaf(graph, g)).then_some((g, l))
        };
        let mut lane_at: HashMap<Cell, (usize, usize)> = HashMap::new();
        let mut cells_of: HashMap<Expr, Vec<Cell>> = HashMap::new();
        for o in outputs {
            if let (Some(cell), Some(place)) = (&o.cell, vector(o.expr)) {
                lane_at.insert(cell.clone(), place);
                cells_of.entry(o.expr).or_default().push(cell.clone());
            }
        }
        let mut stores = Stores::default();
        for o in outputs {
            let Some(first) = &o.cell else { continue };
            let Some(quad) = stores.quad_at(first, &lane_at, &cells_of, lanes) else { continue };
            let q = stores.quads.len();
            for (k, c) in quad.cells.iter().enumerate() {
                stores.slot.insert(c.clone(), (q, k));
            }
            stores.quads.push(quad);
        }
        stores
    }

    /// The quad that starts at `first` (low half, first column), if its
    /// three other cells are lanes of the right groups and not yet paired.
    fn quad_at(
        &self,
        first: &Cell,
        lane_at: &HashMap<Cell, (usize, usize)>,
        cells_of: &HashMap<Expr, Vec<Cell>>,
        lanes: &Lanes,
    ) -> Option<Quad> {
        let free = |c: &Cell| !self.slot.contains_key(c);
        let second = right_of(first);
        let (&(g, a), &(h, b)) = (lane_at.get(first)?, lane_at.get(&second)?);
        if a >= 2 || b >= 2 || !free(first) || !free(&second) {
            return None;
        }
        // The high halves: lane a + 2 of g in some cell, lane b + 2 of h right of it.
        let high = lanes.groups[g].nodes[a + 2];
        cells_of.get(&high)?.iter().find_map(|third| {
            let fourth = right_of(third);
            let fits = lane_at.get(&fourth) == Some(&(h, b + 2)) && free(third) && free(&fourth);
            fits.then(|| Quad {
                cells: [first.clone(), second.clone(), third.clone(), fourth],
                groups: [g, h],
                lanes: [a, b],
                ready: [false; 4],
            })
        })
    }

    /// Whether `cell` is written by a paired store.
    pub(super) fn is_paired(&self, cell: &Cell) -> bool {
        self.slot.contains_key(cell)
    }

    /// Whether every quad has been written.
    pub(super) fn all_written(&self) -> bool {
        self.quads.iter().all(|q| q.ready.iter().all(|&r| r))
    }

    /// Marks `cell`'s value as computed; when its quad has all four, the
    /// quad's store, with `vector(g)` the vector of group `g` and
    /// `negated(g, l)` whether its lane `l` holds its node negated.
    pub(super) fn ready(
        &mut self,
        cell: &Cell,
        vector: impl Fn(usize) -> TokenStream,
        negated: impl Fn(usize, usize) -> bool,
    ) -> Option<TokenStream> {
        let &(q, k) = self.slot.get(cell)?;
        let quad = &mut self.quads[q];
        quad.ready[k] = true;
        if !quad.ready.iter().all(|&r| r) {
            return None;
        }
        let ([g, h], [a, b]) = (quad.groups, quad.lanes);
        let (x, y) = (vector(g), vector(h));
        let (la, lb) = (Literal::usize_unsuffixed(a), Literal::usize_unsuffixed(b));
        let signs = [negated(g, a), negated(h, b), negated(g, a + 2), negated(h, b + 2)];
        let shuffled = quote!(F4::<F>::pairs::<#la, #lb>(#x, #y));
        let value = if signs.iter().all(|&s| !s) {
            shuffled
        } else if signs.iter().all(|&s| s) {
            quote!(-#shuffled)
        } else {
            let k = signs.map(|s| if s { quote!(-1.0) } else { quote!(1.0) });
            quote!(#shuffled * F4::<F>::new([#(#k),*]))
        };
        let (low, high) = (slice(&quad.cells[0]), slice(&quad.cells[2]));
        Some(quote! {
            let pair = #value;
            pair.store_low(&mut #low);
            pair.store_high(&mut #high);
        })
    }
}

/// The cell right of `c`.
fn right_of(c: &Cell) -> Cell {
    Cell { col: c.col + 1, ..c.clone() }
}

/// `matrix[row][col..]`, where a pair starting at `c` is stored.
fn slice(c: &Cell) -> TokenStream {
    let matrix: TokenStream = c.matrix.parse().expect("a matrix expression parses back");
    let (i, j) = (Literal::usize_unsuffixed(c.row), Literal::usize_unsuffixed(c.col));
    quote!(#matrix[#i][#j..])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lanes::Group;
    use crate::scalar::Scalar;

    /// Two 4-lane groups `r0`, `r1` (a leg's first two joints, one lane per
    /// leg) stored as a base row's leg columns `out[0][2 + 2l + r]` and as
    /// the legs' rows' column 0, `out[1 + l][0]`; and the matrix outputs.
    fn layout() -> (Graph, Lanes, Vec<Output>) {
        Graph::begin();
        let x = Graph::input("x", "q", &[0]);
        let groups: Vec<Vec<Expr>> = (0..2)
            .map(|r| (0..LANES).map(|l| x * Expr::from_f64((2 + 10 * r + l) as f64)).collect())
            .collect();
        let graph = Graph::take();
        let lanes = Lanes::of(
            groups.iter().map(|nodes| Group { negated: vec![false; LANES], nodes: nodes.clone() }).collect(),
        );
        let cell = |row, col| Some(Cell { matrix: "out".into(), row, col });
        let mut outputs = Vec::new();
        for (r, nodes) in groups.iter().enumerate() {
            for (l, &e) in nodes.iter().enumerate() {
                outputs.push(Output { target: quote!(out), expr: e, cell: cell(0, 2 + 2 * l + r) });
                outputs.push(Output { target: quote!(out), expr: e, cell: cell(1 + l + 4 * r, 0) });
            }
        }
        (graph, lanes, outputs)
    }

    #[test]
    fn adjacent_columns_of_lanes_pair_up_with_the_high_halves() {
        let (graph, lanes, outputs) = layout();
        let stores = Stores::plan(&graph, &outputs, &lanes);
        // out[0][2..4] (lane 0 of both groups) with out[0][6..8] (lane 2), and
        // out[0][4..6] (lane 1) with out[0][8..10] (lane 3); column 0 has no
        // right neighbour and stays single.
        assert_eq!(stores.quads.len(), 2);
        for q in &stores.quads {
            assert_eq!(q.groups, [0, 1]);
            let a = q.lanes[0];
            let cols: Vec<usize> = q.cells.iter().map(|c| c.col).collect();
            assert_eq!(cols, [2 + 2 * a, 3 + 2 * a, 6 + 2 * a, 7 + 2 * a]);
        }
        assert!(outputs
            .iter()
            .filter(|o| o.cell.as_ref().unwrap().col == 0)
            .all(|o| !stores.is_paired(o.cell.as_ref().unwrap())));
    }

    #[test]
    fn a_quad_is_written_once_all_four_values_are_ready() {
        let (graph, lanes, outputs) = layout();
        let mut stores = Stores::plan(&graph, &outputs, &lanes);
        let cells = stores.quads[0].cells.clone();
        let vector = |g: usize| if g == 0 { quote!(r0) } else { quote!(r1) };
        let negated = |g: usize, l: usize| g == 1 && l == 2;
        for c in &cells[..3] {
            assert!(stores.ready(c, vector, negated).is_none());
        }
        let code = stores.ready(&cells[3], vector, negated).expect("the fourth value completes the quad");
        let text = code.to_string().replace(' ', "");
        assert!(text.contains("F4::<F>::pairs::<0,0>(r0,r1)*F4::<F>::new([1.0,1.0,1.0,-1.0])"), "{text}");
        assert!(
            text.contains("store_low(&mutout[0][2..])") && text.contains("store_high(&mutout[0][6..])"),
            "{text}"
        );
        assert!(!stores.all_written());
    }
}
