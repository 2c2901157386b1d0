//! The info of an env declared once: each info type lists its fields (name, shape and
//! value) in one method, from which the binding builds both the single-env dict and
//! the batch's dict of arrays, and the reward terms appear as `reward_<term>`.

/// One info field's value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Value<'a> {
    /// A float64 scalar.
    Float(f64),
    /// A float64 vector (its length is the field's shape).
    Floats(&'a [f64]),
    /// An integer (episode seeds: 63-bit).
    Int(u64),
    /// A label or None (`termination`).
    Label(Option<&'static str>),
}

/// An info type: its fields in a fixed order (for a given `has_base`).
pub trait InfoFields {
    /// Calls `f` with the name and value of every field, in the same order for every
    /// info of one configuration; base-controller fields only when `has_base`.
    fn fields(&self, has_base: bool, f: &mut dyn FnMut(&str, Value<'_>));
}

/// Visits the reward terms of `terms` named `names` as `reward_<name>` fields.
pub fn reward_fields(names: &[&str], terms: &super::reward::RewardTerms, f: &mut dyn FnMut(&str, Value<'_>)) {
    for (k, name) in names.iter().enumerate() {
        f(name, Value::Float(terms.contribution(k)));
    }
}
