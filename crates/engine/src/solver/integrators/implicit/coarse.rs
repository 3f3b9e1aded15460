//! Two-level preconditioner of the viscous solve (docs/equations.md section 12): block Jacobi
//! plus a coarse correction on aggregates of particles,
//!
//! ```text
//! z = P_J^-1 r + R^T A_c^-1 R r,        A_c = R A R^T (scalar part),
//! ```
//!
//! where `R` sums the residuals of the particles of each aggregate (piecewise-constant
//! aggregation, as in smoothed-aggregation multigrid without the smoothing) and `A_c` is the
//! Galerkin product of the viscous matrix with the wall and slip blocks of its diagonal
//! replaced by their mean eigenvalue (trace / D), so that one scalar factor serves every
//! velocity component. Both parts are symmetric positive (semi-)definite, so `z` is a valid CG
//! preconditioner. Block Jacobi alone leaves the smooth modes, whose viscous coupling
//! `dt eta / (rho h^2)` (about 60 for the pre-failure VGM branch at the paper's resolution)
//! dominates the mass, to CG: the coarse level removes them.
//!
//! Aggregates are the cells of a grid of edge `3h` (about 15 particles in 2D), numbered by
//! reverse Cuthill-McKee so that the coarse matrix has a narrow envelope; it is factored by an
//! envelope (profile) Cholesky once per linear system. Everything is serial and in a fixed
//! order: the same bits with any thread count.

use crate::base::dim::Vector;
use crate::particles::neighbours::NeighbourList;
use rayon::prelude::*;

/// Envelope Cholesky work above which the coarse level is skipped (flops; a 3D case whose
/// aggregates form a wide front would spend more in the factor than it saves in CG).
const MAX_FACTOR_WORK: f64 = 3e7;

/// Aggregates, the envelope of the coarse matrix and its factor.
#[derive(Clone, Debug, Default)]
pub struct CoarseSpace<const D: usize> {
    /// Aggregate of each fluid particle.
    pub agg: Vec<u32>,
    /// Number of aggregates.
    n_c: usize,
    /// First column of each coarse row in the envelope.
    first: Vec<usize>,
    /// Offset of each row's envelope in `l`.
    start: Vec<usize>,
    /// The coarse matrix, then its Cholesky factor, row by row over the envelope.
    l: Vec<f64>,
    /// Whether the level is in use (structure built, work below the cap, factor positive).
    pub enabled: bool,
    /// Restricted residual and coarse correction.
    pub rc: Vec<Vector<D>>,
    pub ec: Vec<Vector<D>>,
    keys: Vec<([i64; 3], u32)>,
    /// Envelope slot of each particle's diagonal and of each pair (`u32::MAX`: upper
    /// triangle, counted from the other side).
    diag_slot: Vec<u32>,
    pair_slot: Vec<u32>,
    /// Particles and pairs of each envelope slot (CSR).
    diag_start: Vec<u32>,
    diag_items: Vec<u32>,
    pair_start: Vec<u32>,
    pair_items: Vec<u32>,
}

