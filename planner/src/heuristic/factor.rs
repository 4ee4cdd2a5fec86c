//! Factoring of product families of relaxed operators.
//!
//! Ground actions of one schema often form a product: `put-part(e, p, sl)` exists for every
//! part `p` and every slot `sl` of a SKU, with preconditions that split into a part side
//! (`part-held p e`), a slot side (`kit-on-table k`, not `slot-filled sl`) and a common core,
//! and effects that split the same way. In the relaxation, such a family reaches a slot-side
//! effect at `min_p max(A_p, B_sl) = max(min_p A_p, B_sl)` (and the same with sums), so one
//! auxiliary node "some `A_p` holds", reached by one zero-cost operator per part, and one
//! operator per slot reach exactly the same costs as the |parts| x |slots| operators did. At
//! 1,024 parts that turns about 33,000 `put-part` operators into about 2,000. The relaxed plan
//! maps a slot-side operator back to the ground action of the part its auxiliary node chose.

use std::collections::HashMap;

use super::ROp;
use crate::task::Task;

/// Schemas with fewer ground operators are left as they are (by default). Factoring changes which of
/// equally cheap supporters a relaxed plan takes (it chooses one member per family instead of
/// one per operator), and that is noise that can cost: Childsnack-15 (4,500 `make_sandwich`
/// operators) took 185,263 evaluations factored against 48,981. Where the exploration is
/// large enough to dominate, as in kitting at 1,024 parts (14,000-33,000 `put-part`
/// operators), it pays.
pub(super) const MIN_FAMILY: usize = 8192;
/// Operators sampled to find which arguments occur together.
const SAMPLE: usize = 64;
/// Schemas with more parameter components than this are not tried (2^k splits each).
const MAX_COMPONENTS: usize = 6;

/// Where a relaxed operator comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Origin {
    /// A ground action's precondition and effect (the operator's `action`).
    Action,
    /// Reaches a family's auxiliary node of one side, for one member of that side.
    Aux {
        /// Index of the member among its side's.
        member: u32,
    },
    /// The operator of member `member` of one side of family `family`; the ground action pairs
    /// it with the member the other side's auxiliary node `aux` chose.
    Side {
        /// Index into [`Factored::families`].
        family: u32,
        /// Index of the member among its side's.
        member: u32,
        /// The other side's auxiliary node.
        aux: u32,
        /// Whether `member` indexes the first side (rows of `actions`).
        first: bool,
    },
}

/// One factored family: its ground actions by (first-side member, second-side member).
#[derive(Debug, Clone)]
pub(super) struct Family {
    /// Members of the second side.
    pub(super) cols: u32,
    /// `actions[row * cols + col]`.
    pub(super) actions: Vec<u32>,
}

impl Family {
    /// The ground action of the operator of `member` paired with the other side's `chosen`.
    pub(super) fn action(&self, member: u32, chosen: u32, first: bool) -> u32 {
        let (r, c) = if first {
            (member, chosen)
        } else {
            (chosen, member)
        };
        self.actions[(r * self.cols + c) as usize]
    }
}

/// What factoring produced.
pub(super) struct Factored {
    /// The operators, factored families in place of their ground operators.
    pub(super) ops: Vec<ROp>,
    /// Per operator: where it comes from.
    pub(super) origin: Vec<Origin>,
    /// The factored families, indexed by [`Origin::Side`]'s `family`.
    pub(super) families: Vec<Family>,
    /// Auxiliary nodes added (numbered from the `first_aux` given).
    pub(super) n_aux: usize,
}

/// Replace every product family found among `ops` by its factored form. `node_text` names a
/// node (a fact or condition) so its objects can be matched against action arguments.
pub(super) fn factor(
    task: &Task,
    ops: Vec<ROp>,
    first_aux: u32,
    node_text: &dyn Fn(u32) -> String,
    min_family: usize,
) -> Factored {
    let mut out = Factored {
        ops: Vec::with_capacity(ops.len()),
        origin: Vec::with_capacity(ops.len()),
        families: Vec::new(),
        n_aux: 0,
    };
    // Operators of actions with exactly one relaxed operator, by schema and cost.
    let mut per_action = vec![0u32; task.actions.len()];
    for op in &ops {
        per_action[op.action as usize] += 1;
    }
    let mut groups: HashMap<(&str, u64), Vec<usize>> = HashMap::new();
    for (i, op) in ops.iter().enumerate() {
        let a = &task.actions[op.action as usize];
        if per_action[op.action as usize] == 1 {
            groups
                .entry((a.schema.as_str(), op.cost.to_bits()))
                .or_default()
                .push(i);
        }
    }
    // Per operator: whether a product took it, and the product it is the first of.
    let mut taken = vec![false; ops.len()];
    let mut first_of: HashMap<usize, Product> = HashMap::new();
    for members in groups.values() {
        if members.len() < min_family {
            continue;
        }
        let Some(split) = best_split(task, &ops, members, node_text) else {
            continue;
        };
        for sub in split {
            for &i in &sub.ops {
                taken[i] = true;
            }
            let first = *sub.ops.iter().min().expect("a product has operators");
            first_of.insert(first, sub);
        }
    }
    // The original order is kept (a product where its first operator was): the exploration
    // breaks ties between supporters by it, and on numeric many-SKU kitting another order made
    // relaxed plans change tools more often (2.5x the evaluations at 1,024 parts).
    for i in 0..ops.len() {
        if let Some(sub) = first_of.get(&i) {
            emit(&ops, sub, first_aux, &mut out);
        } else if !taken[i] {
            out.ops.push(ops[i].clone());
            out.origin.push(Origin::Action);
        }
    }
    out
}

