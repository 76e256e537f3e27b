//! The integration tests of the `slung` crate (the command line and the generated chains), one
//! module per file of this folder, in one test binary: the generated crate, the simulator and
//! the command line's dependencies are linked once instead of once per file (`autotests =
//! false` in Cargo.toml). Run one file's tests with `cargo test -p slung --test slung <file>::`.

mod bench_cli;
mod command_entry;
mod eval_cli;
mod generated_laws;
mod load_adaptive;
mod load_quadrotor;
mod load_team;
mod new_shaping_set;
mod regen_cli;
mod sigma_edit_loop;
mod sim_cli;
mod sim_files_unchanged;
mod sizing_cli;
mod smoothness;
mod sweep_cli;
mod team_sim_cli;
