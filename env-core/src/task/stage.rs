//! Stages of the tube installation (docs/stages.md) as an explicit state machine.
//!
//! | # | stage | worker | main arm | secondary arm |
//! |---|-------|--------|----------|---------------|
//! | 1 | squat | squats to reach the tube | waits | waits |
//! | 2 | grasp | grasps the tube with the right hand | plans, descends, closes | waits |
//! | 3 | stand | stands up with the tube | traces the right hand | waits |
//! | 4 | raise | raises the tube above head level | traces the hand | waits |
//! | 5 | exchange | passes the tube to the left hand | traces the carrying hand | waits |
//! | 6 | carry | moves the tube to the assembling position | traces | waits |
//! | 7 | secure | holds still | holds | plans to the tube front, grasps |
//! | 8 | install | releases the tube | holds | holds |

use serde::{Deserialize, Serialize};

/// One of the eight stages.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub enum Stage {
    /// 1: the worker squats.
    Squat = 0,
    /// 2: the main gripper grasps the tube 1 m behind the worker's right hand.
    Grasp = 1,
    /// 3: the worker stands up, lifting the tube with the main arm.
    Stand = 2,
    /// 4: the worker raises the tube above head level.
    Raise = 3,
    /// 5: the tube passes from the right hand to the left.
    Exchange = 4,
    /// 6: the left hand carries the tube to the assembling position.
    Carry = 5,
    /// 7: the secondary gripper grasps the tube's front part.
    Secure = 6,
    /// 8: the worker releases the tube; the arms hold it for installation.
    Install = 7,
}

impl Stage {
    /// All stages in order.
    pub const ALL: [Stage; 8] = [
        Stage::Squat,
        Stage::Grasp,
        Stage::Stand,
        Stage::Raise,
        Stage::Exchange,
        Stage::Carry,
        Stage::Secure,
        Stage::Install,
    ];

    /// 0-based index into per-stage arrays (stage number − 1).
    pub const fn index(self) -> usize {
        self as usize
    }

    /// 1-based stage number as in the study.
    pub fn number(self) -> usize {
        self as usize + 1
    }

    /// The stage with 1-based number `n`.
    pub fn from_number(n: usize) -> Option<Stage> {
        Stage::ALL.get(n.wrapping_sub(1)).copied()
    }

    /// Lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            Stage::Squat => "squat",
            Stage::Grasp => "grasp",
            Stage::Stand => "stand",
            Stage::Raise => "raise",
            Stage::Exchange => "exchange",
            Stage::Carry => "carry",
            Stage::Secure => "secure",
            Stage::Install => "install",
        }
    }

    /// The next stage, if any.
    pub fn next(self) -> Option<Stage> {
        Stage::from_number(self.number() + 1)
    }

    /// Whether the main arm traces the carrying hand in this stage (stages 3–6).
    pub fn is_tracing(self) -> bool {
        matches!(
            self,
            Stage::Stand | Stage::Raise | Stage::Exchange | Stage::Carry
        )
    }
}

/// Which part of the task an environment runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TaskVariant {
    /// All eight stages (`Assembly-v0`).
    Assembly,
    /// Stage 2 only: the main arm grasps the tube beside the squatting worker (`Reach-v0`).
    Reach,
    /// Stages 3–6: the main arm carries the tube with the worker, tracing the hand (`Trace-v0`).
    Trace,
    /// Stages 7–8: the secondary arm grasps the raised tube (`Secure-v0`).
    Secure,
}

impl TaskVariant {
    /// Parses `"assembly" | "reach" | "trace" | "secure"`.
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "assembly" => Some(Self::Assembly),
            "reach" => Some(Self::Reach),
            "trace" => Some(Self::Trace),
            "secure" => Some(Self::Secure),
            _ => None,
        }
    }
    /// Lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            Self::Assembly => "assembly",
            Self::Reach => "reach",
            Self::Trace => "trace",
            Self::Secure => "secure",
        }
    }
    /// First stage of the variant.
    pub fn first_stage(self) -> Stage {
        match self {
            Self::Assembly => Stage::Squat,
            Self::Reach => Stage::Grasp,
            Self::Trace => Stage::Stand,
            Self::Secure => Stage::Secure,
        }
    }
    /// Last stage of the variant: the episode succeeds when this stage is completed.
    pub fn last_stage(self) -> Stage {
        match self {
            Self::Assembly | Self::Secure => Stage::Install,
            Self::Reach => Stage::Grasp,
            Self::Trace => Stage::Carry,
        }
    }
    /// Default episode step limit at the default frame skip (10 × 2 ms = 20 ms per step).
    pub fn default_max_episode_steps(self) -> usize {
        match self {
            Self::Assembly => 4000,
            Self::Reach => 600,
            Self::Trace => 1800,
            Self::Secure => 600,
        }
    }
}