/// A verified product: `ops[r * cols + c]` are the operators, with the sides' parts.
struct Product {
    ops: Vec<usize>,
    rows: usize,
    cols: usize,
    core_pre: Vec<u32>,
    row_pre: Vec<Vec<u32>>,
    col_pre: Vec<Vec<u32>>,
    core_add: Vec<u32>,
    row_add: Vec<Vec<u32>>,
    col_add: Vec<Vec<u32>>,
    row_moves: Vec<Vec<(u32, Option<f64>)>>,
    col_moves: Vec<Vec<(u32, Option<f64>)>>,
}

impl Product {
    /// Operators after factoring: one auxiliary and one side operator per column, and the same
    /// per row when rows have effects of their own.
    fn size(&self) -> usize {
        let rows_side = self.row_add.iter().any(|a| !a.is_empty())
            || self.row_moves.iter().any(|m| !m.is_empty());
        2 * self.cols + self.rows + if rows_side { self.rows + self.cols } else { 0 }
    }
}

/// The argument split of a schema's operators that leaves the fewest operators, as products
/// (one per value of the key arguments); `None` if none pays.
fn best_split(
    task: &Task,
    ops: &[ROp],
    members: &[usize],
    node_text: &dyn Fn(u32) -> String,
) -> Option<Vec<Product>> {
    let args = |i: usize| &task.actions[ops[i].action as usize].args;
    let arity = args(members[0]).len();
    if !(2..=31).contains(&arity) || members.iter().any(|&i| args(i).len() != arity) {
        return None;
    }
    // Positions that occur together in one node are on one side.
    let mut parent: Vec<usize> = (0..arity).collect();
    fn root(p: &mut [usize], mut x: usize) -> usize {
        while p[x] != x {
            p[x] = p[p[x]];
            x = p[x];
        }
        x
    }
    let mut used = vec![false; arity];
    for &i in members.iter().take(SAMPLE) {
        let op = &ops[i];
        let nodes = op
            .pre_nodes
            .iter()
            .chain(&op.add)
            .copied()
            .chain(op.moves.iter().map(|&(c, _)| c | MOVE_BIT));
        for n in nodes {
            let text = node_text(n);
            let objs: Vec<&str> = text
                .split(|c: char| c == '(' || c == ')' || c.is_whitespace())
                .filter(|t| !t.is_empty())
                .collect();
            let pos: Vec<usize> = (0..arity)
                .filter(|&k| objs.contains(&args(i)[k].as_str()))
                .collect();
            for &k in &pos {
                used[k] = true;
                let (a, b) = (root(&mut parent, pos[0]), root(&mut parent, k));
                parent[a] = b;
            }
        }
    }
    let mut comps: Vec<usize> = (0..arity)
        .filter(|&k| used[k])
        .map(|k| root(&mut parent, k))
        .collect();
    comps.sort_unstable();
    comps.dedup();
    if comps.len() < 2 || comps.len() > MAX_COMPONENTS {
        return None;
    }
    let comp_of: Vec<Option<usize>> = (0..arity)
        .map(|k| {
            let r = root(&mut parent, k);
            used[k].then(|| comps.iter().position(|&c| c == r))?
        })
        .collect();
    let mut best: Option<(usize, Vec<Product>)> = None;
    // Component 0 is always on the row side; every other subset goes with it or not.
    for mask in 0..(1u32 << (comps.len() - 1)) {
        let side = |k: usize| -> Option<bool> {
            let c = comp_of[k]?;
            Some(c == 0 || mask >> (c - 1) & 1 == 1)
        };
        let sides: Vec<Option<bool>> = (0..arity).map(side).collect();
        if sides.iter().all(|s| *s != Some(false)) {
            continue;
        }
        let Some(products) = products(task, ops, members, &sides) else {
            continue;
        };
        let size: usize = products.iter().map(Product::size).sum();
        if size * 2 <= members.len() && best.as_ref().is_none_or(|(b, _)| size < *b) {
            best = Some((size, products));
        }
    }
    best.map(|(_, p)| p)
}

