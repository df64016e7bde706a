//! The test bench's instruments, pure: EN 50159's man in the middle (`threat`), a babbling
//! idiot (`babble`) and lateness on purpose (`lateness`). The shell plugs the man in the middle
//! and lateness into a run through its tap (`shell::instruments`) and puts the babblers' frames
//! on the bus through its injector's port (`shell::inject`); no role knows them.

pub mod babble;
pub mod lateness;
pub mod threat;
