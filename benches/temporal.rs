//! The cost of temporal mode: a frame of an HD shot (1920×1080) with the temporal filter on
//! against `--temporal off`, side by side in one run.
//!
//! `cargo bench --bench temporal [-- --frames K --rounds R]` runs frames 1 to K (default 4)
//! of the moving synthetic scene (`SceneSequence`) at alpha = 0.5 from its exact disparities,
//! as a shot runs them. Off: the four stages (backward maps, synthesis, confidence, in-place
//! diffusion into the previous frame's planes, [`Frame`]). On: the same, then the
//! [`ViewFilter`], which derives the new view's motion in its own pass
//! ([`ViewMotion::Derived`], from the given motion of both input views, as a plate's motion
//! layers carry it). Frame 1 of each round is untimed (it primes the filter's past); frames 2
//! to K are each timed, the two modes alternating frame by frame, over R rounds (default 3).
//! It prints the median wall and CPU time of a frame in each mode and their ratio, with its
//! target (at most 1.5×), and apart, the time of [`view_motion`], the same motion computed
//! whole (what `synth --frames` pays in both modes for its warping error).

#[path = "support/timing.rs"]
mod timing;

use interaxial_core::backward_map::BackwardMapParams;
use interaxial_core::frame::{Frame, FrameParams};
use interaxial_core::motion::Motion;
use interaxial_core::scene::sequence::SceneSequence;
use interaxial_core::temporal::{InputMotion, ViewFilter, ViewFilterParams, ViewMotion, view_motion};
use interaxial_core::{Image, Plane};
use std::hint::black_box;

use timing::{count_arg, median_ms, median_of_rounds};

const WIDTH: usize = 1920;
const HEIGHT: usize = 1080;
const ALPHA: f32 = 0.5;

/// One frame of the shot: its views, exact disparities and the given motion of both views.
struct ShotFrame {
    left: Image,
    right: Image,
    disparity_left: Plane,
    disparity_right: Plane,
    motion_left: Motion,
    motion_right: Motion,
}

impl ShotFrame {
    fn new(shot: &SceneSequence, t: i64) -> Self {
        let scene = shot.frame(t).expect("a frame of the shot");
        Self {
            left: scene.left(),
            right: scene.right(),
            disparity_left: scene.disparity_left(),
            disparity_right: scene.disparity_right(),
            motion_left: shot.motion(t, 0.0).expect("left motion"),
            motion_right: shot.motion(t, 1.0).expect("right motion"),
        }
    }
}

/// A shot's chain: the previous frame's planes and, in temporal mode, the filter's past.
struct Chain {
    frame: Frame,
    filter: Option<ViewFilter>,
}

impl Chain {
    fn new(temporal: bool) -> Self {
        let filter = temporal.then(|| ViewFilter::new(ViewFilterParams::DEFAULT).expect("default filter"));
        Self { frame: Frame::new(), filter }
    }

    /// The four stages on `input` and, when temporal, the filter along the new view's motion
    /// (none on the shot's first frame); the (wall, CPU) time of each phase: four stages,
    /// `ViewFilter` (zero when off), and apart, `view_motion` (zero when off). Off, the new
    /// view stays in the frame's planes.
    fn step(&mut self, input: &ShotFrame, first: bool) -> [(f64, f64); 3] {
        let params = FrameParams {
            maps: BackwardMapParams { alpha: ALPHA, ..BackwardMapParams::DEFAULT },
            ..FrameParams::default()
        };
        let (d_l, d_r) = (&input.disparity_left, &input.disparity_right);
        let (left, right) = (&input.left, &input.right);
        let stages =
            median_ms(1, || drop(self.frame.run(left, right, d_l, d_r, &params).expect("four stages")));
        let Some(filter) = &mut self.filter else { return [stages, (0.0, 0.0), (0.0, 0.0)] };
        let (left, right) = (&input.motion_left, &input.motion_right);
        let motions = InputMotion { left, right, disparity_left: d_l, disparity_right: d_r };
        let maps = &self.frame.maps;
        let filter_time = median_ms(1, || {
            let motion = (!first).then_some(ViewMotion::Derived(maps, motions));
            black_box(filter.filter(self.frame.view(), motion).expect("temporal filter"));
        });
        let whole_motion = median_ms(1, || drop(black_box(view_motion(maps, motions).expect("motion"))));
        [stages, filter_time, whole_motion]
    }
}

fn main() {
    let (frames, rounds) = (count_arg("--frames", 4).max(2), count_arg("--rounds", 3));
    let shot = SceneSequence::new(WIDTH, HEIGHT).expect("HD shot");
    let inputs: Vec<ShotFrame> = (1..=frames as i64).map(|t| ShotFrame::new(&shot, t)).collect();
    // times[mode][phase]: one (wall, CPU) pair per timed frame; off, then on. Phases: four
    // stages, ViewFilter, view_motion (apart), the frame (stages and filter).
    let mut times: [[Vec<(f64, f64)>; 4]; 2] = Default::default();
    for _ in 0..rounds {
        let mut chains = [Chain::new(false), Chain::new(true)];
        for chain in &mut chains {
            chain.step(&inputs[0], true);
        }
        for input in &inputs[1..] {
            for (chain, mode_times) in chains.iter_mut().zip(&mut times) {
                let [stages, filter, whole_motion] = chain.step(input, false);
                let frame = (stages.0 + filter.0, stages.1 + filter.1);
                for (phase_times, time) in mode_times.iter_mut().zip([stages, filter, whole_motion, frame]) {
                    phase_times.push(time);
                }
            }
        }
    }
    let samples = times[0][0].len();
    let [off, on] = times.map(|mode_times| mode_times.map(|phase_times| median_of_rounds(&phase_times)));
    println!("a frame of an HD shot, alpha {ALPHA}, exact disparities (median of {samples} frames)\n");
    println!("| temporal | phase | wall | CPU |");
    println!("|---|---|---:|---:|");
    let rows = [
        ("off", "four stages", off[0]),
        ("on", "four stages", on[0]),
        ("on", "ViewFilter (motion derived in its pass)", on[1]),
        ("off", "frame", off[3]),
        ("on", "frame", on[3]),
        ("(apart)", "view_motion, the motion whole", on[2]),
    ];
    for (mode, phase, (wall, cpu)) in rows {
        println!("| {mode} | {phase} | {wall:.1} ms | {cpu:.1} ms |");
    }
    println!("\n| ratio | wall | CPU | target |");
    println!("|---|---:|---:|---|");
    println!("| on / off, a frame | {:.2} | {:.2} | at most 1.5 |", on[3].0 / off[3].0, on[3].1 / off[3].1);
}
