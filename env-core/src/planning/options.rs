//! Planner selection ([`Method`]) and tuning ([`PlannerOptions`], [`PostprocessOptions`]).

use std::fmt;
use std::str::FromStr;

use crate::error::{Error, Result};

/// Which bidirectional planner to run.
///
/// | method | trees | swap | start tree samples | goal tree samples |
/// |---|---|---|---|---|
/// | [`Method::HybridRrt`] | 2 | no | whole space | never (only connects) |
/// | [`Method::RrtConnect`] | 2 | yes | whole space | whole space |
/// | [`Method::GoalDirectionalRrtConnect`] | 2 | yes | sample area around the goal | whole space |
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Method {
    /// Bidirectional RRT without swap (the published dual-arm code the study started from): the start tree
    /// always samples and EXTENDs, the goal tree CONNECTs to the start tree's new node. `"hybrid_rrt"`.
    HybridRrt,
    /// RRT-Connect (Kuffner & LaValle 2000): EXTEND one tree, CONNECT the other, SWAP. `"rrt_connect"`.
    RrtConnect,
    /// The study's goal-directional RRT-Connect (Algorithms 1 and 2): RRT-Connect whose start tree samples a
    /// box around the goal. `"gd_rrt_connect"`.
    GoalDirectionalRrtConnect,
}

impl Method {
    /// All methods, in the order the study compares them.
    pub const ALL: [Method; 3] = [
        Method::HybridRrt,
        Method::RrtConnect,
        Method::GoalDirectionalRrtConnect,
    ];

    /// The method's stable name (`"hybrid_rrt"`, `"rrt_connect"`, `"gd_rrt_connect"`), as accepted by
    /// [`FromStr`].
    pub fn as_str(self) -> &'static str {
        match self {
            Method::HybridRrt => "hybrid_rrt",
            Method::RrtConnect => "rrt_connect",
            Method::GoalDirectionalRrtConnect => "gd_rrt_connect",
        }
    }
}

impl fmt::Display for Method {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl FromStr for Method {
    type Err = Error;

    /// Parses a method name; unknown names give [`Error::InvalidOption`] listing the allowed ones.
    fn from_str(s: &str) -> Result<Self> {
        Method::ALL
            .into_iter()
            .find(|m| m.as_str() == s)
            .ok_or_else(|| Error::InvalidOption {
                name: "method".into(),
                value: format!("{s:?}"),
                allowed: "\"hybrid_rrt\", \"rrt_connect\", \"gd_rrt_connect\"".into(),
            })
    }
}

/// Tuning of the tree planners. Distances are in configuration units (radians for the Gen3 joints).
#[derive(Debug, Clone, PartialEq)]
pub struct PlannerOptions {
    /// Maximum number of outer iterations (one sample each) before giving up. The study's budget: 2000.
    pub max_iterations: usize,
    /// Maximum joint-space L2 length of one EXTEND step, radians. Default 0.04.
    pub step_size: f64,
    /// Maximum L∞ spacing between consecutive collision checks along an edge, radians. Default 0.01.
    pub edge_resolution: f64,
    /// Half-width of the goal-directional sampler's "sample area": the start tree of
    /// [`Method::GoalDirectionalRrtConnect`] samples the box `goal ± sample_area_half_width` (clipped to the
    /// bounds). Default 0.6 rad: wide enough to reach around a joint-space obstacle of about an arm link's
    /// swept angle, narrow enough to keep the start tree heading for the goal. Unused by the other methods.
    pub sample_area_half_width: f64,
    /// Factor by which the goal-directional sample area grows each time the start tree is trapped
    /// (an addition to the study's fixed area, which stalls when obstacles block the straight line near
    /// the start). 1 keeps the study's fixed area. Default 1.2.
    pub sample_area_growth: f64,
    /// Probability, in `[0, 1]`, that a sampling tree draws the other tree's root instead of its sampler.
    /// Applies to every method; default 0 reproduces the published algorithms (RRT-Connect's CONNECT is
    /// already greedy).
    pub goal_bias: f64,
    /// Distance at which a target counts as reached by the nearest node without a new node being added,
    /// radians; `0 <= connect_tolerance < step_size`. The trees join exactly (a Reached step copies its
    /// target), so this only absorbs round-off. Default 1e-9.
    pub connect_tolerance: f64,
}

impl Default for PlannerOptions {
    fn default() -> Self {
        Self {
            max_iterations: 2000,
            step_size: 0.04,
            edge_resolution: 0.01,
            sample_area_half_width: 0.6,
            sample_area_growth: 1.2,
            goal_bias: 0.0,
            connect_tolerance: 1e-9,
        }
    }
}

impl PlannerOptions {
    /// Checks every field's range.
    ///
    /// # Returns
    /// `Ok(())` or [`Error::InvalidOption`] naming the first bad field.
    pub fn validate(&self) -> Result<()> {
        let bad = |name: &str, value: String, allowed: &str| {
            Err(Error::InvalidOption {
                name: name.into(),
                value,
                allowed: allowed.into(),
            })
        };
        let positive = |x: f64| x.is_finite() && x > 0.0;
        if self.max_iterations == 0 {
            return bad("max_iterations", "0".into(), ">= 1");
        }
        if !positive(self.step_size) {
            return bad("step_size", self.step_size.to_string(), "finite, > 0");
        }
        if !positive(self.edge_resolution) {
            return bad(
                "edge_resolution",
                self.edge_resolution.to_string(),
                "finite, > 0",
            );
        }
        if !positive(self.sample_area_half_width) {
            return bad(
                "sample_area_half_width",
                self.sample_area_half_width.to_string(),
                "finite, > 0",
            );
        }
        if !(0.0..=1.0).contains(&self.goal_bias) {
            return bad("goal_bias", self.goal_bias.to_string(), "[0, 1]");
        }
        if !(self.connect_tolerance >= 0.0 && self.connect_tolerance < self.step_size) {
            return bad(
                "connect_tolerance",
                self.connect_tolerance.to_string(),
                "0 <= connect_tolerance < step_size",
            );
        }
        Ok(())
    }
}

/// Tuning of the post-processing chain used by [`super::plan_and_smooth`]: shortcutting then smoothing.
/// Collision checks use the planner's [`PlannerOptions::edge_resolution`].
#[derive(Debug, Clone, PartialEq)]
pub struct PostprocessOptions {
    /// Random shortcut attempts (each picks two waypoints and tries the straight edge). Default 100.
    pub shortcut_attempts: usize,
    /// Largest distance from a corner at which its Bézier blend starts and ends, radians (the blend deviates
    /// from the corner by at most half of it). Default 0.1. 0 disables smoothing.
    pub max_blend_distance: f64,
    /// How many times a colliding blend is halved before its corner is left sharp. Default 4.
    pub blend_halvings: usize,
}

impl Default for PostprocessOptions {
    fn default() -> Self {
        Self {
            shortcut_attempts: 100,
            max_blend_distance: 0.1,
            blend_halvings: 4,
        }
    }
}

impl PostprocessOptions {
    /// Checks every field's range.
    ///
    /// # Returns
    /// `Ok(())` or [`Error::InvalidOption`] naming the first bad field.
    pub fn validate(&self) -> Result<()> {
        if !(self.max_blend_distance.is_finite() && self.max_blend_distance >= 0.0) {
            return Err(Error::InvalidOption {
                name: "max_blend_distance".into(),
                value: self.max_blend_distance.to_string(),
                allowed: "finite, >= 0".into(),
            });
        }
        Ok(())
    }
}
