//! Neighbour search: a cell-linked list with particles sorted by cell (counting sort), and
//! compact neighbour lists (CSR) built from it in parallel with rayon. O(N) in particles.
//!
//! Cells are cubes of side >= the search radius, so all neighbours of a particle lie in the
//! `3^D` cells around its own. Periodic axes wrap the cell grid and use the minimum-image
//! displacement. Lists are built with a radius `support + skin` and reused until some particle
//! has moved more than `skin / 2` (Verlet lists), so one list serves both force evaluations of
//! a predictor-corrector step and several steps after it.

use crate::base::dim::Vector;
use rayon::prelude::*;

/// The box the particles live in, with its periodic axes.
#[derive(Clone, Debug, PartialEq)]
pub struct Domain<const D: usize> {
    /// Lower corner (m).
    pub min: Vector<D>,
    /// Upper corner (m).
    pub max: Vector<D>,
    /// Periodic axes: positions wrap from max to min.
    pub periodic: [bool; D],
}

impl<const D: usize> Domain<D> {
    /// The edge lengths (m).
    pub fn lengths(&self) -> Vector<D> {
        self.max - self.min
    }

    /// True when any axis is periodic.
    pub fn any_periodic(&self) -> bool {
        self.periodic.iter().any(|&p| p)
    }

    /// The minimum-image displacement `a - b` (plain difference along non-periodic axes).
    #[inline]
    pub fn displacement(&self, a: &Vector<D>, b: &Vector<D>) -> Vector<D> {
        let mut d = a - b;
        for k in 0..D {
            if self.periodic[k] {
                let l = self.max[k] - self.min[k];
                if d[k] > 0.5 * l {
                    d[k] -= l;
                } else if d[k] < -0.5 * l {
                    d[k] += l;
                }
            }
        }
        d
    }

    /// [`displacement`](Self::displacement) with the periodicity known at compile time: with
    /// `PERIODIC = false` the plain difference `a - b`, free of per-axis tests, for the pair
    /// loops of boxes without periodic axes (callers pick `PERIODIC = any_periodic()` once).
    #[inline(always)]
    pub fn displacement_as<const PERIODIC: bool>(&self, a: &Vector<D>, b: &Vector<D>) -> Vector<D> {
        if PERIODIC {
            self.displacement(a, b)
        } else {
            a - b
        }
    }

    /// Wraps a position into the box along the periodic axes.
    #[inline]
    pub fn wrap(&self, x: &mut Vector<D>) {
        for k in 0..D {
            if self.periodic[k] {
                let l = self.max[k] - self.min[k];
                if x[k] >= self.max[k] {
                    x[k] -= l;
                } else if x[k] < self.min[k] {
                    x[k] += l;
                }
            }
        }
    }

    /// True when the position lies inside the box (closed).
    pub fn contains(&self, x: &Vector<D>) -> bool {
        (0..D).all(|k| x[k] >= self.min[k] && x[k] <= self.max[k])
    }
}

/// A uniform cell grid over a [`Domain`] holding one set of points sorted by cell.
#[derive(Clone, Debug)]
pub struct CellGrid<const D: usize> {
    domain: Domain<D>,
    cell_size: Vector<D>,
    dims: [usize; D],
    /// `cell_start[c]..cell_start[c+1]` indexes `sorted` for cell `c`.
    cell_start: Vec<u32>,
    /// Point indices in cell order.
    sorted: Vec<u32>,
    /// Per point, its cell (scratch, kept to avoid allocation).
    cell_of: Vec<u32>,
}

