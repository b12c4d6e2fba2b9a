//! How the four stages scale: a 4K frame (3840×2160) against an HD one (1920×1080), and 1
//! thread against 2, side by side in one run.
//!
//! `cargo bench --bench scaling [-- --repeat N --rounds R]` runs the four stages (backward
//! maps, synthesis, confidence, in-place diffusion: a frame of a sequence, [`Frame`]) on the
//! synthetic scene at alpha = 0.5 from its exact disparities, in rayon pools of 1 and 2
//! threads built here. The four cases alternate round by round; each time is the median of N
//! runs (default 7), then the median over R rounds (default 3), as wall time and CPU time of
//! all threads. It prints a table and the two ratios with their targets (4K/HD at most 4.4×,
//! 1 thread / 2 threads at least 1.8×).

#[path = "support/timing.rs"]
mod timing;

use interaxial_core::backward_map::BackwardMapParams;
use interaxial_core::frame::{Frame, FrameParams};
use interaxial_core::scene::SyntheticScene;
use interaxial_core::{Image, Plane};
use timing::{median_ms, median_of_rounds};

const SIZES: [(&str, usize, usize); 2] = [("HD", 1920, 1080), ("4K", 3840, 2160)];
const THREADS: [usize; 2] = [1, 2];

/// A frame's inputs and the planes of the previous frame.
struct Case {
    left: Image,
    right: Image,
    disparity_left: Plane,
    disparity_right: Plane,
    frame: Frame,
}

impl Case {
    fn new(width: usize, height: usize) -> Self {
        let scene = SyntheticScene::new(width, height).expect("synthetic scene");
        let mut case = Self {
            left: scene.left(),
            right: scene.right(),
            disparity_left: scene.disparity_left(),
            disparity_right: scene.disparity_right(),
            frame: Frame::new(),
        };
        case.run();
        case
    }

    fn run(&mut self) {
        let params = FrameParams {
            maps: BackwardMapParams { alpha: 0.5, ..BackwardMapParams::DEFAULT },
            ..FrameParams::default()
        };
        let Self { left, right, disparity_left, disparity_right, frame } = self;
        frame.run(left, right, disparity_left, disparity_right, &params).expect("four stages");
    }
}

fn parse_args() -> (usize, usize) {
    let (mut repeat, mut rounds) = (7, 3);
    let mut args = std::env::args().skip(1);
    while let Some(arg) = args.next() {
        let mut number =
            |what: &str| args.next().and_then(|n| n.parse().ok()).unwrap_or_else(|| panic!("{what} N"));
        match arg.as_str() {
            "--repeat" => repeat = number("--repeat"),
            "--rounds" => rounds = number("--rounds"),
            _ => {}
        }
    }
    (repeat, rounds)
}

fn main() {
    let (repeat, rounds) = parse_args();
    let pools: Vec<rayon::ThreadPool> = THREADS
        .iter()
        .map(|&threads| rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("a pool"))
        .collect();
    let mut cases: Vec<Case> = SIZES.iter().map(|&(_, width, height)| Case::new(width, height)).collect();
    // times[size][threads]: one (wall, CPU) pair per round.
    let mut times = vec![vec![Vec::new(); THREADS.len()]; SIZES.len()];
    for _ in 0..rounds {
        for (case, size_times) in cases.iter_mut().zip(&mut times) {
            for (pool, round_times) in pools.iter().zip(size_times.iter_mut()) {
                round_times.push(pool.install(|| median_ms(repeat, || case.run())));
            }
        }
    }
    let medians: Vec<Vec<(f64, f64)>> =
        times.iter().map(|size| size.iter().map(|rounds| median_of_rounds(rounds)).collect()).collect();
    println!("four stages, a frame of a sequence ({repeat} runs, median of {rounds} rounds)\n");
    println!("| frame | threads | wall | CPU |");
    println!("|---|---:|---:|---:|");
    for ((name, _, _), size) in SIZES.iter().zip(&medians) {
        for (threads, (wall, cpu)) in THREADS.iter().zip(size) {
            println!("| {name} | {threads} | {wall:.1} ms | {cpu:.1} ms |");
        }
    }
    println!("\n| ratio | wall | CPU | target |");
    println!("|---|---:|---:|---|");
    for (t, threads) in THREADS.iter().enumerate() {
        let (hd, uhd) = (medians[0][t], medians[1][t]);
        println!(
            "| 4K / HD, {threads} thread(s) | {:.2} | {:.2} | at most 4.4 |",
            uhd.0 / hd.0,
            uhd.1 / hd.1
        );
    }
    for ((name, _, _), size) in SIZES.iter().zip(&medians) {
        println!(
            "| 1 thread / 2 threads, {name} | {:.2} | {:.2} | at least 1.8 (wall) |",
            size[0].0 / size[1].0,
            size[0].1 / size[1].1
        );
    }
}