/// Tags a numeric condition's index among node indices while matching objects.
pub(super) const MOVE_BIT: u32 = 1 << 31;

/// Split `members` by the key positions (`None` in `sides`) into products of rows (`Some(true)`
/// positions) and columns (`Some(false)`); `None` unless every one is an exact product.
fn products(
    task: &Task,
    ops: &[ROp],
    members: &[usize],
    sides: &[Option<bool>],
) -> Option<Vec<Product>> {
    let args = |i: usize| &task.actions[ops[i].action as usize].args;
    let pick = |i: usize, want: Option<bool>| -> Vec<&str> {
        args(i)
            .iter()
            .zip(sides)
            .filter(|(_, s)| **s == want)
            .map(|(a, _)| a.as_str())
            .collect()
    };
    let mut by_key: HashMap<Vec<&str>, Vec<usize>> = HashMap::new();
    for &i in members {
        by_key.entry(pick(i, None)).or_default().push(i);
    }
    let mut keys: Vec<_> = by_key.keys().cloned().collect();
    keys.sort_unstable();
    let mut out = Vec::new();
    for k in keys {
        let group = &by_key[&k];
        let mut row_ix: HashMap<Vec<&str>, usize> = HashMap::new();
        let mut col_ix: HashMap<Vec<&str>, usize> = HashMap::new();
        let mut cells = Vec::with_capacity(group.len());
        for &i in group {
            let n = row_ix.len();
            let r = *row_ix.entry(pick(i, Some(true))).or_insert(n);
            let n = col_ix.len();
            let c = *col_ix.entry(pick(i, Some(false))).or_insert(n);
            cells.push((r, c, i));
        }
        let (rows, cols) = (row_ix.len(), col_ix.len());
        if rows * cols != group.len() {
            return None;
        }
        let mut grid = vec![usize::MAX; rows * cols];
        for (r, c, i) in cells {
            if grid[r * cols + c] != usize::MAX {
                return None;
            }
            grid[r * cols + c] = i;
        }
        out.push(verify(ops, grid, rows, cols)?);
    }
    Some(out)
}

/// Sorted intersection.
fn meet<T: Copy + PartialOrd>(a: &[T], b: &[T]) -> Vec<T> {
    a.iter().copied().filter(|x| b.contains(x)).collect()
}

fn minus<T: Copy + PartialEq>(a: &[T], b: &[T]) -> Vec<T> {
    a.iter().copied().filter(|x| !b.contains(x)).collect()
}

/// Rows' and columns' intersections of a per-operator list.
#[allow(clippy::type_complexity)]
fn sides_of<T: Copy + PartialOrd>(
    grid: &[usize],
    rows: usize,
    cols: usize,
    get: &dyn Fn(usize) -> Vec<T>,
) -> (Vec<Vec<T>>, Vec<Vec<T>>) {
    let row: Vec<Vec<T>> = (0..rows)
        .map(|r| {
            (1..cols).fold(get(grid[r * cols]), |acc, c| {
                meet(&acc, &get(grid[r * cols + c]))
            })
        })
        .collect();
    let col: Vec<Vec<T>> = (0..cols)
        .map(|c| (1..rows).fold(get(grid[c]), |acc, r| meet(&acc, &get(grid[r * cols + c]))))
        .collect();
    (row, col)
}

/// What every row shares.
fn core_of<T: Copy + PartialOrd>(rows: &[Vec<T>]) -> Vec<T> {
    rows.iter()
        .skip(1)
        .fold(rows[0].clone(), |a, r| meet(&a, r))
}

/// Rows' and columns' sets split into the rows' shared core and what each side adds to it.
type Split = (Vec<u32>, Vec<Vec<u32>>, Vec<Vec<u32>>);

/// [`core_of`] the rows, and every row and column without it.
fn split_core((rows, cols): (Vec<Vec<u32>>, Vec<Vec<u32>>)) -> Split {
    let core = core_of(&rows);
    let rows = rows.iter().map(|r| minus(r, &core)).collect();
    let cols = cols.iter().map(|c| minus(c, &core)).collect();
    (core, rows, cols)
}

