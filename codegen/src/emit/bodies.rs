//! Every function body of every instance, emitted on up to one thread per core. Emitting the
//! bodies is most of the cost of regeneration after elaboration, and each body depends only on
//! its instance; the files' skeletons are built afterwards, in order, from the results.

use super::body::{self, Bodies, Body, Float, Returns};
use super::{command_fns, CommandFn};
use crate::error::GenError;
use crate::graph::Id;
use crate::lang::Instance;
use crate::workers::Workers;

/// The bodies of one instance's functions.
pub struct InstanceBodies {
    /// `eval` (and `eval_f32`), unless the system is `#[flight(commands)]`.
    pub eval: Option<Bodies>,
    /// The verification part's `eval` (every output), for a system with `#[verification]`
    /// outputs.
    pub verification: Option<Bodies>,
    /// Each command function's bodies, in the order of [`command_fns`].
    pub commands: Vec<Bodies>,
    pub switches: Body,
}

/// What one job emits.
enum Emitted {
    Output(Bodies),
    Switches(Body),
}

#[derive(Clone, Copy)]
enum Job {
    Eval,
    Verification,
    /// The index of the function in [`command_fns`].
    Command(usize),
    Switches,
}

/// The emitting threads: emission recurses on the nesting of grouped selects.
const EMITTERS: Workers = Workers {
    name: "slung-emit",
    what: "emitting",
    stack_bytes: 512 << 20,
};

/// The bodies of `instances`, whose switching functions are `switches`.
pub fn emit_all(
    instances: &[Instance],
    switches: &[Vec<Id>],
) -> Result<Vec<InstanceBodies>, GenError> {
    let groups: Vec<Vec<CommandFn>> = instances.iter().map(command_fns).collect();
    let jobs: Vec<(usize, Job)> = groups
        .iter()
        .enumerate()
        .flat_map(|(i, g)| {
            let inst = &instances[i];
            (inst.has_flight_eval().then_some(Job::Eval).into_iter())
                .chain(inst.has_verification().then_some(Job::Verification))
                .chain((0..g.len()).map(Job::Command))
                .chain([Job::Switches])
                .map(move |j| (i, j))
        })
        .collect();
    let run = |(i, job): (usize, Job)| -> Result<Emitted, GenError> {
        let inst = &instances[i];
        Ok(match job {
            Job::Eval => Emitted::Output(body::emit_returning(
                inst,
                Returns::Flight,
                inst.f32.eval(),
            )?),
            Job::Verification => {
                Emitted::Output(body::emit_returning(inst, Returns::All, inst.f32.eval())?)
            }
            Job::Command(c) => Emitted::Output(body::emit_returning(
                inst,
                Returns::Command(&groups[i][c]),
                inst.f32_group(&groups[i][c].group),
            )?),
            Job::Switches => Emitted::Switches(body::emit_array(inst, Float::F64, &switches[i])?),
        })
    };
    let emitted = EMITTERS.map(jobs.len(), |k| run(jobs[k]))?;
    let mut slots = emitted.into_iter();
    let mut take = || {
        slots
            .next()
            .unwrap_or_else(|| Err(GenError::Internal("a body was not emitted".into())))
    };
    let missing = || GenError::Internal("a body was not emitted in order".into());
    groups
        .iter()
        .zip(instances)
        .map(|(g, inst)| {
            let mut output = || match take()? {
                Emitted::Output(b) => Ok(b),
                Emitted::Switches(_) => Err(missing()),
            };
            let eval = match inst.has_flight_eval() {
                true => Some(output()?),
                false => None,
            };
            let verification = match inst.has_verification() {
                true => Some(output()?),
                false => None,
            };
            let commands = (0..g.len())
                .map(|_| output())
                .collect::<Result<_, GenError>>()?;
            let switches = match take()? {
                Emitted::Switches(b) => b,
                Emitted::Output(_) => return Err(missing()),
            };
            Ok(InstanceBodies {
                eval,
                verification,
                commands,
                switches,
            })
        })
        .collect()
}
