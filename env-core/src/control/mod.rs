//! Joint-level control: the study's cascade PID (position loop feeding a velocity loop), used by the
//! `joint_delta` / `joint_position` control modes and by the expert.
//!
//! [`cascade_pid`] is a free function over a constant [`CascadePidGains`] and a serialisable
//! [`CascadePidState`], allocation-free, one call per physics step.

mod cascade_pid;
pub mod differential_ik;

pub(crate) use cascade_pid::cascade_pid_unchecked;
pub use cascade_pid::{cascade_pid, CascadePidGains, CascadePidState};
