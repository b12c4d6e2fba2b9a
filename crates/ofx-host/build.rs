//! Compiles the C shim that implements the C-variadic suite entries (stable Rust cannot define
//! them), and records the target triple for the test-plugin builder.

fn main() {
    println!("cargo::rerun-if-changed=csrc/variadic.c");
    cc::Build::new()
        .file("csrc/variadic.c")
        .warnings(true)
        .extra_warnings(true)
        .compile("interaxial_ofx_variadic");
    let target = std::env::var("TARGET").unwrap_or_default();
    println!("cargo::rustc-env=INTERAXIAL_OFX_HOST_TARGET={target}");
}