impl<const D: usize> CellGrid<D> {
    /// A grid with cells at least `radius` wide over `domain`.
    ///
    /// Errors when a periodic axis is shorter than three cells (neighbour cells would repeat).
    pub fn new(domain: &Domain<D>, radius: f64) -> Result<Self, String> {
        let mut dims = [1usize; D];
        let mut cell_size = Vector::<D>::zeros();
        let len = domain.lengths();
        for k in 0..D {
            let n = ((len[k] / radius).floor() as usize).max(1);
            if domain.periodic[k] && n < 3 {
                return Err(format!(
                    "periodic axis {k} is {:.4e} m long: it must be at least 3 search radii ({:.4e} m)",
                    len[k],
                    3.0 * radius
                ));
            }
            dims[k] = n;
            cell_size[k] = len[k] / n as f64;
        }
        let ncells: usize = dims.iter().product();
        if ncells > u32::MAX as usize / 2 {
            return Err("too many neighbour-search cells: enlarge dx or shrink the domain".into());
        }
        Ok(Self {
            domain: domain.clone(),
            cell_size,
            dims,
            cell_start: vec![0; ncells + 1],
            sorted: Vec::new(),
            cell_of: Vec::new(),
        })
    }

    /// The domain this grid covers.
    pub fn domain(&self) -> &Domain<D> {
        &self.domain
    }

    #[inline]
    fn cell_coords(&self, x: &Vector<D>) -> [usize; D] {
        let mut c = [0usize; D];
        for k in 0..D {
            let f = ((x[k] - self.domain.min[k]) / self.cell_size[k]).floor();
            // Points outside the box are binned into the edge cells (divergence checks catch them).
            c[k] = if f <= 0.0 {
                0
            } else {
                (f as usize).min(self.dims[k] - 1)
            };
        }
        c
    }

    #[inline]
    fn linear(&self, c: &[usize; D]) -> usize {
        let mut idx = 0;
        for k in (0..D).rev() {
            idx = idx * self.dims[k] + c[k];
        }
        idx
    }

    /// The linear cell index of a position (for sorting particles by cell).
    pub fn cell_index(&self, x: &Vector<D>) -> usize {
        self.linear(&self.cell_coords(x))
    }

    /// Bins `points` by cell with a counting sort (stable, so deterministic).
    pub fn bin(&mut self, points: &[Vector<D>]) {
        let n = points.len();
        self.cell_of.resize(n, 0);
        let (cell_of, this) = (std::mem::take(&mut self.cell_of), &*self);
        let mut cell_of = cell_of;
        cell_of
            .par_iter_mut()
            .zip(points.par_iter())
            .for_each(|(c, x)| *c = this.cell_index(x) as u32);
        self.cell_start.iter_mut().for_each(|s| *s = 0);
        for &c in &cell_of {
            self.cell_start[c as usize + 1] += 1;
        }
        for c in 0..self.cell_start.len() - 1 {
            self.cell_start[c + 1] += self.cell_start[c];
        }
        self.sorted.resize(n, 0);
        let mut fill = self.cell_start.clone();
        for (i, &c) in cell_of.iter().enumerate() {
            let slot = &mut fill[c as usize];
            self.sorted[*slot as usize] = i as u32;
            *slot += 1;
        }
        self.cell_of = cell_of;
    }

    /// The point indices in cell order (valid after [`bin`](Self::bin)).
    pub fn sorted(&self) -> &[u32] {
        &self.sorted
    }

    /// Calls `f(j)` for every binned point `j` in the `3^D` cells around `x` (candidates: the
    /// caller checks the distance). Each candidate is visited once, in a fixed order (cell
    /// order: x fastest).
    #[inline]
    pub fn for_each_candidate(&self, x: &Vector<D>, mut f: impl FnMut(u32)) {
        self.for_each_candidate_range(x, |lo, hi| {
            for &j in &self.sorted[lo..hi] {
                f(j);
            }
        });
    }

