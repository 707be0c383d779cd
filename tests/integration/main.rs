//! Cross-crate integration tests: one binary, a module per behaviour.

mod blocked_matches_in_core;
mod bound;
mod common;
mod conformance;
mod determinism;
mod engine;
mod faults;
mod live;
mod prediction;
mod scale;
mod tracer_alone;
mod wgpu_image;
mod white_furnace;
