//! The integration tests, in one binary so that libmujoco is linked once:
//! each module tests one part of the crate against real physics. The
//! allocation tests (tests/no_alloc.rs) stay apart: they install their own
//! global allocator.

mod support;

mod adapt_fuzz;
mod arena;
mod batch;
mod cache;
#[cfg(feature = "cli")]
mod cli;
mod composites;
mod config;
mod control_loop;
mod custom_controller;
#[cfg(feature = "hdf5")]
mod dataset;
mod episodes;
mod errors;
mod gather;
mod golden_gripper;
mod golden_joint;
mod golden_stack;
mod golden_wbik;
mod joint_position_torque;
mod joint_velocity;
mod mobile_base;
mod observation;
mod osc;
mod properties;
mod readers_fuzz;
mod render;
mod render_groups;
mod rl_loop;
#[cfg(all(feature = "hdf5", feature = "cli"))]
mod robomimic;
mod robosuite_golden;
mod sim;
mod sim_views;
mod snapshot;
