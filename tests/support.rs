//! Helpers shared by the end-to-end tests.

use std::path::PathBuf;

/// The shared real-data folder (`../shared/data` beside the workspace), or
/// `INTERAXIAL_SHARED_DATA` when set. Panics with a clear message when it is missing:
/// the real-data tests are part of the suite, not optional.
#[allow(dead_code)]
pub fn shared_data() -> PathBuf {
    let dir = std::env::var_os("INTERAXIAL_SHARED_DATA")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/data"));
    assert!(dir.is_dir(), "shared test data not found at {} (set INTERAXIAL_SHARED_DATA)", dir.display());
    dir
}

/// Peak resident memory (kB, `VmHWM`) of a process, while it runs; `None` once it is gone.
fn peak_memory_kb(pid: u32) -> Option<u64> {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    let line = status.lines().find(|line| line.starts_with("VmHWM:"))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

/// Waits for `child`, polling its peak resident memory (Linux) every 5 ms; returns its exit
/// status and the largest peak read (kB, 0 if none could be read).
#[allow(dead_code)]
pub fn wait_with_peak_memory(child: &mut std::process::Child) -> (std::process::ExitStatus, u64) {
    let mut peak = 0;
    loop {
        peak = peak.max(peak_memory_kb(child.id()).unwrap_or(0));
        if let Some(status) = child.try_wait().unwrap() {
            return (status, peak);
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
}

/// Runs `command` (its output discarded, its errors kept) to its end and returns its peak
/// resident memory (kB, Linux); panics with its errors when it fails or no peak was read.
#[allow(dead_code)]
pub fn run_with_peak_memory(command: &mut std::process::Command) -> u64 {
    let mut child =
        command.stdout(std::process::Stdio::null()).stderr(std::process::Stdio::piped()).spawn().unwrap();
    let (status, peak_kb) = wait_with_peak_memory(&mut child);
    let stderr = std::io::read_to_string(child.stderr.take().unwrap()).unwrap();
    assert!(status.success() && peak_kb > 0, "{status}, peak {peak_kb} kB: {stderr}");
    peak_kb
}
