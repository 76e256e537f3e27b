//! Regeneration: derivations folder → all generated files in memory → checked against, or
//! swapped into, the output folder. Nothing is written unless everything generated.

use crate::emit::{self, InstanceReport, SourceInfo};
use crate::error::{GenError, SourceFile};
use crate::lang::{instantiate_system, Instance, Program};
use crate::workers::Workers;
use sha2::{Digest, Sha256};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Every generated file (path relative to the output folder → contents) and what it costs.
pub struct Generated {
    pub files: BTreeMap<String, String>,
    pub reports: Vec<InstanceReport>,
}

/// Reads the `*.rs` files of `dir` in name order.
pub fn read_derivations(dir: &Path) -> Result<Vec<SourceFile>, GenError> {
    let entries = std::fs::read_dir(dir)
        .map_err(|e| GenError::io(format!("reading {}", dir.display()), e))?;
    let mut paths: Vec<PathBuf> = Vec::new();
    for entry in entries {
        let entry = entry.map_err(|e| GenError::io(format!("reading {}", dir.display()), e))?;
        let p = entry.path();
        if p.extension().is_some_and(|x| x == "rs") && p.is_file() {
            paths.push(p);
        }
    }
    paths.sort();
    let shown = dir.file_name().map_or_else(
        || dir.display().to_string(),
        |n| n.to_string_lossy().into_owned(),
    );
    paths
        .into_iter()
        .map(|p| {
            let text = std::fs::read_to_string(&p)
                .map_err(|e| GenError::io(format!("reading {}", p.display()), e))?;
            let name = p
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default();
            Ok(SourceFile::new(format!("{shown}/{name}"), text))
        })
        .collect()
}

fn sha256_hex(text: &str) -> String {
    let digest = Sha256::digest(text.as_bytes());
    digest.iter().map(|b| format!("{b:02x}")).collect()
}

/// Stack for the generator's thread: parsing, elaboration and dropping syn trees recurse on
/// the nesting of the input (bounded by the limits in `lang`).
const STACK_BYTES: usize = 512 << 20;

/// Generates everything from derivation sources, in memory, on a thread with a large stack; a
/// bug that panics is reported as an error, never passed on.
pub fn generate(sources: Vec<SourceFile>) -> Result<Generated, GenError> {
    let worker = std::thread::Builder::new()
        .name("slung-codegen".into())
        .stack_size(STACK_BYTES)
        .spawn(move || generate_here(sources))
        .map_err(|e| GenError::io("starting the generator thread", e))?;
    match worker.join() {
        Ok(result) => result,
        Err(panic) => {
            let what = panic
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown".into());
            Err(GenError::Internal(what))
        }
    }
}

