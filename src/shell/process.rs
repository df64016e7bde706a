//! What the process costs: its CPU time and resident memory, and random bits from the OS.

use super::clock::mono_ns;

/// 64 random bits from the OS (a run's session); the time's nanoseconds if the OS has none.
pub fn random_u64() -> u64 {
    let mut b = [0u8; 8];
    match getrandom::fill(&mut b) {
        Ok(()) => u64::from_le_bytes(b),
        Err(_) => mono_ns() as u64 ^ 0x9E37_79B9_7F4A_7C15,
    }
}

/// The process's CPU time so far, user and system, s (getrusage).
pub fn process_cpu_s() -> f64 {
    let mut u = std::mem::MaybeUninit::<nix::libc::rusage>::zeroed();
    // SAFETY: getrusage writes a whole rusage into the buffer it is given, which lives here.
    let r = unsafe { nix::libc::getrusage(nix::libc::RUSAGE_SELF, u.as_mut_ptr()) };
    if r != 0 {
        return 0.0;
    }
    // SAFETY: initialised by the successful call above (and zeroed before it).
    let u = unsafe { u.assume_init() };
    let s = |t: nix::libc::timeval| t.tv_sec as f64 + t.tv_usec as f64 / 1e6;
    s(u.ru_utime) + s(u.ru_stime)
}

/// The process's resident memory, kB (Linux's /proc/self/statm; 0 where there is none).
pub fn process_rss_kb() -> u64 {
    let pages = std::fs::read_to_string("/proc/self/statm")
        .ok()
        .and_then(|s| s.split_whitespace().nth(1)?.parse::<u64>().ok())
        .unwrap_or(0);
    // SAFETY: sysconf only reads a system constant.
    let page = unsafe { nix::libc::sysconf(nix::libc::_SC_PAGESIZE) };
    pages * u64::try_from(page).unwrap_or(4096) / 1024
}
