//! What a physics step can end in besides a new state.

/// The state left the finite range (or exceeded the divergence limit), or a command
/// was non-finite; the plant keeps its last finite state.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Diverged;

/// Whether `state` has left the finite range: a NaN or a component beyond `limit`.
pub fn diverged(state: &[f64], limit: f64) -> bool {
    state.iter().any(|v| v.is_nan() || v.abs() > limit)
}
