//! SCHED_FIFO and locked memory for rigs, as `cyclictest -m -p`.

use super::run::RunError;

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

/// Locks memory and checks that this process may use SCHED_FIFO at `prio`.
pub fn setup(prio: i32) -> Result<(), RunError> {
    use nix::sys::mman::{MlockAllFlags, mlockall};
    if !(1..=99).contains(&prio) {
        return Err(RunError::Usage(format!(
            "--rt-priority {prio}: expected 1 to 99"
        )));
    }
    mlockall(MlockAllFlags::MCL_CURRENT | MlockAllFlags::MCL_FUTURE).map_err(|e| {
        RunError::Usage(format!(
            "--rt-priority: mlockall failed ({e}); it needs root or CAP_IPC_LOCK"
        ))
    })?;
    set_fifo(prio).map_err(|e| {
        RunError::Usage(format!(
            "--rt-priority {prio}: SCHED_FIFO refused ({e}); it needs root or CAP_SYS_NICE"
        ))
    })
}