impl<const D: usize> CoarseSpace<D> {
    /// Groups the particles at `x` into cells of edge `edge` (m), numbers the aggregates by
    /// reverse Cuthill-McKee (George & Liu 1981: a narrow envelope for any domain shape) and
    /// builds the envelope of the coarse matrix and the slot of every pair of the fluid-fluid
    /// lists `nl` in it. Call when the lists change; between rebuilds the aggregates keep
    /// their particles.
    // Long because the aggregation, the coarse matrix and its factorisation are one pass over
    // the pairs with shared index maps.
    pub fn build(&mut self, x: &[Vector<D>], nl: &NeighbourList, edge: f64) {
        let n = x.len();
        self.enabled = false;
        if n == 0 {
            return;
        }
        self.keys.clear();
        for (i, p) in x.iter().enumerate() {
            let mut k = [0i64; 3];
            for d in 0..D {
                k[d] = (p[d] / edge).floor() as i64;
            }
            self.keys.push((k, i as u32));
        }
        self.keys.sort_unstable();
        self.agg.resize(n, 0);
        let mut id = 0u32;
        for q in 0..n {
            if q > 0 && self.keys[q].0 != self.keys[q - 1].0 {
                id += 1;
            }
            self.agg[self.keys[q].1 as usize] = id;
        }
        let n_c = id as usize + 1;
        self.n_c = n_c;
        // Aggregate graph (sorted, unique neighbours).
        let mut edges: Vec<(u32, u32)> = Vec::with_capacity(nl.pairs());
        for i in 0..n {
            let a = self.agg[i];
            for &j in nl.of(i) {
                let b = self.agg[j as usize];
                if a != b {
                    edges.push((a, b));
                }
            }
        }
        edges.sort_unstable();
        edges.dedup();
        let mut adj_start = vec![0usize; n_c + 1];
        for &(a, _) in &edges {
            adj_start[a as usize + 1] += 1;
        }
        for a in 0..n_c {
            adj_start[a + 1] += adj_start[a];
        }
        let adj = |a: usize| {
            edges[adj_start[a]..adj_start[a + 1]]
                .iter()
                .map(|e| e.1 as usize)
        };
        let deg = |a: usize| adj_start[a + 1] - adj_start[a];
        // Reverse Cuthill-McKee from a pseudo-peripheral node of each component.
        let mut order: Vec<usize> = Vec::with_capacity(n_c);
        let mut seen = vec![false; n_c];
        let mut level = vec![usize::MAX; n_c];
        let bfs_last = |start: usize, level: &mut Vec<usize>| -> usize {
            let mut queue = vec![start];
            level[start] = 0;
            let mut head = 0;
            let mut last = start;
            while head < queue.len() {
                let a = queue[head];
                head += 1;
                if level[a] > level[last] || (level[a] == level[last] && deg(a) < deg(last)) {
                    last = a;
                }
                for b in adj(a) {
                    if level[b] == usize::MAX {
                        level[b] = level[a] + 1;
                        queue.push(b);
                    }
                }
            }
            for &a in &queue {
                level[a] = usize::MAX;
            }
            last
        };
        for root in 0..n_c {
            if seen[root] {
                continue;
            }
            let start = bfs_last(bfs_last(root, &mut level), &mut level);
            let head0 = order.len();
            order.push(start);
            seen[start] = true;
            let mut head = head0;
            let mut next: Vec<usize> = Vec::new();
            while head < order.len() {
                let a = order[head];
                head += 1;
                next.clear();
                next.extend(adj(a).filter(|&b| !seen[b]));
                next.sort_by_key(|&b| (deg(b), b));
                for &b in &next {
                    seen[b] = true;
                    order.push(b);
                }
            }
        }
        order.reverse();
        let mut rank = vec![0u32; n_c];
        for (r, &a) in order.iter().enumerate() {
            rank[a] = r as u32;
        }
        for g in self.agg.iter_mut() {
            *g = rank[*g as usize];
        }
        // Envelope: the lowest coupled aggregate of each row.
        self.first.clear();
        self.first.extend(0..n_c);
        for &(a, b) in &edges {
            let (a, b) = (rank[a as usize] as usize, rank[b as usize] as usize);
            if b < self.first[a] {
                self.first[a] = b;
            }
        }
        self.start.clear();
        let mut off = 0;
        let mut work = 0.0;
        for a in 0..n_c {
            self.start.push(off);
            let w = a - self.first[a] + 1;
            off += w;
            work += (w * w) as f64;
        }
        // Slots of the diagonal and of each pair (lower triangle only) in the envelope.
        self.diag_slot.clear();
        self.diag_slot.extend(
            self.agg
                .iter()
                .map(|&a| (self.start[a as usize] + (a as usize - self.first[a as usize])) as u32),
        );
        self.pair_slot.clear();
        for i in 0..n {
            let a = self.agg[i] as usize;
            let row = self.start[a] - self.first[a];
            for &j in nl.of(i) {
                let b = self.agg[j as usize] as usize;
                self.pair_slot
                    .push(if b <= a { (row + b) as u32 } else { u32::MAX });
            }
        }
        // The same grouped by slot (ascending particle and pair order within a slot), so the
        // coarse matrix is gathered in parallel.
        let group = |slots: &[u32], start: &mut Vec<u32>, items: &mut Vec<u32>| {
            start.clear();
            start.resize(off + 1, 0);
            for &sl in slots {
                if sl != u32::MAX {
                    start[sl as usize + 1] += 1;
                }
            }
            for q in 0..off {
                start[q + 1] += start[q];
            }
            items.clear();
            items.resize(start[off] as usize, 0);
            let mut fill: Vec<u32> = start[..off].to_vec();
            for (p, &sl) in slots.iter().enumerate() {
                if sl != u32::MAX {
                    items[fill[sl as usize] as usize] = p as u32;
                    fill[sl as usize] += 1;
                }
            }
        };
        group(&self.diag_slot, &mut self.diag_start, &mut self.diag_items);
        group(&self.pair_slot, &mut self.pair_start, &mut self.pair_items);
        self.l.resize(off, 0.0);
        self.rc.resize(n_c, Vector::<D>::zeros());
        self.ec.resize(n_c, Vector::<D>::zeros());
        self.enabled = work <= MAX_FACTOR_WORK && n_c > 1;
    }

