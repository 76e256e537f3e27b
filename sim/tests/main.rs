//! The integration tests of slung-sim, one module per file of this folder, in one test
//! binary: the crate and its dependencies are linked once, and the generic code the
//! tests share is compiled once, instead of once per file (`autotests = false` in
//! Cargo.toml). Run one file's tests with `cargo test -p slung-sim --test sim <file>::`.

mod common;
mod experiment_config;
mod experiment_estimation;
mod experiment_guarantees;
mod experiment_team;
mod experiment_validation;
mod experiment_waypoints;
mod load_quadrotor_acceptance;
mod rotorcraft;
mod sim_adaptive;
mod sim_closed_loop;
mod sim_drag;
mod sim_ode;
mod sim_plants;
mod sim_sweep;
mod sim_team;
mod sim_trajectory;
mod sim_waypoints;
mod sim_wind;
mod sweep_random;
