//! Deterministic linear algebra for the implicit scheme: fixed-chunk dot products (the same
//! bits with any thread count) and a block-Jacobi preconditioned conjugate gradient (Hestenes &
//! Stiefel 1952; Saad 2003, Alg. 9.1) over per-particle `D`-vectors, matrix-free: the operator
//! is given by [`BlockOperator`].

use super::coarse::CoarseSpace;
use crate::base::dim::Vector;
use rayon::prelude::*;

/// Chunk length of the partial sums: fixed, so the summation order does not depend on the
/// number of threads.
pub const CHUNK: usize = 256;

/// `sum_i f(a_i, b_i)`, summed in fixed chunks of [`CHUNK`] (serial inside a chunk, chunks
/// added in order). `partials` is scratch (resized, not reallocated once large enough).
fn pair_sum<T: Sync>(
    a: &[T],
    b: &[T],
    partials: &mut Vec<f64>,
    f: impl Fn(&T, &T) -> f64 + Sync,
) -> f64 {
    let n = a.len().div_ceil(CHUNK);
    partials.resize(n, 0.0);
    partials
        .par_iter_mut()
        .zip(a.par_chunks(CHUNK).zip(b.par_chunks(CHUNK)))
        .for_each(|(s, (x, y))| {
            let mut acc = 0.0;
            for (u, v) in x.iter().zip(y) {
                acc += f(u, v);
            }
            *s = acc;
        });
    partials.iter().sum()
}

/// `sum_i a_i . b_i` in fixed chunks ([`pair_sum`]).
pub fn dot<const D: usize>(a: &[Vector<D>], b: &[Vector<D>], partials: &mut Vec<f64>) -> f64 {
    pair_sum(a, b, partials, |u, v| u.dot(v))
}

/// `sum_i |a_i - b_i|^2` in fixed chunks ([`pair_sum`]).
pub fn dist2<const D: usize>(a: &[Vector<D>], b: &[Vector<D>], partials: &mut Vec<f64>) -> f64 {
    pair_sum(a, b, partials, |u, v| (u - v).norm_squared())
}

/// `sum_i a_i b_i` over scalars, in fixed chunks (see [`dot`]).
pub fn dot_scalar(a: &[f64], b: &[f64], partials: &mut Vec<f64>) -> f64 {
    let n = a.len().div_ceil(CHUNK);
    partials.resize(n, 0.0);
    partials
        .par_iter_mut()
        .zip(a.par_chunks(CHUNK).zip(b.par_chunks(CHUNK)))
        .for_each(|(s, (x, y))| *s = x.iter().zip(y).map(|(u, v)| u * v).sum());
    partials.iter().sum()
}

/// `sum_i a_i` in fixed chunks (see [`dot`]).
pub fn sum(a: &[f64], partials: &mut Vec<f64>) -> f64 {
    let n = a.len().div_ceil(CHUNK);
    partials.resize(n, 0.0);
    partials
        .par_iter_mut()
        .zip(a.par_chunks(CHUNK))
        .for_each(|(s, x)| *s = x.iter().sum());
    partials.iter().sum()
}

/// A symmetric positive definite operator on per-particle vectors with a block-diagonal
/// preconditioner, given row by row so that [`pcg`] can fuse each row with the vector
/// updates and partial sums of its iteration (two parallel passes per iteration instead of
/// eight: at a few thousand particles the passes, not the arithmetic, set the cost on two
/// threads).
pub trait BlockOperator<const D: usize>: Sync {
    /// Row `i` of `A x`, with `x_j` given by `x(j)`.
    fn row(&self, i: usize, x: impl Fn(usize) -> Vector<D>) -> Vector<D>;
    /// Row `i` of `P^-1 r` (P: the block diagonal of A).
    fn precondition_row(&self, i: usize, r: &Vector<D>) -> Vector<D>;

    /// Whether [`row`](Self::row) needs [`prepare`](Self::prepare) on its argument first (an
    /// operator that is a product of two gather passes). Then [`pcg`] materialises each
    /// search direction before the matrix-vector pass.
    fn needs_prepare(&self) -> bool {
        false
    }

