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
