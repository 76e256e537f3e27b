//! Independent jobs on up to one thread per core, each thread with the large stack that the
//! generator's recursion (elaboration, emission of nested selects, syn's drop) needs.

use crate::error::GenError;
use std::sync::atomic::{AtomicUsize, Ordering};

/// What the threads do, for their names and errors (`"emitting"` → "an emitting thread").
#[derive(Clone, Copy)]
pub struct Workers {
    pub name: &'static str,
    pub what: &'static str,
    pub stack_bytes: usize,
}

impl Workers {
    /// `job(&state, i)` for every i in 0..n, in index order; each thread makes its `state` once
    /// (with `init`) and takes the next index from a shared counter. A thread that cannot start,
    /// fails to init or panics is an error.
    pub fn map_with<S, T: Send>(
        self,
        n: usize,
        init: impl Fn() -> Result<S, GenError> + Sync,
        job: impl Fn(&S, usize) -> T + Sync,
    ) -> Result<Vec<T>, GenError> {
        let next = AtomicUsize::new(0);
        let work = || -> Result<Vec<(usize, T)>, GenError> {
            let state = init()?;
            let mut done = Vec::new();
            loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                if i >= n {
                    return Ok(done);
                }
                done.push((i, job(&state, i)));
            }
        };
        let threads = std::thread::available_parallelism()
            .map_or(1, |p| p.get())
            .min(n)
            .max(1);
        let results: Vec<Result<Vec<(usize, T)>, GenError>> = std::thread::scope(|scope| {
            let handles: Vec<_> = (0..threads)
                .map(|_| {
                    std::thread::Builder::new()
                        .name(self.name.into())
                        .stack_size(self.stack_bytes)
                        .spawn_scoped(scope, work)
                })
                .collect();
            handles
                .into_iter()
                .map(|h| match h {
                    Ok(h) => h
                        .join()
                        .map_err(|_| {
                            GenError::Internal(format!("an {} thread panicked", self.what))
                        })
                        .and_then(|done| done),
                    Err(e) => Err(GenError::io(format!("starting an {} thread", self.what), e)),
                })
                .collect()
        });
        let mut slots: Vec<Option<T>> = (0..n).map(|_| None).collect();
        for r in results {
            for (i, t) in r? {
                slots[i] = Some(t);
            }
        }
        slots
            .into_iter()
            .map(|s| s.ok_or_else(|| GenError::Internal(format!("an {} job was lost", self.what))))
            .collect()
    }

    /// [`Self::map_with`] without per-thread state.
    pub fn map<T: Send>(
        self,
        n: usize,
        job: impl Fn(usize) -> T + Sync,
    ) -> Result<Vec<T>, GenError> {
        self.map_with(n, || Ok(()), |(), i| job(i))
    }
}