    /// Per-particle intermediate data of `A x` for the rows to come (only called when
    /// [`needs_prepare`](Self::needs_prepare)).
    fn prepare(&mut self, _x: &[Vector<D>]) {}

    /// `out = A x`.
    fn apply(&self, x: &[Vector<D>], out: &mut [Vector<D>]) {
        out.par_chunks_mut(CHUNK).enumerate().for_each(|(c, o)| {
            for (k, oi) in o.iter_mut().enumerate() {
                *oi = self.row(c * CHUNK + k, |j| x[j]);
            }
        });
    }
}

/// Scratch vectors of [`pcg`], kept between solves (no allocation once sized).
#[derive(Clone, Debug, Default)]
pub struct CgScratch<const D: usize> {
    r: Vec<Vector<D>>,
    z: Vec<Vector<D>>,
    p: Vec<Vector<D>>,
    p_next: Vec<Vector<D>>,
    q: Vec<Vector<D>>,
    partials: Vec<f64>,
    partials2: Vec<f64>,
}

/// What a solve achieved.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct CgOutcome {
    /// Iterations taken.
    pub iterations: usize,
    /// Final relative residual `|b - A x| / |b|` (0 when b = 0).
    pub residual: f64,
    /// Whether `residual <= tolerance`.
    pub converged: bool,
}