    /// Calls `f(lo, hi)` for ranges of [`sorted`](Self::sorted) that together hold the points
    /// of the `3^D` cells around `x`, in the order of
    /// [`for_each_candidate`](Self::for_each_candidate). The three cells of a row along x are
    /// adjacent in cell order, so a row is one range (three where x wraps periodically).
    #[inline]
    pub fn for_each_candidate_range(&self, x: &Vector<D>, mut f: impl FnMut(usize, usize)) {
        let c = self.cell_coords(x);
        let n0 = self.dims[0];
        // The x cells of a row: one contiguous run unless the x axis wraps around here.
        let wraps = self.domain.periodic[0] && (c[0] == 0 || c[0] + 1 >= n0);
        let (x_lo, x_hi) = (c[0].saturating_sub(1), (c[0] + 1).min(n0 - 1));
        // Offsets along axes 1..D, each -1..=1 (axis 1 fastest).
        let mut off = [-1i64; D];
        'rows: loop {
            let mut cc = c;
            let mut valid = true;
            for k in 1..D {
                let v = c[k] as i64 + off[k];
                let n = self.dims[k] as i64;
                if v < 0 || v >= n {
                    if self.domain.periodic[k] {
                        cc[k] = v.rem_euclid(n) as usize;
                    } else {
                        valid = false;
                        break;
                    }
                } else {
                    cc[k] = v as usize;
                }
            }
            if valid {
                if wraps {
                    for dx in -1i64..=1 {
                        cc[0] = (c[0] as i64 + dx).rem_euclid(n0 as i64) as usize;
                        let lc = self.linear(&cc);
                        f(
                            self.cell_start[lc] as usize,
                            self.cell_start[lc + 1] as usize,
                        );
                    }
                } else {
                    cc[0] = x_lo;
                    let first = self.linear(&cc);
                    let last = first + (x_hi - x_lo);
                    f(
                        self.cell_start[first] as usize,
                        self.cell_start[last + 1] as usize,
                    );
                }
            }
            let mut k = 1;
            loop {
                if k >= D {
                    break 'rows;
                }
                off[k] += 1;
                if off[k] <= 1 {
                    break;
                }
                off[k] = -1;
                k += 1;
            }
        }
    }
}

/// Compact neighbour lists: the neighbours of query `i` are `idx[start[i]..start[i+1]]`.
#[derive(Clone, Debug, Default)]
pub struct NeighbourList {
    start: Vec<u32>,
    idx: Vec<u32>,
    counts: Vec<u32>,
}

impl NeighbourList {
    /// The neighbours of query point `i`.
    #[inline]
    pub fn of(&self, i: usize) -> &[u32] {
        &self.idx[self.start[i] as usize..self.start[i + 1] as usize]
    }

    /// Index of the first pair of query `i` in the flat pair order (pairs of query `i` are
    /// `offset(i)..offset(i) + of(i).len()`), for per-pair arrays aligned with the lists.
    #[inline]
    pub fn offset(&self, i: usize) -> usize {
        self.start[i] as usize
    }

    /// Number of queries the lists were built for.
    pub fn queries(&self) -> usize {
        self.start.len().saturating_sub(1)
    }

    /// Writes the query of every pair into `out` (length [`pairs`](Self::pairs)), so that
    /// per-pair arrays can be filled with a flat parallel loop.
    pub fn owners(&self, out: &mut Vec<u32>) {
        out.clear();
        for i in 0..self.queries() {
            let n = self.start[i + 1] - self.start[i];
            out.extend(std::iter::repeat_n(i as u32, n as usize));
        }
    }

    /// The positions of query `i`'s neighbours in the pair-ordered storage (`0..pairs()`), to
    /// index arrays kept parallel to the lists.
    #[inline]
    pub fn range(&self, i: usize) -> std::ops::Range<usize> {
        self.start[i] as usize..self.start[i + 1] as usize
    }

