//! The tracer's anticipation of the hand exchange (docs/expert.md#hand-tracer): in stage 5 the worker's
//! left hand reaches onto the tube next to the right (0.6 of the stage's nominal duration), closes,
//! and the right lets go at once (docs/stages.md), so the carrying hand, and with it the point the
//! tracing error is measured to, switches from the right hand to the left within one step. Where the
//! two hands stand apart at that instant (a jerk of either), a tracer that follows the right hand to
//! the end meets the whole gap as error; moving toward the midpoint over the reach's last moments
//! halves it, split between before and after the switch.

/// Stage progress at which the left hand's reach ends and the carrying hand switches.
pub const SWITCH_PROGRESS: f64 = 0.6;
/// Stage progress over which the tracing point moves toward the midpoint before the switch (0.2 s of
/// the 5 s stage: a few servo time constants).
pub const BLEND_PROGRESS: f64 = 0.04;
/// Y–z gap between the hands (m) below which nothing is blended: unperturbed the left hand closes
/// within about 1 mm of the right, within the tracker's noise, and the tracer follows the right alone.
pub const GAP_IGNORED: f64 = 0.005;
/// Gap beyond [`GAP_IGNORED`] over which the blend grows to its full half (m): no step in the weight.
pub const GAP_RAMP: f64 = 0.005;

/// Weight of the left hand in the tracing point (y–z) while the right still carries, at stage
/// progress `progress` with the hands `gap` apart (m, y–z): 0 up to [`BLEND_PROGRESS`] before the
/// switch and for small gaps, rising smoothly to ½ at the switch.
pub fn left_weight(progress: f64, gap: f64) -> f64 {
    let timing = ((progress - (SWITCH_PROGRESS - BLEND_PROGRESS)) / BLEND_PROGRESS).clamp(0.0, 1.0);
    let size = ((gap - GAP_IGNORED) / GAP_RAMP).clamp(0.0, 1.0);
    // Smoothstep in time: the tracing point starts and ends its move at rest.
    0.5 * timing * timing * (3.0 - 2.0 * timing) * size
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_weight_is_zero_early_or_for_hands_together_and_half_at_the_switch() {
        assert_eq!(left_weight(0.3, 0.02), 0.0);
        assert_eq!(left_weight(SWITCH_PROGRESS - BLEND_PROGRESS, 0.02), 0.0);
        assert_eq!(left_weight(SWITCH_PROGRESS, 0.001), 0.0);
        assert_eq!(left_weight(SWITCH_PROGRESS, 0.02), 0.5);
        assert_eq!(left_weight(0.9, 0.02), 0.5);
        let mid = left_weight(SWITCH_PROGRESS - 0.5 * BLEND_PROGRESS, 0.02);
        assert!((mid - 0.25).abs() < 1e-12, "{mid}");
        let partial = left_weight(SWITCH_PROGRESS, GAP_IGNORED + 0.5 * GAP_RAMP);
        assert!((partial - 0.25).abs() < 1e-12, "{partial}");
    }
}