fn generate_here(sources: Vec<SourceFile>) -> Result<Generated, GenError> {
    let prog = Program::parse(sources.clone())?;
    let mut instances = instantiate_in_parallel(&prog, &sources)?;
    let switches: Vec<Vec<crate::graph::Id>> = instances
        .iter_mut()
        .map(|inst| {
            let roots: Vec<_> = inst
                .outputs
                .iter()
                .flat_map(|o| o.value.c.iter().copied())
                .collect();
            emit::switches::surfaces(&mut inst.graph, &roots)
        })
        .collect();
    let mut bodies: Vec<Option<emit::bodies::InstanceBodies>> =
        emit::bodies::emit_all(&instances, &switches)?
            .into_iter()
            .map(Some)
            .collect();
    let mut by_system: BTreeMap<String, Vec<usize>> = BTreeMap::new();
    for (i, inst) in instances.iter().enumerate() {
        by_system.entry(inst.system.clone()).or_default().push(i);
    }
    let mut files = BTreeMap::new();
    let mut reports = Vec::new();
    for (system, idx) in &by_system {
        let mut used: Vec<usize> = idx
            .iter()
            .flat_map(|&i| instances[i].files.iter().copied())
            .collect();
        used.sort_unstable();
        used.dedup();
        let infos: Vec<SourceInfo> = used
            .iter()
            .map(|&f| SourceInfo {
                path: prog.files[f].path.clone(),
                hash: sha256_hex(&prog.files[f].text),
            })
            .collect();
        let group: Vec<&crate::lang::Instance> = idx.iter().map(|&i| &instances[i]).collect();
        let first = &instances[idx[0]];
        let shared = emit::shared_layout(&group);
        if first.has_verification() && shared.is_none() {
            return Err(GenError::Internal(format!(
                "`{system}` has #[verification] outputs but no layout shared by its instances"
            )));
        }
        let feature = prog
            .systems
            .iter()
            .find(|s| &s.name == system)
            .and_then(|s| s.feature.as_deref());
        let declaration = first
            .has_verification()
            .then(|| emit::verification::declaration(system, feature));
        let shared = shared.map(|s| quote::quote!(#s #declaration));
        let modules = idx
            .iter()
            .map(|&i| {
                let b = bodies[i]
                    .take()
                    .ok_or_else(|| GenError::Internal("an instance in two systems".into()))?;
                Ok(emit::instance_module(
                    &instances[i],
                    shared.is_some(),
                    &switches[i],
                    b,
                ))
            })
            .collect::<Result<Vec<_>, GenError>>()?;
        let counts: Vec<usize> = idx.iter().map(|&i| switches[i].len()).collect();
        let (registry, full_dispatch) = emit::registry::system_registry(
            system,
            &system_aliases(&prog, system),
            &group,
            shared.is_some(),
            &counts,
        );
        if first.has_verification() {
            let text = emit::verification_file(
                system,
                &infos,
                &emit::verification::types(first),
                full_dispatch.as_ref(),
                &modules,
            )?;
            files.insert(emit::verification::file_name(system), text);
        }
        let text = emit::system_file(
            system,
            (&first.doc, first.f32),
            &infos,
            shared.as_ref(),
            &registry,
            &modules,
        )?;
        files.insert(format!("{system}.rs"), text);
        reports.extend(modules.into_iter().map(|m| m.report));
    }
    let registry = emit::registry::registry(&aliases(&prog), &breakpoints(&instances));
    files.insert("registry.rs".to_string(), emit::registry_file(&registry)?);
    let modules: Vec<(String, Option<String>)> = by_system
        .keys()
        .map(|name| {
            let feature = prog
                .systems
                .iter()
                .find(|s| &s.name == name)
                .and_then(|s| s.feature.clone());
            (name.clone(), feature)
        })
        .collect();
    files.insert("lib.rs".to_string(), emit::lib_file(&modules)?);
    Ok(Generated { files, reports })
}

/// The breakpoints of every piecewise function any output uses, sorted by function and
/// argument.
fn breakpoints(instances: &[crate::lang::Instance]) -> Vec<emit::registry::Breakpoints> {
    let mut all: BTreeMap<(String, String), Vec<f64>> = BTreeMap::new();
    for o in instances.iter().flat_map(|i| &i.outputs) {
        for (func, points) in &o.continuity.breakpoints {
            for (arg, at) in points {
                all.entry((func.clone(), arg.clone()))
                    .or_default()
                    .push(*at);
            }
        }
    }
    all.into_iter()
        .map(|((func, arg), mut at)| {
            at.sort_by(f64::total_cmp);
            at.dedup();
            emit::registry::Breakpoints { func, arg, at }
        })
        .collect()
}

/// The aliases a system declares, in order.
fn system_aliases(prog: &Program, system: &str) -> Vec<String> {
    prog.systems
        .iter()
        .filter(|s| s.name == system)
        .flat_map(|s| s.aliases.iter().map(|(a, _)| a.clone()))
        .collect()
}

/// Every alias of every system with the union of its modules, in the order first declared.
fn aliases(prog: &Program) -> Vec<emit::registry::Alias> {
    let mut out: Vec<emit::registry::Alias> = Vec::new();
    for sys in &prog.systems {
        for (alias, modules) in &sys.aliases {
            let pos = match out.iter().position(|a| &a.name == alias) {
                Some(p) => p,
                None => {
                    out.push(emit::registry::Alias {
                        name: alias.clone(),
                        modules: Vec::new(),
                    });
                    out.len() - 1
                }
            };
            for (m, _) in modules {
                if !out[pos].modules.iter().any(|(n, _)| n == m) {
                    let doc = prog.module_docs.get(m).cloned().unwrap_or_default();
                    out[pos].modules.push((m.clone(), doc));
                }
            }
        }
    }
    out
}

/// One system's instances, or why it has none.
type Elaborated = Result<Vec<Instance>, GenError>;

/// Every system's instances, in declaration order, elaborated on up to one thread per core.
/// Systems are independent, but the parsed program holds syntax trees that cannot cross
/// threads, so each worker parses the sources again (a few ms) and takes the next system from
/// a shared counter. The first error in declaration order wins, as in a sequential run.
fn instantiate_in_parallel(
    prog: &Program,
    sources: &[SourceFile],
) -> Result<Vec<Instance>, GenError> {
    let elaborators = Workers {
        name: "slung-elaborate",
        what: "elaboration",
        stack_bytes: STACK_BYTES,
    };
    let slots: Vec<Elaborated> = elaborators.map_with(
        prog.systems.len(),
        || Program::parse(sources.to_vec()),
        instantiate_system,
    )?;
    let mut out = Vec::new();
    for r in slots {
        out.extend(r?);
    }
    Ok(out)
}

/// Generates from a derivations folder.
pub fn generate_dir(dir: &Path) -> Result<Generated, GenError> {
    generate(read_derivations(dir)?)
}

/// Files of `out` that differ from `gen`: changed, missing, or not generated any more.
pub fn stale_files(out: &Path, gen: &Generated) -> Vec<String> {
    let mut stale = Vec::new();
    for (name, text) in &gen.files {
        match std::fs::read_to_string(out.join(name)) {
            Ok(old) if old == *text => {}
            _ => stale.push(name.clone()),
        }
    }
    if let Ok(entries) = std::fs::read_dir(out) {
        let mut extra: Vec<String> = entries
            .filter_map(Result::ok)
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .filter(|n| n.ends_with(".rs") && !gen.files.contains_key(n))
            .collect();
        extra.sort();
        stale.extend(extra);
    }
    stale
}

/// Hook for tests: fail after writing this many files of the temporary tree.
pub type FailAfter = Option<usize>;

/// Writes `gen` into `out` through a temporary sibling folder that replaces `out` at the end,
/// so a failure at any point leaves `out` as it was.
pub fn write_atomically(
    out: &Path,
    gen: &Generated,
    fail_after: FailAfter,
) -> Result<(), GenError> {
    let parent = out
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    std::fs::create_dir_all(parent)
        .map_err(|e| GenError::io(format!("creating {}", parent.display()), e))?;
    let base = out
        .file_name()
        .map_or_else(|| "src".into(), |n| n.to_string_lossy().into_owned());
    let tmp = parent.join(format!(".{base}.regen-{}", std::process::id()));
    let old = parent.join(format!(".{base}.old-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&tmp);
    let result = (|| {
        std::fs::create_dir_all(&tmp)
            .map_err(|e| GenError::io(format!("creating {}", tmp.display()), e))?;
        for (i, (name, text)) in gen.files.iter().enumerate() {
            if fail_after == Some(i) {
                return Err(GenError::io(
                    "injected failure",
                    std::io::Error::other("injected failure while writing"),
                ));
            }
            std::fs::write(tmp.join(name), text)
                .map_err(|e| GenError::io(format!("writing {name}"), e))?;
        }
        if out.exists() {
            std::fs::rename(out, &old)
                .map_err(|e| GenError::io(format!("moving {} aside", out.display()), e))?;
        }
        if let Err(e) = std::fs::rename(&tmp, out) {
            let _ = std::fs::rename(&old, out);
            return Err(GenError::io(format!("replacing {}", out.display()), e));
        }
        let _ = std::fs::remove_dir_all(&old);
        Ok(())
    })();
    if result.is_err() {
        let _ = std::fs::remove_dir_all(&tmp);
    }
    result
}
