//! serde for `[T; N]` with a generic `N` (serde derives arrays only for fixed sizes):
//! `#[serde(with = "crate::serde_array")]`. The JSON form is the same list serde
//! writes for a fixed-size array; a list of another length is an `invalid length` error.

use serde::de::Error;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// Writes the array as a sequence.
pub fn serialize<S: Serializer, T: Serialize, const N: usize>(a: &[T; N], s: S) -> Result<S::Ok, S::Error> {
    s.collect_seq(a.iter())
}

/// Reads a sequence of exactly `N` elements.
pub fn deserialize<'de, D: Deserializer<'de>, T: Deserialize<'de>, const N: usize>(d: D) -> Result<[T; N], D::Error> {
    let items = Vec::<T>::deserialize(d)?;
    let len = items.len();
    items
        .try_into()
        .map_err(|_| D::Error::invalid_length(len, &format!("an array of length {N}").as_str()))
}

#[cfg(test)]
mod tests {
    #[derive(Debug, PartialEq, serde::Serialize, serde::Deserialize)]
    struct Holder<const N: usize> {
        #[serde(with = "crate::serde_array")]
        a: [f64; N],
    }

    #[test]
    fn round_trips_and_checks_the_length() {
        let h = Holder { a: [1.0, 2.0, 3.0] };
        let text = serde_json::to_string(&h).unwrap();
        assert_eq!(text, r#"{"a":[1.0,2.0,3.0]}"#);
        assert_eq!(serde_json::from_str::<Holder<3>>(&text).unwrap(), h);
        let err = serde_json::from_str::<Holder<4>>(&text).unwrap_err().to_string();
        assert!(err.starts_with("invalid length 3"), "{err}");
    }
}
