//! The state snapshot format of [`Env::get_state`](super::Env::get_state) /
//! [`Env::set_state`](super::Env::set_state): the serde JSON of [`SimState`] behind a header that says
//! what it is, so that a state of another task variant, another format version or a corrupted text is
//! rejected with a reason instead of being restored.
//!
//! ```json
//! {"format":"srl_gym.state","version":1,"task":"reach","checksum":"89ab…","state":{…}}
//! ```
//!
//! `checksum` is the FNV-1a 64-bit hash of the `state` value's JSON text as written; decoding re-encodes
//! the parsed state (serde_json round-trips floats exactly) and compares, so an edit that still parses
//! is caught too. The configuration is not part of the check: a state moves between envs of one id
//! whatever their reward weights or step limit.

use serde::Deserialize;

use super::state::SimState;
use crate::error::{Error, Result};
use crate::task::TaskVariant;

/// The `format` tag of every snapshot.
pub const FORMAT: &str = "srl_gym.state";
/// The version of the state layout this build writes and reads; bump it when [`SimState`] changes.
pub const VERSION: u64 = 1;

/// The header fields, each optional so that a missing one gets its own message.
#[derive(Deserialize)]
struct Header {
    format: Option<String>,
    version: Option<u64>,
    task: Option<String>,
    checksum: Option<String>,
}

/// The body, parsed only once the header is valid.
#[derive(Deserialize)]
struct Body {
    state: SimState,
}

/// FNV-1a, 64 bit: a short, dependency-free checksum of the state text (not a security measure).
fn fnv1a(text: &str) -> u64 {
    text.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    })
}

fn state_json(state: &SimState) -> Result<String> {
    serde_json::to_string(state).map_err(|e| Error::InvalidState(e.to_string()))
}

/// The snapshot of `state`, taken in an env of `task`.
///
/// # Errors
/// [`Error::InvalidState`] if the state does not serialise (it always does for a finite state).
pub fn encode(task: TaskVariant, state: &SimState) -> Result<String> {
    let body = state_json(state)?;
    Ok(format!(
        r#"{{"format":"{FORMAT}","version":{VERSION},"task":"{}","checksum":"{:016x}","state":{body}}}"#,
        task.name(),
        fnv1a(&body)
    ))
}

fn invalid(reason: String) -> Error {
    Error::InvalidState(reason)
}

/// The state in `json` if it is a valid snapshot of this format taken in an env of `task`.
///
/// # Errors
/// [`Error::InvalidState`] naming why: not JSON, not a snapshot, another format version, another task
/// variant, a state that does not parse, or a checksum mismatch (corrupted or edited text).
pub fn decode(task: TaskVariant, json: &str) -> Result<SimState> {
    let header: Header = serde_json::from_str(json).map_err(|e| {
        invalid(format!(
            "not an SRL Gym state snapshot (JSON object expected): {e}"
        ))
    })?;
    if header.format.as_deref() != Some(FORMAT) {
        return Err(invalid(format!(
            "not an SRL Gym state snapshot: `format` is {:?}, expected {FORMAT:?} (use get_state())",
            header.format
        )));
    }
    match header.version {
        Some(VERSION) => {}
        other => {
            return Err(invalid(format!(
                "state format version {}, this build reads version {VERSION} only",
                other.map_or("missing".to_string(), |v| v.to_string())
            )))
        }
    }
    let saved_task = header.task.unwrap_or_default();
    if saved_task != task.name() {
        return Err(invalid(format!(
            "state of task variant {saved_task:?}, this env runs {:?}",
            task.name()
        )));
    }
    let Some(checksum) = header.checksum else {
        return Err(invalid("state snapshot has no `checksum`".into()));
    };
    let body: Body = serde_json::from_str(json)
        .map_err(|e| invalid(format!("corrupted state snapshot: {e}")))?;
    let actual = format!("{:016x}", fnv1a(&state_json(&body.state)?));
    if actual != checksum {
        return Err(invalid(format!(
            "corrupted state snapshot: checksum {checksum} does not match its state ({actual})"
        )));
    }
    Ok(body.state)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::env::{Env, EnvConfig, ResetOptions};

    fn snapshot(task: TaskVariant) -> (Env, String) {
        let mut env = Env::new(EnvConfig::for_task(task)).unwrap();
        env.reset(3, ResetOptions::default()).unwrap();
        let json = env.get_state().unwrap();
        (env, json)
    }

    fn reason(task: TaskVariant, json: &str) -> String {
        match decode(task, json) {
            Err(Error::InvalidState(r)) => r,
            other => panic!("expected InvalidState, got {other:?}"),
        }
    }

    #[test]
    fn round_trip_is_exact() {
        let (env, json) = snapshot(TaskVariant::Trace);
        let state = decode(TaskVariant::Trace, &json).unwrap();
        assert_eq!(&state, env.state().unwrap());
        assert_eq!(encode(TaskVariant::Trace, &state).unwrap(), json);
    }

    #[test]
    fn another_task_variant_is_rejected() {
        let (_, json) = snapshot(TaskVariant::Trace);
        let why = reason(TaskVariant::Reach, &json);
        assert!(
            why.contains("\"trace\"") && why.contains("\"reach\""),
            "{why}"
        );
    }

    #[test]
    fn another_version_or_no_header_is_rejected() {
        let (env, json) = snapshot(TaskVariant::Reach);
        let v2 = json.replacen("\"version\":1", "\"version\":2", 1);
        assert!(reason(TaskVariant::Reach, &v2).contains("version 2"));
        let bare = serde_json::to_string(env.state().unwrap()).unwrap();
        assert!(reason(TaskVariant::Reach, &bare).contains("not an SRL Gym state snapshot"));
        assert!(reason(TaskVariant::Reach, "[1, 2]").contains("JSON object expected"));
    }

    #[test]
    fn corrupted_text_is_rejected() {
        let (_, json) = snapshot(TaskVariant::Reach);
        // An edit that still parses: one digit of the simulated time.
        let at = json.find("\"time\":").unwrap() + 7;
        let mut edited = json.clone().into_bytes();
        edited[at] = if edited[at] == b'0' { b'1' } else { b'0' };
        let edited = String::from_utf8(edited).unwrap();
        assert!(reason(TaskVariant::Reach, &edited).contains("checksum"));
        // Truncated text.
        assert!(reason(TaskVariant::Reach, &json[..json.len() / 2]).contains("JSON"));
        // A field of the wrong type.
        let bad = json.replacen("\"time\":", "\"time\":\"x\",\"was\":", 1);
        assert!(reason(TaskVariant::Reach, &bad).contains("corrupted"));
    }

    #[test]
    fn rejected_state_leaves_the_env_unchanged() {
        let (mut env, _) = snapshot(TaskVariant::Reach);
        let (_, trace) = snapshot(TaskVariant::Trace);
        let before = env.get_state().unwrap();
        assert!(env.set_state(&trace).is_err());
        assert_eq!(env.get_state().unwrap(), before);
    }
}
