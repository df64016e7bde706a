//! The test bench's instruments, pure: EN 50159's man in the middle (`threat`), a babbling
//! idiot (`babble`) and lateness on purpose (`lateness`). The shell plugs them into a run
//! through its tap (`shell::instruments`); no role knows them.

pub mod babble;
pub mod lateness;
pub mod threat;