/// Check that every operator's preconditions are the core's, its row's and its column's
/// (disjoint, so sums are kept), and its effects its row's and column's; build the product.
fn verify(ops: &[ROp], grid: Vec<usize>, rows: usize, cols: usize) -> Option<Product> {
    let sorted = |mut v: Vec<u32>| {
        v.sort_unstable();
        v.dedup();
        v
    };
    let pre = |i: usize| sorted(ops[i].pre_nodes.clone());
    let add = |i: usize| sorted(ops[i].add.clone());
    let (core_pre, row_pre, col_pre) = split_core(sides_of(&grid, rows, cols, &pre));
    let (core_add, row_add, col_add) = split_core(sides_of(&grid, rows, cols, &add));
    let moves = |i: usize| -> Vec<(u32, u64)> {
        let mut m: Vec<(u32, u64)> = ops[i]
            .moves
            .iter()
            .map(|&(c, s)| (c, s.map_or(u64::MAX, f64::to_bits)))
            .collect();
        m.sort_unstable();
        m
    };
    let (row_moves, col_moves) = sides_of(&grid, rows, cols, &moves);
    for r in 0..rows {
        for c in 0..cols {
            let i = grid[r * cols + c];
            if row_pre[r].iter().any(|n| col_pre[c].contains(n)) {
                return None;
            }
            let p = sorted([&core_pre[..], &row_pre[r], &col_pre[c]].concat());
            if p.len() != core_pre.len() + row_pre[r].len() + col_pre[c].len() || p != pre(i) {
                return None;
            }
            if sorted([&core_add[..], &row_add[r], &col_add[c]].concat()) != add(i) {
                return None;
            }
            let mut m = [&row_moves[r][..], &col_moves[c]].concat();
            m.sort_unstable();
            m.dedup();
            if m != moves(i) {
                return None;
            }
        }
    }
    let unmove = |v: &Vec<(u32, u64)>| -> Vec<(u32, Option<f64>)> {
        v.iter()
            .map(|&(c, s)| (c, (s != u64::MAX).then(|| f64::from_bits(s))))
            .collect()
    };
    // A move every row makes stays with the columns only.
    let core_moves = core_of(&row_moves);
    let row_moves: Vec<_> = row_moves
        .iter()
        .map(|r| unmove(&minus(r, &core_moves)))
        .collect();
    let col_moves: Vec<_> = col_moves.iter().map(unmove).collect();
    Some(Product {
        ops: grid,
        rows,
        cols,
        core_pre,
        row_pre,
        col_pre,
        core_add,
        row_add,
        col_add,
        row_moves,
        col_moves,
    })
}

/// Append a product's factored operators.
fn emit(ops: &[ROp], p: &Product, first_aux: u32, out: &mut Factored) {
    let family = out.families.len() as u32;
    let template = &ops[p.ops[0]];
    let (cost, action) = (template.cost, template.action);
    out.families.push(Family {
        cols: p.cols as u32,
        actions: p.ops.iter().map(|&i| ops[i].action).collect(),
    });
    let aux_node = |out: &mut Factored| {
        out.n_aux += 1;
        first_aux + out.n_aux as u32 - 1
    };
    let side = |out: &mut Factored,
                members: &[Vec<u32>],
                others: &[Vec<u32>],
                adds: &[Vec<u32>],
                moves: &[Vec<(u32, Option<f64>)>],
                core_add: &[u32],
                first: bool| {
        let aux = aux_node(out);
        for (m, pre) in others.iter().enumerate() {
            out.ops.push(ROp {
                action,
                pre_nodes: pre.clone(),
                add: vec![aux],
                moves: Vec::new(),
                cost: 0.0,
            });
            out.origin.push(Origin::Aux { member: m as u32 });
        }
        for (m, pre) in members.iter().enumerate() {
            let mut pre_nodes = [&p.core_pre[..], pre, &[aux]].concat();
            pre_nodes.sort_unstable();
            out.ops.push(ROp {
                action,
                pre_nodes,
                add: [core_add, &adds[m]].concat(),
                moves: moves[m].clone(),
                cost,
            });
            out.origin.push(Origin::Side {
                family,
                member: m as u32,
                aux,
                first,
            });
        }
    };
    side(
        out,
        &p.col_pre,
        &p.row_pre,
        &p.col_add,
        &p.col_moves,
        &p.core_add,
        false,
    );
    let rows_side =
        p.row_add.iter().any(|a| !a.is_empty()) || p.row_moves.iter().any(|m| !m.is_empty());
    if rows_side {
        side(
            out,
            &p.row_pre,
            &p.col_pre,
            &p.row_add,
            &p.row_moves,
            &[],
            true,
        );
    }
}