    /// Forms `A_c = R A R^T` from the viscous matrix (`diag_trace[i]` the trace of row `i`'s
    /// diagonal block over D, `k[p]` the coupling of pair `p` of the lists given to
    /// [`build`](Self::build), `A_ij = -k_ij I`) and factors it. Disables the level on a
    /// non-positive pivot.
    pub fn factor(&mut self, diag_trace: impl Fn(usize) -> f64 + Sync, k: &[f64]) {
        if !self.enabled {
            return;
        }
        let (ds, di, ps, pi) = (
            &self.diag_start,
            &self.diag_items,
            &self.pair_start,
            &self.pair_items,
        );
        self.l
            .par_iter_mut()
            .with_min_len(256)
            .enumerate()
            .for_each(|(q, v)| {
                let mut s = 0.0;
                for &i in &di[ds[q] as usize..ds[q + 1] as usize] {
                    s += diag_trace(i as usize);
                }
                for &p in &pi[ps[q] as usize..ps[q + 1] as usize] {
                    s -= k[p as usize];
                }
                *v = s;
            });
        // Envelope Cholesky, row by row: L_ab = (A_ab - sum_c L_ac L_bc) / L_bb.
        for a in 0..self.n_c {
            let (fa, ra) = (self.first[a], self.start[a] - self.first[a]);
            for b in fa..=a {
                let (fb, rb) = (self.first[b], self.start[b] - self.first[b]);
                let mut s = self.l[ra + b];
                for c in fa.max(fb)..b {
                    s -= self.l[ra + c] * self.l[rb + c];
                }
                if b < a {
                    self.l[ra + b] = s / self.l[rb + b];
                } else if s > 0.0 && s.is_finite() {
                    self.l[ra + a] = s.sqrt();
                } else {
                    self.enabled = false;
                    return;
                }
            }
        }
    }

    /// `rc = R r` and `ec = A_c^-1 rc`; returns `rc . ec` (the coarse part of `r . z`).
    pub fn correct(&mut self, r: &[Vector<D>]) -> f64 {
        self.rc.iter_mut().for_each(|v| *v = Vector::<D>::zeros());
        for (i, ri) in r.iter().enumerate() {
            self.rc[self.agg[i] as usize] += ri;
        }
        // Forward: L y = rc.
        for a in 0..self.n_c {
            let (fa, ra) = (self.first[a], self.start[a] - self.first[a]);
            let mut s = self.rc[a];
            for c in fa..a {
                s -= self.ec[c] * self.l[ra + c];
            }
            self.ec[a] = s / self.l[ra + a];
        }
        // Backward: L^T e = y (column-oriented over the rows' envelopes).
        for a in (0..self.n_c).rev() {
            let (fa, ra) = (self.first[a], self.start[a] - self.first[a]);
            let ea = self.ec[a] / self.l[ra + a];
            self.ec[a] = ea;
            for c in fa..a {
                let v = ea * self.l[ra + c];
                self.ec[c] -= v;
            }
        }
        self.rc.iter().zip(&self.ec).map(|(a, b)| a.dot(b)).sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::particles::neighbours::{CellGrid, Domain};
    use crate::solver::implicit::cg::{pcg, BlockOperator, CgScratch};

    /// A lattice of 30 x 8 particles with symmetric couplings `k` (scaled by `stiff`) over
    /// lists of radius 1.5 dx, mass 1: the matrix `A = M + K` of the viscous solve's form.
    fn lattice(stiff: f64) -> (Vec<Vector<2>>, NeighbourList, Vec<f64>, f64) {
        let dx = 0.01;
        let mut x = Vec::new();
        for i in 0..30 {
            for j in 0..8 {
                x.push(Vector::<2>::new(i as f64 * dx, j as f64 * dx));
            }
        }
        let dom = Domain::<2> {
            min: Vector::<2>::new(-0.1, -0.1),
            max: Vector::<2>::new(0.5, 0.2),
            periodic: [false; 2],
        };
        let radius = 1.5 * dx;
        let mut grid = CellGrid::new(&dom, radius).expect("grid");
        grid.bin(&x);
        let mut nl = NeighbourList::default();
        nl.build(&grid, &x, &x, radius, true);
        let k: Vec<f64> = (0..nl.pairs())
            .map(|p| 1.0 + 0.1 * (p % 3) as f64)
            .collect();
        // Symmetric couplings: k_ij = k_ji.
        let mut kk = vec![0.0; nl.pairs()];
        for i in 0..x.len() {
            for (q, &j) in nl.of(i).iter().enumerate() {
                let j = j as usize;
                let back = nl
                    .of(j)
                    .iter()
                    .position(|&t| t as usize == i)
                    .expect("symmetric");
                kk[nl.offset(i) + q] = stiff * (k[nl.offset(i) + q] + k[nl.offset(j) + back]) * 0.5;
            }
        }
        (x, nl, kk, dx)
    }

    struct Lattice<'a> {
        nl: &'a NeighbourList,
        k: &'a [f64],
    }