/// Solves `A x = b` from the initial guess in `x` until `|b - A x| <= tol |b|` or `max_it`
/// iterations. Every reduction is summed in fixed chunks of [`CHUNK`] rows (serial inside a
/// chunk, chunks added in order), so the result is bit-identical for any thread count. Each
/// iteration is two parallel passes: `p = z + beta p` fused into `q = A p` and `p . q`, then
/// `x += alpha p`, `r -= alpha q`, `z = P^-1 r`, `r . r` and `r . z`. With a `coarse` level
/// (enabled) the preconditioner is two-level: `z = P^-1 r + R^T A_c^-1 R r`
/// ([`CoarseSpace`]), its coarse part computed serially between the passes.
// Long because it is one preconditioned CG loop (with its two-level preconditioner and
// deterministic reductions) that reads best whole, as in Saad (2003), Alg. 9.1.
pub fn pcg<const D: usize, Op: BlockOperator<D>>(
    op: &mut Op,
    b: &[Vector<D>],
    x: &mut [Vector<D>],
    tol: f64,
    max_it: usize,
    s: &mut CgScratch<D>,
    mut coarse: Option<&mut CoarseSpace<D>>,
) -> CgOutcome {
    if coarse.as_ref().is_some_and(|c| !c.enabled) {
        coarse = None;
    }
    let n = b.len();
    for v in [&mut s.r, &mut s.z, &mut s.p, &mut s.p_next, &mut s.q] {
        v.resize(n, Vector::<D>::zeros());
    }
    let nc = n.div_ceil(CHUNK);
    s.partials.resize(nc, 0.0);
    s.partials2.resize(nc, 0.0);
    let bnorm = dot(b, b, &mut s.partials).sqrt();
    if bnorm == 0.0 {
        x.par_iter_mut().for_each(|v| *v = Vector::<D>::zeros());
        return CgOutcome {
            iterations: 0,
            residual: 0.0,
            converged: true,
        };
    }
    let two_pass = op.needs_prepare();
    if two_pass {
        op.prepare(x);
    }
    // r = b - A x, z = P^-1 r, p = z; r . r and r . z.
    {
        let op = &*op;
        let xs = &*x;
        s.r.par_chunks_mut(CHUNK)
            .zip(s.z.par_chunks_mut(CHUNK))
            .zip(s.p.par_chunks_mut(CHUNK))
            .zip(s.partials.par_iter_mut().zip(s.partials2.par_iter_mut()))
            .enumerate()
            .for_each(|(c, (((r, z), p), (rr, rz)))| {
                let (mut a, mut bb) = (0.0, 0.0);
                for k in 0..r.len() {
                    let i = c * CHUNK + k;
                    let ri = b[i] - op.row(i, |j| xs[j]);
                    let zi = op.precondition_row(i, &ri);
                    a += ri.dot(&ri);
                    bb += ri.dot(&zi);
                    r[k] = ri;
                    z[k] = zi;
                    p[k] = zi;
                }
                *rr = a;
                *rz = bb;
            });
    }
    let mut res = s.partials.iter().sum::<f64>().sqrt() / bnorm;
    if res <= tol {
        return CgOutcome {
            iterations: 0,
            residual: res,
            converged: true,
        };
    }
    let mut rz: f64 = s.partials2.iter().sum();
    if let Some(c) = coarse.as_deref_mut() {
        rz += c.correct(&s.r);
        prolong(c, &s.z, 0.0, &mut s.p);
    }
    let mut beta = 0.0;
    let mut first = true;
    let mut it = 0;
    while it < max_it {
        it += 1;
        if two_pass {
            if !first {
                // p = z + beta p in a pass of its own: the operator needs all of p first.
                let z = &s.z;
                s.p.par_chunks_mut(CHUNK).enumerate().for_each(|(c, pc)| {
                    for (k, pi) in pc.iter_mut().enumerate() {
                        *pi = z[c * CHUNK + k] + *pi * beta;
                    }
                });
                first = true;
            }
            op.prepare(&s.p);
        }
        let op = &*op;
        // p = z + beta p (after the first iteration), q = A p, p . q.
        {
            let (z, p_old) = (&s.z, &s.p);
            let pj = |j: usize| z[j] + p_old[j] * beta;
            s.q.par_chunks_mut(CHUNK)
                .zip(s.p_next.par_chunks_mut(CHUNK))
                .zip(s.partials.par_iter_mut())
                .enumerate()
                .for_each(|(c, ((q, pn), pq))| {
                    let mut acc = 0.0;
                    for k in 0..q.len() {
                        let i = c * CHUNK + k;
                        let (pi, qi) = if first {
                            (p_old[i], op.row(i, |j| p_old[j]))
                        } else {
                            (pj(i), op.row(i, pj))
                        };
                        acc += pi.dot(&qi);
                        q[k] = qi;
                        pn[k] = pi;
                    }
                    *pq = acc;
                });
        }
        std::mem::swap(&mut s.p, &mut s.p_next);
        first = false;
        let pq: f64 = s.partials.iter().sum();
        if pq.is_nan() || pq <= 0.0 {
            // Not positive definite (or breakdown): stop, the caller sees the residual.
            break;
        }
        let alpha = rz / pq;
        // x += alpha p, r -= alpha q, z = P^-1 r; r . r and r . z.
        {
            let (p, q) = (&s.p, &s.q);
            x.par_chunks_mut(CHUNK)
                .zip(s.r.par_chunks_mut(CHUNK))
                .zip(s.z.par_chunks_mut(CHUNK))
                .zip(s.partials.par_iter_mut().zip(s.partials2.par_iter_mut()))
                .enumerate()
                .for_each(|(c, (((xc, r), z), (rr, rzp)))| {
                    let (mut a, mut bb) = (0.0, 0.0);
                    for k in 0..r.len() {
                        let i = c * CHUNK + k;
                        xc[k] += p[i] * alpha;
                        r[k] -= q[i] * alpha;
                        a += r[k].dot(&r[k]);
                        let zi = op.precondition_row(i, &r[k]);
                        bb += r[k].dot(&zi);
                        z[k] = zi;
                    }
                    *rr = a;
                    *rzp = bb;
                });
        }
        res = s.partials.iter().sum::<f64>().sqrt() / bnorm;
        if res <= tol {
            break;
        }
        let mut rz_new: f64 = s.partials2.iter().sum();
        if let Some(c) = coarse.as_deref_mut() {
            rz_new += c.correct(&s.r);
        }
        beta = rz_new / rz;
        rz = rz_new;
        if let Some(c) = coarse.as_deref() {
            // Two-level: p = (z + R^T e_c) + beta p in a pass of its own, so that the
            // matrix-vector pass stays a plain gather.
            prolong(c, &s.z, beta, &mut s.p);
            first = true;
        }
    }
    CgOutcome {
        iterations: it,
        residual: res,
        converged: res <= tol,
    }
}

