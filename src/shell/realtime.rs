//! SCHED_FIFO and locked memory for rigs, as `cyclictest -m -p`.

use thiserror::Error;

/// Why the tick threads cannot run SCHED_FIFO with memory locked.
#[derive(Debug, Error)]
pub enum RealtimeError {
    #[error("--rt-priority: mlockall failed ({0}); it needs root or CAP_IPC_LOCK")]
    Lock(nix::errno::Errno),
    #[error("--rt-priority {prio}: SCHED_FIFO refused ({source}); it needs root or CAP_SYS_NICE")]
    Fifo { prio: i32, source: std::io::Error },
}

/// SCHED_FIFO at `prio` for the calling thread.
pub fn set_fifo(prio: i32) -> std::io::Result<()> {
    let param = nix::libc::sched_param {
        sched_priority: prio,
    };
    // SAFETY: sched_setscheduler reads `param` only during the call; pid 0 is this thread.
    let r = unsafe { nix::libc::sched_setscheduler(0, nix::libc::SCHED_FIFO, &param) };
    if r == 0 {
        Ok(())
    } else {
        Err(std::io::Error::last_os_error())
    }
}

/// Locks memory and checks that this process may use SCHED_FIFO at `prio` (1 to 99, as
/// `config::run` checked).
pub fn setup(prio: i32) -> Result<(), RealtimeError> {
    use nix::sys::mman::{MlockAllFlags, mlockall};
    mlockall(MlockAllFlags::MCL_CURRENT | MlockAllFlags::MCL_FUTURE)
        .map_err(RealtimeError::Lock)?;
    set_fifo(prio).map_err(|source| RealtimeError::Fifo { prio, source })
}
