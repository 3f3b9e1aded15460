//! The job queue that runs a set of cases: `workers` OS threads take the jobs in order, one
//! at a time each, until none is left. Each run builds its own rayon pool of the threads it is
//! given (`RunOptions::threads`), so at most `workers` runs progress at once; a rayon pool here
//! would let a waiting worker start further runs.

use std::sync::Mutex;

/// Runs `run(k, &jobs[k])` for every job on `workers` threads (at least one, at most one per
/// job) and returns the results in the jobs' order. `finished(done, n, k, &result)` is called
/// as each job ends, one call at a time, with the count of jobs done so far (1 to n): where a
/// study prints its per-run line.
pub fn run_jobs<J, R>(
    jobs: &[J],
    workers: usize,
    run: impl Fn(usize, &J) -> R + Sync,
    finished: impl Fn(usize, usize, usize, &R) + Sync,
) -> Vec<R>
where
    J: Sync,
    R: Send,
{
    let n = jobs.len();
    let next = Mutex::new(0usize);
    let done = Mutex::new(0usize);
    let slots: Vec<Mutex<Option<R>>> = (0..n).map(|_| Mutex::new(None)).collect();
    std::thread::scope(|sc| {
        for _ in 0..workers.max(1).min(n.max(1)) {
            sc.spawn(|| loop {
                let k = {
                    let Ok(mut g) = next.lock() else { return };
                    let k = *g;
                    *g += 1;
                    k
                };
                if k >= n {
                    return;
                }
                let r = run(k, &jobs[k]);
                if let Ok(mut d) = done.lock() {
                    *d += 1;
                    finished(*d, n, k, &r);
                }
                if let Ok(mut slot) = slots[k].lock() {
                    *slot = Some(r);
                }
            });
        }
    });
    // A worker that panicked has propagated its panic out of the scope above, so every slot
    // holds its result here.
    slots
        .into_iter()
        .filter_map(|m| m.into_inner().ok().flatten())
        .collect()
}

#[cfg(test)]
mod tests {
    use super::run_jobs;
    use std::sync::atomic::{AtomicUsize, Ordering};

    /// Every job runs once, the results come back in the jobs' order, and `finished` counts
    /// 1 to n.
    #[test]
    fn every_job_runs_once_in_order() {
        let calls = AtomicUsize::new(0);
        let counts = std::sync::Mutex::new(Vec::new());
        let jobs: Vec<usize> = (0..17).collect();
        let out = run_jobs(
            &jobs,
            3,
            |k, j| {
                calls.fetch_add(1, Ordering::SeqCst);
                assert_eq!(k, *j);
                j * j
            },
            |done, n, _, _| {
                assert_eq!(n, 17);
                counts.lock().expect("counts").push(done);
            },
        );
        assert_eq!(out, jobs.iter().map(|j| j * j).collect::<Vec<_>>());
        assert_eq!(calls.load(Ordering::SeqCst), 17);
        let mut c = counts.into_inner().expect("counts");
        c.sort();
        assert_eq!(c, (1..=17).collect::<Vec<_>>());
        assert!(run_jobs(&Vec::<u8>::new(), 4, |_, _| 0, |_, _, _, _| {}).is_empty());
    }
}