    /// Calls `f(i, out_i, &mut per_pair[range(i)])` for every query `i`, in parallel, where
    /// `out_i` is query `i`'s item of `out` (a slice of per-query outputs, or a pair of such
    /// slices), so that each query writes its own outputs and its own slots of an array
    /// parallel to the lists. See [`par_csr_for_each`].
    pub fn par_for_each_mut<O, T, F>(&self, out: O, per_pair: &mut [T], min_len: usize, f: &F)
    where
        O: QueryOutputs,
        T: Send,
        F: Fn(usize, O::Item, &mut [T]) + Sync,
    {
        par_csr_for_each(&self.start, out, per_pair, min_len, f);
    }

    /// Total number of stored pairs.
    pub fn pairs(&self) -> usize {
        self.idx.len()
    }

    /// Builds the lists of all `queries` against the points binned in `grid` (positions
    /// `points`) within `radius`. With `exclude_self`, query `i` never lists point `i` (use it
    /// when the queries are the binned points themselves). Parallel, two passes (count, fill),
    /// and deterministic: each list is in the grid's cell order.
    pub fn build<const D: usize>(
        &mut self,
        grid: &CellGrid<D>,
        points: &[Vector<D>],
        queries: &[Vector<D>],
        radius: f64,
        exclude_self: bool,
    ) {
        if grid.domain().any_periodic() {
            self.build_as::<D, true>(grid, points, queries, radius, exclude_self);
        } else {
            self.build_as::<D, false>(grid, points, queries, radius, exclude_self);
        }
    }

    fn build_as<const D: usize, const PERIODIC: bool>(
        &mut self,
        grid: &CellGrid<D>,
        points: &[Vector<D>],
        queries: &[Vector<D>],
        radius: f64,
        exclude_self: bool,
    ) {
        let r2 = radius * radius;
        let nq = queries.len();
        self.counts.resize(nq, 0);
        self.counts
            .par_iter_mut()
            .with_min_len(LIST_CHUNK)
            .with_max_len(crate::base::parallel::FORCE_MAX_CHUNK)
            .enumerate()
            .for_each(|(i, cnt)| {
                let mut c = 0u32;
                scan_query::<D, PERIODIC>(
                    grid,
                    points,
                    &queries[i],
                    r2,
                    exclude_self.then_some(i),
                    &mut |_| c += 1,
                );
                *cnt = c;
            });
        self.start.resize(nq + 1, 0);
        self.start[0] = 0;
        for i in 0..nq {
            self.start[i + 1] = self.start[i] + self.counts[i];
        }
        let total = self.start[nq] as usize;
        self.idx.resize(total, 0);
        // Fill each query's own slice of the index buffer, in parallel.
        par_csr_for_each(
            &self.start,
            &mut self.counts[..],
            &mut self.idx,
            LIST_CHUNK,
            &|i, cnt: &mut u32, out: &mut [u32]| {
                let mut k = 0;
                scan_query::<D, PERIODIC>(
                    grid,
                    points,
                    &queries[i],
                    r2,
                    exclude_self.then_some(i),
                    &mut |j| {
                        out[k] = j;
                        k += 1;
                    },
                );
                debug_assert_eq!(k, *cnt as usize);
            },
        );
    }
}

/// Calls `hit(j)` for every point `j` of `grid` (positions `points`) closer than `sqrt(r2)` to
/// `xi`, in cell order, leaving out `skip`.
#[inline(always)]
fn scan_query<const D: usize, const PERIODIC: bool>(
    grid: &CellGrid<D>,
    points: &[Vector<D>],
    xi: &Vector<D>,
    r2: f64,
    skip: Option<usize>,
    hit: &mut impl FnMut(u32),
) {
    let dom = grid.domain();
    let sorted = grid.sorted();
    let skip = skip.map_or(u32::MAX, |s| s as u32);
    grid.for_each_candidate_range(xi, |lo, hi| {
        for &j in &sorted[lo..hi] {
            let near = dom
                .displacement_as::<PERIODIC>(xi, &points[j as usize])
                .norm_squared()
                < r2;
            if near && j != skip {
                hit(j);
            }
        }
    });
}

