//! Fixed-length number arrays that refuse extra values.
//!
//! serde reads `[f64; N]` by taking N elements of a sequence; the TOML reader then drops any
//! further ones without a word (`point = [1, 2, 3, 4]` read as `[1, 2, 3]`). These readers take
//! the whole sequence and refuse any other length. Use with `#[serde(deserialize_with = ...)]`
//! (and `default` for the optional forms).

use serde::de::{Deserialize, Deserializer, Error};

fn check<E: Error, const N: usize>(v: &[f64]) -> Result<[f64; N], E> {
    <[f64; N]>::try_from(v)
        .map_err(|_| E::custom(format!("expected {N} numbers, got {} ({v:?})", v.len())))
}

/// `[f64; N]`, exactly N numbers.
///
/// # Errors
/// The format's error for anything but a sequence of N numbers.
pub fn array<'de, D: Deserializer<'de>, const N: usize>(d: D) -> Result<[f64; N], D::Error> {
    let v = Vec::<f64>::deserialize(d)?;
    check(&v)
}

/// `Option<[f64; N]>`: present, exactly N numbers.
///
/// # Errors
/// As [`array()`].
pub fn option<'de, D: Deserializer<'de>, const N: usize>(
    d: D,
) -> Result<Option<[f64; N]>, D::Error> {
    Option::<Vec<f64>>::deserialize(d)?
        .map(|v| check(&v))
        .transpose()
}

/// `Vec<[f64; N]>`, each element exactly N numbers (the message names the element).
///
/// # Errors
/// As [`array()`], naming the element's index.
pub fn vec<'de, D: Deserializer<'de>, const N: usize>(d: D) -> Result<Vec<[f64; N]>, D::Error> {
    let v = Vec::<Vec<f64>>::deserialize(d)?;
    v.iter()
        .enumerate()
        .map(|(i, e)| {
            check::<D::Error, N>(e).map_err(|err| D::Error::custom(format!("element {i}: {err}")))
        })
        .collect()
}

/// `Option<Vec<[f64; N]>>`: present, as [`vec()`](fn@vec).
///
/// # Errors
/// As [`vec()`](fn@vec).
pub fn option_vec<'de, D: Deserializer<'de>, const N: usize>(
    d: D,
) -> Result<Option<Vec<[f64; N]>>, D::Error> {
    let Some(v) = Option::<Vec<Vec<f64>>>::deserialize(d)? else {
        return Ok(None);
    };
    v.iter()
        .enumerate()
        .map(|(i, e)| {
            check::<D::Error, N>(e).map_err(|err| D::Error::custom(format!("element {i}: {err}")))
        })
        .collect::<Result<Vec<_>, _>>()
        .map(Some)
}

/// A tagged enum's fields are read from a buffer, so the field path stops at the enum: these
/// name the field themselves.
macro_rules! named {
    ($(#[$doc:meta])* $name:ident, $field:literal, $n:literal) => {
        $(#[$doc])*
        ///
        /// # Errors
        /// As [`array()`], naming the field.
        pub fn $name<'de, D: Deserializer<'de>>(d: D) -> Result<[f64; $n], D::Error> {
            array::<D, $n>(d).map_err(|e| D::Error::custom(format!("{}: {e}", $field)))
        }
    };
}

named!(
    /// `center`, two numbers.
    center,
    "center",
    2
);
named!(
    /// `half_extents`, two numbers.
    half_extents,
    "half_extents",
    2
);

#[cfg(test)]
mod tests {
    use serde::Deserialize;

    #[derive(Deserialize, Debug)]
    struct T {
        #[serde(deserialize_with = "super::array")]
        p: [f64; 3],
        #[serde(default, deserialize_with = "super::option")]
        o: Option<[f64; 2]>,
        #[serde(deserialize_with = "super::vec")]
        v: Vec<[f64; 3]>,
    }

    #[test]
    fn exact_lengths_pass_and_others_are_refused() {
        let t: T = toml::from_str("p = [1, 2, 3]\nv = [[1, 2, 3]]").unwrap();
        assert_eq!(t.p, [1.0, 2.0, 3.0]);
        assert_eq!(t.v, vec![[1.0, 2.0, 3.0]]);
        assert!(t.o.is_none());
        for bad in [
            "p = [1, 2, 3, 4]\nv = []",
            "p = [1, 2]\nv = []",
            "p = [1, 2, 3]\no = [1, 2, 3]\nv = []",
            "p = [1, 2, 3]\nv = [[1, 2, 3], [1, 2, 3, 4]]",
        ] {
            let e = toml::from_str::<T>(bad).unwrap_err().to_string();
            assert!(e.contains("expected"), "{bad}: {e}");
        }
        let e = toml::from_str::<T>("p = [1, 2, 3]\nv = [[1, 2, 3], [1, 2]]")
            .unwrap_err()
            .to_string();
        assert!(e.contains("element 1: expected 3 numbers, got 2"), "{e}");
        let e = serde_json::from_str::<T>(r#"{"p": [1, 2, 3, 4], "v": []}"#)
            .unwrap_err()
            .to_string();
        assert!(e.contains("expected 3 numbers, got 4"), "{e}");
    }
}
