//! `interaxial`: the command-line tool.
fn main() {
    println!("interaxial");
}
