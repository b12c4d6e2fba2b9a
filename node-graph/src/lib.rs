//! Interaxial node graph: typed nodes, TOML pipeline files, a demand-driven runner.
#![forbid(unsafe_code)]
