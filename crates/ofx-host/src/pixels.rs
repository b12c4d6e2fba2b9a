//! The pixel conversion the plugin shares: [`interaxial_ofx_abi::pixels`], re-exported for the
//! host's users (depths, components, interleaving).

pub use interaxial_ofx_abi::pixels::*;
