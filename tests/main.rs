//! End-to-end tests, all in one binary for fast linking.
//!
//! Tests that need the shared real data (`../shared/data` beside the checkout, or the folder
//! named by `INTERAXIAL_SHARED_DATA`) find it through [`support::shared_data`].

mod cli;
mod colour;
mod core_stages;
mod eval_figures;
mod examples;
mod exr_channels;
mod exr_cli;
mod exr_compositing;
mod extrapolation;
mod farm;
mod frame_offsets;
mod fuzz;
mod graph;
mod io_errors;
mod keyframes;
mod matcher;
mod matcher_identity;
mod matcher_quality;
mod numerics;
mod ofx_host;
mod ofx_plugin;
mod pan_shot;
mod quality;
mod retarget;
mod robustness;
mod run_memory;
mod signed_disparity;
mod support;
mod temporal;
mod warnings;