/// Queries per parallel task when building lists.
use crate::base::parallel::MIN_CHUNK as LIST_CHUNK;

/// Per-query outputs that [`par_csr_for_each`] splits between threads: a mutable slice (one
/// item per query), or a pair of them.
pub trait QueryOutputs: Send + Sized {
    /// What one query gets.
    type Item;
    /// Number of queries covered.
    fn len(&self) -> usize;
    /// True when no query is covered.
    fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// The outputs of queries `..mid` and `mid..`.
    fn split_at(self, mid: usize) -> (Self, Self);
    /// The items in query order.
    fn into_items(self) -> impl Iterator<Item = Self::Item>;
}

impl<'a, T: Send> QueryOutputs for &'a mut [T] {
    type Item = &'a mut T;
    fn len(&self) -> usize {
        <[T]>::len(self)
    }
    fn split_at(self, mid: usize) -> (Self, Self) {
        self.split_at_mut(mid)
    }
    fn into_items(self) -> impl Iterator<Item = Self::Item> {
        self.iter_mut()
    }
}

impl<A: QueryOutputs, B: QueryOutputs> QueryOutputs for (A, B) {
    type Item = (A::Item, B::Item);
    fn len(&self) -> usize {
        self.0.len()
    }
    fn split_at(self, mid: usize) -> (Self, Self) {
        let (a0, a1) = self.0.split_at(mid);
        let (b0, b1) = self.1.split_at(mid);
        ((a0, b0), (a1, b1))
    }
    fn into_items(self) -> impl Iterator<Item = Self::Item> {
        self.0.into_items().zip(self.1.into_items())
    }
}

/// For compressed lists with offsets `start` (query `i` owns `start[i]..start[i+1]`), calls
/// `f(i, out_i, &mut per_pair[start[i] - start[0]..start[i+1] - start[0]])` for every query,
/// in parallel: the query range is halved with `rayon::join` down to `min_len` queries, and
/// `out` and `per_pair` are split with it, so each call gets disjoint slots. No allocation;
/// the result does not depend on the thread count.
pub fn par_csr_for_each<O, T, F>(start: &[u32], out: O, per_pair: &mut [T], min_len: usize, f: &F)
where
    O: QueryOutputs,
    T: Send,
    F: Fn(usize, O::Item, &mut [T]) + Sync,
{
    assert_eq!(out.len() + 1, start.len(), "one output per query");
    assert_eq!(
        per_pair.len(),
        (start[out.len()] - start[0]) as usize,
        "one slot per pair"
    );
    split_csr(start, 0, out, per_pair, min_len.max(1), f);
}

