//! Prints what an EXR file holds as this crate sees it: windows, parts, views, and each
//! channel's view, base name and type. `cargo run -p interaxial-io --example exr_info -- FILE…`

use std::path::Path;

fn main() {
    let mut failed = false;
    for argument in std::env::args().skip(1) {
        let path = Path::new(&argument);
        match interaxial_io::ExrFile::read(path) {
            Ok(file) => {
                println!("{}", path.display());
                println!(
                    "  display window {}, {} part(s), compression {}",
                    file.display_window(),
                    file.part_count(),
                    file.compression()
                );
                println!("  views: {:?}", file.views());
                for channel in file.channels() {
                    println!(
                        "  part {} {:?} {:<22} view {:<8} base {:<14} {:?} data window {}",
                        channel.part,
                        file.part_name(channel.part).unwrap_or("-"),
                        channel.name,
                        channel.view.as_deref().unwrap_or("-"),
                        channel.base_name,
                        channel.sample_type,
                        channel.data_window
                    );
                }
            }
            Err(err) => {
                failed = true;
                eprintln!("{err}");
            }
        }
    }
    std::process::exit(i32::from(failed));
}