    impl Lattice<'_> {
        fn diag(&self, i: usize) -> f64 {
            let base = self.nl.offset(i);
            1.0 + self.k[base..base + self.nl.of(i).len()].iter().sum::<f64>()
        }
    }

    impl BlockOperator<2> for Lattice<'_> {
        fn row(&self, i: usize, x: impl Fn(usize) -> Vector<2>) -> Vector<2> {
            let mut o = x(i) * self.diag(i);
            for (q, &j) in self.nl.of(i).iter().enumerate() {
                o -= x(j as usize) * self.k[self.nl.offset(i) + q];
            }
            o
        }
        fn precondition_row(&self, i: usize, r: &Vector<2>) -> Vector<2> {
            r / self.diag(i)
        }
    }

    /// The envelope Cholesky solves the Galerkin coarse system exactly: `A_c e = R r` holds to
    /// 1e-12 after `correct`, `A_c = R A R^T` applied particle by particle.
    #[test]
    fn coarse_solve_inverts_the_galerkin_matrix() {
        let (x, nl, kk, dx) = lattice(1.0);
        let op = Lattice { nl: &nl, k: &kk };
        let mut c = CoarseSpace::<2>::default();
        c.build(&x, &nl, 2.6 * dx);
        assert!(
            c.enabled && c.n_c > 4 && c.n_c < x.len(),
            "{} aggregates",
            c.n_c
        );
        c.factor(|i| op.diag(i), &kk);
        assert!(c.enabled);
        let r: Vec<Vector<2>> = (0..x.len())
            .map(|i| Vector::<2>::new((i as f64 * 0.3).sin(), (i as f64 * 0.7).cos()))
            .collect();
        c.correct(&r);
        let mut ac_e = vec![Vector::<2>::zeros(); c.n_c];
        for i in 0..x.len() {
            let a = c.agg[i] as usize;
            ac_e[a] += op.row(i, |j| c.ec[c.agg[j] as usize]);
        }
        let worst = ac_e
            .iter()
            .zip(&c.rc)
            .map(|(a, r)| (a - r).norm() / r.norm().max(1e-300))
            .fold(0.0f64, f64::max);
        assert!(worst < 1e-12, "{worst:e}");
    }

    /// With the coarse level, CG reaches the same solution (to 1e-8 relative, the tolerance
    /// 1e-10 allows for a condition number up to 100) in fewer than half the iterations of
    /// block Jacobi, on a lattice whose couplings are 60 times its masses (the pre-failure VGM
    /// branch at the paper's resolution: `dt eta / (rho h^2)` about 60).
    #[test]
    fn coarse_level_cuts_cg_iterations() {
        let (x, nl, kk, dx) = lattice(60.0);
        let mut op = Lattice { nl: &nl, k: &kk };
        let b: Vec<Vector<2>> = (0..x.len())
            .map(|i| Vector::<2>::new(1.0 + 0.1 * (i as f64 * 0.3).sin(), -0.5))
            .collect();
        let mut s = CgScratch::default();
        let mut x_j = vec![Vector::<2>::zeros(); x.len()];
        let plain = pcg(&mut op, &b, &mut x_j, 1e-10, 2000, &mut s, None);
        let mut c = CoarseSpace::<2>::default();
        c.build(&x, &nl, 2.6 * dx);
        c.factor(|i| op.diag(i), &kk);
        let mut x_c = vec![Vector::<2>::zeros(); x.len()];
        let two = pcg(&mut op, &b, &mut x_c, 1e-10, 2000, &mut s, Some(&mut c));
        assert!(plain.converged && two.converged, "{plain:?} {two:?}");
        eprintln!(
            "CG iterations: block Jacobi {}, two-level {}",
            plain.iterations, two.iterations
        );
        assert!(
            2 * two.iterations < plain.iterations,
            "two-level {} against block Jacobi {}",
            two.iterations,
            plain.iterations
        );
        let (mut num, mut den) = (0.0, 0.0);
        for (a, b) in x_c.iter().zip(&x_j) {
            num += (a - b).norm_squared();
            den += b.norm_squared();
        }
        assert!((num / den).sqrt() < 1e-8, "{:e}", (num / den).sqrt());
    }
}
