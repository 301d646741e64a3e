//! The core's constants as module attributes of `srl_gym._core`, so that Python never repeats them:
//! `ACTION_SIZE`, `STAGE_NAMES`, `CONTROL_MODES`, `DT`, `TASK_VARIANTS`, `REWARD_TERMS`,
//! `AVATAR_POSES` and `INFO_FIELDS` (documented in `_core.pyi`).

use env_core::env::{ControlMode, EnvConfig, RewardTerms, ACTION_SIZE};
use env_core::expert::benchmark::AvatarPose;
use env_core::task::{Stage, TaskVariant};
use pyo3::prelude::*;
use pyo3::types::PyTuple;

/// Every task variant, in the order of `TASK_VARIANTS`.
pub const TASK_VARIANTS: [TaskVariant; 4] = [
    TaskVariant::Assembly,
    TaskVariant::Reach,
    TaskVariant::Trace,
    TaskVariant::Secure,
];

/// Every control mode, in the order of `CONTROL_MODES`.
pub const CONTROL_MODES: [ControlMode; 4] = [
    ControlMode::Torque,
    ControlMode::JointDelta,
    ControlMode::JointPosition,
    ControlMode::EeDelta,
];

/// Adds the constants to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("ACTION_SIZE", ACTION_SIZE)?;
    m.add(
        "STAGE_NAMES",
        PyTuple::new(py, Stage::ALL.map(Stage::name))?,
    )?;
    m.add(
        "CONTROL_MODES",
        PyTuple::new(py, CONTROL_MODES.map(ControlMode::name))?,
    )?;
    m.add("DT", EnvConfig::for_task(TaskVariant::Assembly).dt)?;
    m.add(
        "TASK_VARIANTS",
        PyTuple::new(py, TASK_VARIANTS.map(TaskVariant::name))?,
    )?;
    m.add("REWARD_TERMS", PyTuple::new(py, RewardTerms::NAMES)?)?;
    m.add("AVATAR_POSES", PyTuple::new(py, AvatarPose::NAMES)?)?;
    m.add("INFO_FIELDS", crate::info::fields_tuple(py)?)?;
    Ok(())
}
