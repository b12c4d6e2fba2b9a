//! What a render-farm task needs beyond the runner: its chunk of the frame range, the frames
//! an earlier attempt already finished, the files a killed attempt left staged, and the
//! thread count the farm booked.
//!
//! A task is `interaxial run GRAPH --chunk START-END [--skip-existing]`: the engine (Open Job
//! Description, OpenCue, a Kubernetes indexed Job) hands each task a sub-range, and a task
//! retried after a crash finishes its chunk with the same outputs.

use std::collections::HashSet;
use std::fmt;
use std::path::PathBuf;

use crate::frames::FrameRange;
use crate::nodes::write::staged_leftovers;
use crate::pipeline::Graph;
use crate::plan::Plan;

/// The frames of a task: those of the run's range (the file's `frames`, or `--frames`) that
/// are in `chunk`, in the range's order; `chunk` itself when the run has no range.
pub fn chunk_frames(range: Option<&FrameRange>, chunk: &FrameRange) -> Result<FrameRange, String> {
    let Some(range) = range else { return Ok(chunk.clone()) };
    let wanted: HashSet<i64> = chunk.frames().iter().copied().collect();
    let frames = range.filtered(|frame| wanted.contains(&frame));
    if frames.frames().is_empty() {
        return Err(format!("chunk `{chunk}` has no frame in the run's range `{range}`"));
    }
    Ok(frames)
}

/// The files the nodes of `plan` write on `frame`.
pub fn frame_outputs(graph: &Graph, plan: &Plan, frame: Option<i64>) -> Vec<PathBuf> {
    graph
        .nodes
        .iter()
        .enumerate()
        .filter(|(index, _)| plan.is_active(*index))
        .flat_map(|(_, node)| node.kind.output_files(&node.params, frame, &graph.base_dir))
        .collect()
}

/// Whether every file `frame` writes exists. Outputs appear only complete (they are renamed
/// into place), so an existing one is finished. A frame that writes no file is never finished.
pub fn is_finished(graph: &Graph, plan: &Plan, frame: Option<i64>) -> bool {
    let outputs = frame_outputs(graph, plan, frame);
    !outputs.is_empty() && outputs.iter().all(|path| path.is_file())
}

/// Removes the temporary files that killed runs left beside the outputs of `frames`, and
/// returns them. (A run that is stopped cleanly removes its own; a killed one cannot.)
pub fn remove_leftovers(graph: &Graph, plan: &Plan, frames: &[Option<i64>]) -> Vec<PathBuf> {
    let mut removed = Vec::new();
    for &frame in frames {
        for output in frame_outputs(graph, plan, frame) {
            for leftover in staged_leftovers(&output) {
                if std::fs::remove_file(&leftover).is_ok() {
                    removed.push(leftover);
                }
            }
        }
    }
    removed
}

/// The environment variables that set the thread count, in order of precedence: rayon's own,
/// then OpenCue's booking.
pub const THREAD_VARIABLES: [&str; 2] = ["RAYON_NUM_THREADS", "CUE_THREADS"];

/// Where a task's thread count came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ThreadSource {
    /// `--threads N` with N > 0.
    Option,
    /// The pipeline file's `threads`.
    PipelineFile,
    /// One of [`THREAD_VARIABLES`].
    Variable(&'static str),
    /// None of those: one thread per core the process may use.
    Cores,
}

impl fmt::Display for ThreadSource {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ThreadSource::Option => f.write_str("--threads"),
            ThreadSource::PipelineFile => f.write_str("pipeline file"),
            ThreadSource::Variable(name) => f.write_str(name),
            ThreadSource::Cores => f.write_str("cores"),
        }
    }
}

/// The thread count: `--threads N` (N > 0); else, unless `--threads 0` asked for the
/// automatic choice, the pipeline file's `threads` (> 0); else the first of
/// [`THREAD_VARIABLES`] that is set and not 0; else 0, one per core. `variable` reads the
/// environment (a parameter, so tests need not change the process's environment).
pub fn resolve_threads(
    option: Option<usize>,
    file: Option<usize>,
    variable: impl Fn(&str) -> Option<String>,
) -> Result<(usize, ThreadSource), String> {
    match option {
        Some(threads) if threads > 0 => return Ok((threads, ThreadSource::Option)),
        Some(_) => {}
        None => {
            if let Some(threads) = file.filter(|&threads| threads > 0) {
                return Ok((threads, ThreadSource::PipelineFile));
            }
        }
    }
    for name in THREAD_VARIABLES {
        let Some(text) = variable(name).filter(|text| !text.trim().is_empty()) else { continue };
        let threads: usize = text
            .trim()
            .parse()
            .map_err(|_| format!("environment variable {name} = `{text}` is not a thread count"))?;
        if threads > 0 {
            return Ok((threads, ThreadSource::Variable(name)));
        }
    }
    Ok((0, ThreadSource::Cores))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn range(text: &str) -> FrameRange {
        FrameRange::parse(text).unwrap()
    }

    #[test]
    fn a_chunk_is_the_part_of_the_range_it_covers() {
        assert_eq!(
            chunk_frames(Some(&range("1-100")), &range("11-20")).unwrap().frames(),
            range("11-20").frames()
        );
        let stepped = chunk_frames(Some(&range("1-10x2")), &range("4-8")).unwrap();
        assert_eq!(stepped.frames(), &[5, 7]);
        assert_eq!(chunk_frames(Some(&range("1-6")), &range("5-9")).unwrap().frames(), &[5, 6]);
        assert_eq!(chunk_frames(None, &range("3-4")).unwrap().frames(), &[3, 4]);
        let outside = chunk_frames(Some(&range("1-6")), &range("7-9")).unwrap_err();
        assert!(outside.contains("`7-9`") && outside.contains("`1-6`"), "{outside}");
    }

    #[test]
    fn threads_come_from_the_option_the_file_then_the_environment() {
        let env = |pairs: &'static [(&'static str, &'static str)]| {
            move |name: &str| pairs.iter().find(|(key, _)| *key == name).map(|(_, value)| value.to_string())
        };
        let both = env(&[("RAYON_NUM_THREADS", "3"), ("CUE_THREADS", "8")]);
        assert_eq!(resolve_threads(Some(2), Some(5), both), Ok((2, ThreadSource::Option)));
        assert_eq!(resolve_threads(None, Some(5), both), Ok((5, ThreadSource::PipelineFile)));
        assert_eq!(
            resolve_threads(Some(0), Some(5), both),
            Ok((3, ThreadSource::Variable("RAYON_NUM_THREADS")))
        );
        let cue = env(&[("RAYON_NUM_THREADS", "0"), ("CUE_THREADS", "8")]);
        assert_eq!(resolve_threads(None, None, cue), Ok((8, ThreadSource::Variable("CUE_THREADS"))));
        assert_eq!(resolve_threads(None, Some(0), env(&[])), Ok((0, ThreadSource::Cores)));
        let bad = resolve_threads(None, None, env(&[("CUE_THREADS", "four")])).unwrap_err();
        assert!(bad.contains("CUE_THREADS") && bad.contains("four"), "{bad}");
    }
}
