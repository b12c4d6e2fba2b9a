//! Benchmarks of each stage and the whole pipeline on the synthetic HD scene.
fn main() {}
