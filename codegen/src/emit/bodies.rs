//! Every function body of every instance, emitted on up to one thread per core. Emitting the
//! bodies is most of the cost of regeneration after elaboration, and each body depends only on
//! its instance; the files' skeletons are built afterwards, in order, from the results.

use super::body::{self, Body, Float, Returns};
use super::command_groups;
use crate::error::GenError;
use crate::graph::Id;
use crate::lang::{CommandGroup, Instance};

/// The bodies of one instance's functions.
pub struct InstanceBodies {
    /// `eval` and `eval_f32`.
    pub eval: [Body; 2],
    /// Each command group's two functions, in the order of [`command_groups`].
    pub commands: Vec<[Body; 2]>,
    pub switches: Body,
}

#[derive(Clone, Copy)]
enum Job {
    Eval(Float),
    /// The index of the group in [`command_groups`].
    Command(usize, Float),
    Switches,
}

/// Stack of each emitting thread: emission recurses on the nesting of grouped selects.
const STACK_BYTES: usize = 512 << 20;

const FLOATS: [Float; 2] = [Float::F64, Float::F32];

/// The bodies of `instances`, whose switching functions are `switches`.
pub fn emit_all(
    instances: &[Instance],
    switches: &[Vec<Id>],
) -> Result<Vec<InstanceBodies>, GenError> {
    use std::sync::atomic::{AtomicUsize, Ordering};
    let groups: Vec<Vec<CommandGroup>> = instances.iter().map(command_groups).collect();
    let jobs: Vec<(usize, Job)> = groups
        .iter()
        .enumerate()
        .flat_map(|(i, g)| {
            let evals = FLOATS.map(Job::Eval);
            let commands = (0..g.len()).flat_map(|c| FLOATS.map(|f| Job::Command(c, f)));
            evals
                .into_iter()
                .chain(commands)
                .chain([Job::Switches])
                .map(move |j| (i, j))
        })
        .collect();
    let run = |(i, job): (usize, Job)| {
        let inst = &instances[i];
        match job {
            Job::Eval(f) => body::emit(inst, f),
            Job::Command(c, f) => body::emit_returning(inst, f, Returns::Command(&groups[i][c])),
            Job::Switches => body::emit_array(inst, Float::F64, &switches[i]),
        }
    };
    let next = AtomicUsize::new(0);
    let work = || {
        let mut done = Vec::new();
        loop {
            let k = next.fetch_add(1, Ordering::Relaxed);
            let Some(&job) = jobs.get(k) else {
                return done;
            };
            done.push((k, run(job)));
        }
    };
    let workers = std::thread::available_parallelism()
        .map_or(1, |p| p.get())
        .min(jobs.len())
        .max(1);
    let results: Vec<Result<Vec<(usize, Body)>, GenError>> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..workers)
            .map(|_| {
                std::thread::Builder::new()
                    .name("slung-emit".into())
                    .stack_size(STACK_BYTES)
                    .spawn_scoped(scope, work)
            })
            .collect();
        handles
            .into_iter()
            .map(|h| match h {
                Ok(h) => h
                    .join()
                    .map_err(|_| GenError::Internal("an emitting thread panicked".into())),
                Err(e) => Err(GenError::io("starting an emitting thread", e)),
            })
            .collect()
    });
    let mut slots: Vec<Option<Body>> = jobs.iter().map(|_| None).collect();
    for r in results {
        for (k, b) in r? {
            slots[k] = Some(b);
        }
    }
    let mut slots = slots.into_iter();
    let mut take = || {
        slots
            .next()
            .flatten()
            .ok_or_else(|| GenError::Internal("a body was not emitted".into()))
    };
    groups
        .iter()
        .map(|g| {
            let eval = [take()?, take()?];
            let commands = (0..g.len())
                .map(|_| Ok([take()?, take()?]))
                .collect::<Result<_, GenError>>()?;
            Ok(InstanceBodies {
                eval,
                commands,
                switches: take()?,
            })
        })
        .collect()
}