/// `p = (z + R^T e_c) + beta p` (the two-level preconditioned residual into the search
/// direction).
fn prolong<const D: usize>(c: &CoarseSpace<D>, z: &[Vector<D>], beta: f64, p: &mut [Vector<D>]) {
    p.par_chunks_mut(CHUNK).enumerate().for_each(|(k, pc)| {
        for (m, pi) in pc.iter_mut().enumerate() {
            let i = k * CHUNK + m;
            *pi = (z[i] + c.ec[c.agg[i] as usize]) + *pi * beta;
        }
    });
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::base::dim::Tensor;

    /// A 1D chain with mass m_i and springs k between neighbours, block-coupled in 2D:
    /// A = M + K, with a non-diagonal SPD block on the diagonal (so the block preconditioner
    /// matters). Symmetric positive definite.
    struct Chain {
        diag: Vec<Tensor<2>>,
        k: f64,
    }

    impl BlockOperator<2> for Chain {
        fn row(&self, i: usize, x: impl Fn(usize) -> Vector<2>) -> Vector<2> {
            let n = self.diag.len();
            let mut o = self.diag[i] * x(i);
            if i > 0 {
                o -= x(i - 1) * self.k;
            }
            if i + 1 < n {
                o -= x(i + 1) * self.k;
            }
            o
        }
        fn precondition_row(&self, i: usize, r: &Vector<2>) -> Vector<2> {
            self.diag[i].try_inverse().expect("SPD block") * r
        }
    }

    fn chain(n: usize) -> Chain {
        let k = 50.0;
        let diag = (0..n)
            .map(|i| {
                let m = 1.0 + 0.1 * (i % 7) as f64;
                Tensor::<2>::new(m + 2.0 * k + 3.0, 1.5, 1.5, m + 2.0 * k + 1.0)
            })
            .collect();
        Chain { diag, k }
    }

    /// CG recovers a known solution of a 1200-unknown SPD system: b = A x_true, solve from 0
    /// to a relative residual 1e-12; the error |x - x_true| / |x_true| must be below 1e-9
    /// (the condition number of A is below 100, so error <= cond * residual = 1e-10).
    #[test]
    fn cg_solves_spd_system_to_tolerance() {
        let n = 600;
        let mut op = chain(n);
        let x_true: Vec<Vector<2>> = (0..n)
            .map(|i| Vector::<2>::new((i as f64 * 0.37).sin(), (i as f64 * 0.11).cos()))
            .collect();
        let mut b = vec![Vector::<2>::zeros(); n];
        op.apply(&x_true, &mut b);
        let mut x = vec![Vector::<2>::zeros(); n];
        let mut s = CgScratch::default();
        let out = pcg(&mut op, &b, &mut x, 1e-12, 500, &mut s, None);
        assert!(out.converged, "{out:?}");
        assert!(out.iterations > 1 && out.iterations < 200, "{out:?}");
        let mut p = Vec::new();
        let err: Vec<Vector<2>> = x.iter().zip(&x_true).map(|(a, b)| a - b).collect();
        let rel = (dot(&err, &err, &mut p) / dot(&x_true, &x_true, &mut p)).sqrt();
        assert!(rel < 1e-9, "relative error {rel:e}");
        // An iteration cap below what is needed is reported as not converged.
        let mut x = vec![Vector::<2>::zeros(); n];
        let out = pcg(&mut op, &b, &mut x, 1e-12, 2, &mut s, None);
        assert!(!out.converged && out.iterations == 2 && out.residual > 1e-12);
    }

    /// The fixed-chunk dot product gives the same bits with 1 and 2 threads.
    #[test]
    fn dot_is_thread_count_independent() {
        let a: Vec<Vector<3>> = (0..10_000)
            .map(|i| Vector::<3>::new((i as f64).sin(), (i as f64 * 1.3).cos(), 1e-3 * i as f64))
            .collect();
        let run = |t: usize| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(t)
                .build()
                .expect("pool")
                .install(|| dot(&a, &a, &mut Vec::new()))
        };
        assert_eq!(run(1).to_bits(), run(2).to_bits());
    }
}