fn split_csr<O, T, F>(start: &[u32], i0: usize, out: O, per_pair: &mut [T], min_len: usize, f: &F)
where
    O: QueryOutputs,
    T: Send,
    F: Fn(usize, O::Item, &mut [T]) + Sync,
{
    let n = out.len();
    if n <= min_len {
        let mut rest = per_pair;
        for (k, item) in out.into_items().enumerate() {
            let i = i0 + k;
            let (mine, tail) = rest.split_at_mut((start[i + 1] - start[i]) as usize);
            f(i, item, mine);
            rest = tail;
        }
        return;
    }
    let mid = n / 2;
    let (out_lo, out_hi) = out.split_at(mid);
    let (pp_lo, pp_hi) = per_pair.split_at_mut((start[i0 + mid] - start[i0]) as usize);
    rayon::join(
        || split_csr(start, i0, out_lo, pp_lo, min_len, f),
        || split_csr(start, i0 + mid, out_hi, pp_hi, min_len, f),
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    fn brute<const D: usize>(dom: &Domain<D>, pts: &[Vector<D>], r: f64) -> Vec<Vec<u32>> {
        (0..pts.len())
            .map(|i| {
                let mut v: Vec<u32> = (0..pts.len())
                    .filter(|&j| j != i && dom.displacement(&pts[i], &pts[j]).norm() < r)
                    .map(|j| j as u32)
                    .collect();
                v.sort();
                v
            })
            .collect()
    }

    fn lcg(seed: &mut u64) -> f64 {
        *seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (*seed >> 11) as f64 / (1u64 << 53) as f64
    }

    /// The cell list finds exactly the brute-force neighbour sets, with and without periodicity.
    #[test]
    fn matches_brute_force_2d_and_3d() {
        fn check<const D: usize>(periodic: [bool; D]) {
            let dom = Domain::<D> {
                min: Vector::<D>::zeros(),
                max: Vector::<D>::from_element(1.0),
                periodic,
            };
            let mut seed = 7;
            let pts: Vec<Vector<D>> = (0..600)
                .map(|_| Vector::<D>::from_fn(|_, _| lcg(&mut seed)))
                .collect();
            let r = 0.13;
            let mut grid = CellGrid::new(&dom, r).expect("grid");
            grid.bin(&pts);
            let mut nl = NeighbourList::default();
            nl.build(&grid, &pts, &pts, r, true);
            let reference = brute(&dom, &pts, r);
            for (i, refs) in reference.iter().enumerate() {
                let mut got = nl.of(i).to_vec();
                got.sort();
                assert_eq!(&got, refs, "particle {i}");
            }
        }
        check::<2>([false, false]);
        check::<2>([true, false]);
        check::<3>([false, false, false]);
        check::<3>([true, true, false]);
    }

    /// The row ranges visit the candidates of the `3^D` cells one by one in cell order (x
    /// fastest), wrapped where periodic: the same order as a plain loop over the cells, so the
    /// lists (and sums over them) do not depend on how the cells are walked.
    #[test]
    fn candidates_come_in_cell_order() {
        fn check<const D: usize>(periodic: [bool; D]) {
            let dom = Domain::<D> {
                min: Vector::<D>::zeros(),
                max: Vector::<D>::from_element(1.0),
                periodic,
            };
            let mut seed = 11;
            let pts: Vec<Vector<D>> = (0..400)
                .map(|_| Vector::<D>::from_fn(|_, _| lcg(&mut seed)))
                .collect();
            let mut grid = CellGrid::new(&dom, 0.2).expect("grid");
            grid.bin(&pts);
            for x in &pts {
                let c = grid.cell_coords(x);
                let mut expected = Vec::new();
                let cells = 3usize.pow(D as u32);
                for m in 0..cells {
                    let mut cc = [0usize; D];
                    let mut valid = true;
                    let mut rest = m;
                    for k in 0..D {
                        let v = c[k] as i64 + (rest % 3) as i64 - 1;
                        rest /= 3;
                        let n = grid.dims[k] as i64;
                        if (0..n).contains(&v) {
                            cc[k] = v as usize;
                        } else if periodic[k] {
                            cc[k] = v.rem_euclid(n) as usize;
                        } else {
                            valid = false;
                        }
                    }
                    if valid {
                        let lc = grid.linear(&cc);
                        let (s, e) = (grid.cell_start[lc], grid.cell_start[lc + 1]);
                        expected.extend_from_slice(&grid.sorted[s as usize..e as usize]);
                    }
                }
                let mut got = Vec::new();
                grid.for_each_candidate(x, |j| got.push(j));
                assert_eq!(got, expected);
            }
        }
        check::<2>([false, false]);
        check::<2>([true, false]);
        check::<2>([true, true]);
        check::<3>([false, false, false]);
        check::<3>([true, false, true]);
    }

    #[test]
    fn short_periodic_axis_is_refused() {
        let dom = Domain::<2> {
            min: Vector::<2>::zeros(),
            max: Vector::<2>::new(0.2, 1.0),
            periodic: [true, false],
        };
        assert!(CellGrid::new(&dom, 0.1).is_err());
    }
}
