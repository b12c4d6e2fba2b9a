//! Unit tests of the diffusion schemes.
