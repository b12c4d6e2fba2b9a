//! Wall and CPU time of repeated runs, shared by the benchmarks that print their own tables
//! (`exr_io`, `scaling`, `plugin_path`, `temporal`).

use std::time::Instant;

/// CPU nanoseconds used so far by all threads of this process (0 where the OS does not tell).
pub fn process_cpu_ns() -> u64 {
    let Ok(tasks) = std::fs::read_dir("/proc/self/task") else { return 0 };
    tasks
        .filter_map(|task| std::fs::read_to_string(task.ok()?.path().join("schedstat")).ok())
        .filter_map(|stat| stat.split_whitespace().next()?.parse::<u64>().ok())
        .sum()
}

/// Median wall and CPU time of `repeat` runs of `work`, in milliseconds.
#[allow(dead_code)]
pub fn median_ms(repeat: usize, mut work: impl FnMut()) -> (f64, f64) {
    let (mut wall, mut cpu): (Vec<f64>, Vec<f64>) = (0..repeat.max(1))
        .map(|_| {
            let (start, start_cpu) = (Instant::now(), process_cpu_ns());
            work();
            (start.elapsed().as_secs_f64() * 1e3, (process_cpu_ns() - start_cpu) as f64 / 1e6)
        })
        .unzip();
    wall.sort_by(f64::total_cmp);
    cpu.sort_by(f64::total_cmp);
    (wall[wall.len() / 2], cpu[cpu.len() / 2])
}

/// The median of each of `rounds` (wall, CPU) pairs, field by field.
pub fn median_of_rounds(rounds: &[(f64, f64)]) -> (f64, f64) {
    let median = |mut values: Vec<f64>| {
        values.sort_by(f64::total_cmp);
        values.get(values.len() / 2).copied().unwrap_or(f64::NAN)
    };
    (median(rounds.iter().map(|r| r.0).collect()), median(rounds.iter().map(|r| r.1).collect()))
}

/// The count after `name` on the command line (`--rounds 5`), or `default` without one.
/// Panics on a count that is not a number.
#[allow(dead_code)]
pub fn count_arg(name: &str, default: usize) -> usize {
    let args: Vec<String> = std::env::args().collect();
    match args.iter().position(|arg| arg == name) {
        Some(at) => args.get(at + 1).and_then(|n| n.parse().ok()).unwrap_or_else(|| panic!("{name} N")),
        None => default,
    }
}
