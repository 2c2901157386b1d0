//! A gain given once for every DOF or one per DOF: the REMUS controllers' `kp`, `kv`
//! and the PID's `ki`.

use serde::{Deserialize, Serialize};

/// A gain given once for all three DOF, or per DOF [surge, heave, pitch]; it
/// serializes in the form it was given.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(untagged)]
pub enum Gain {
    /// The same gain on every DOF.
    Same(f64),
    /// One gain per DOF.
    PerDof([f64; 3]),
}

impl<'de> Deserialize<'de> for Gain {
    // By hand, so a wrong type reads "invalid type: ..., expected a number or ..."
    // (a ConfigTypeError naming the key) instead of an untagged enum's generic message.
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct GainVisitor;
        impl<'de> serde::de::Visitor<'de> for GainVisitor {
            type Value = Gain;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a number or a list of 3 numbers [surge, heave, pitch]")
            }
            fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<Gain, E> {
                Ok(Gain::Same(v))
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<Gain, E> {
                Ok(Gain::Same(v as f64))
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<Gain, E> {
                Ok(Gain::Same(v as f64))
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(self, seq: A) -> Result<Gain, A::Error> {
                let values = <[f64; 3]>::deserialize(serde::de::value::SeqAccessDeserializer::new(seq))?;
                Ok(Gain::PerDof(values))
            }
        }
        deserializer.deserialize_any(GainVisitor)
    }
}

impl Gain {
    /// The three per-DOF values.
    pub fn values(&self) -> [f64; 3] {
        match *self {
            Gain::Same(g) => [g; 3],
            Gain::PerDof(g) => g,
        }
    }
}
