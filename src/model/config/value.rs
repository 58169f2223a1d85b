//! The leaf value types of the config's serde structs: finite numbers, fixed-length arrays,
//! inertia tensors, integers and strings, each with a message that says what was expected and
//! what was found ("expected a number, found a string"). The key path is added by
//! `serde_path_to_error` in [`super::parse_config`]. The other way, [`fmt_f64`] writes a float
//! as TOML that reads back to the same bits.

use nalgebra::{Matrix3, Vector3};
use serde::de::{self, Deserialize, Deserializer, MapAccess, SeqAccess, Visitor};
use std::fmt;

/// "a string", "an integer", … for messages.
fn found(u: de::Unexpected) -> &'static str {
    use de::Unexpected::*;
    match u {
        Bool(_) => "a boolean",
        Unsigned(_) | Signed(_) => "an integer",
        Float(_) => "a float",
        Char(_) | Str(_) => "a string",
        Seq => "an array",
        Map => "a table",
        _ => "another type",
    }
}

/// Visitor methods that reject every TOML kind not handled by the visitor, with the message
/// `expected <what>, found <kind>`.
macro_rules! reject {
    ($what:expr; $($m:ident),*) => {
        $(reject!(@one $what; $m);)*
    };
    (@one $what:expr; bool) => {
        fn visit_bool<E: de::Error>(self, v: bool) -> Result<Self::Value, E> {
            Err(E::custom(format!("expected {}, found {}", $what, found(de::Unexpected::Bool(v)))))
        }
    };
    (@one $what:expr; int) => {
        fn visit_i64<E: de::Error>(self, _: i64) -> Result<Self::Value, E> {
            Err(E::custom(format!("expected {}, found an integer", $what)))
        }
        fn visit_u64<E: de::Error>(self, _: u64) -> Result<Self::Value, E> {
            Err(E::custom(format!("expected {}, found an integer", $what)))
        }
    };
    (@one $what:expr; float) => {
        fn visit_f64<E: de::Error>(self, _: f64) -> Result<Self::Value, E> {
            Err(E::custom(format!("expected {}, found a float", $what)))
        }
    };
    (@one $what:expr; str) => {
        fn visit_str<E: de::Error>(self, _: &str) -> Result<Self::Value, E> {
            Err(E::custom(format!("expected {}, found a string", $what)))
        }
    };
    (@one $what:expr; seq) => {
        fn visit_seq<A: SeqAccess<'de>>(self, _: A) -> Result<Self::Value, A::Error> {
            Err(de::Error::custom(format!("expected {}, found an array", $what)))
        }
    };
    (@one $what:expr; map) => {
        fn visit_map<A: MapAccess<'de>>(self, _: A) -> Result<Self::Value, A::Error> {
            Err(de::Error::custom(format!("expected {}, found a table", $what)))
        }
    };
}

/// A finite number (a TOML integer or float), SI units as the key's doc says.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Num(pub f64);

impl Num {
    /// From an integer; i64 → f64 may round for |i| > 2^53 (not a meaningful SI value here).
    fn from_i64<E: de::Error>(v: i64) -> Result<Num, E> {
        Ok(Num(v as f64))
    }
}

struct NumVisitor;

impl<'de> Visitor<'de> for NumVisitor {
    type Value = Num;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a number")
    }
    fn visit_f64<E: de::Error>(self, v: f64) -> Result<Num, E> {
        if v.is_finite() {
            Ok(Num(v))
        } else {
            Err(E::custom(format!("not a finite number ({v})")))
        }
    }
    fn visit_i64<E: de::Error>(self, v: i64) -> Result<Num, E> {
        Num::from_i64(v)
    }
    fn visit_u64<E: de::Error>(self, v: u64) -> Result<Num, E> {
        Ok(Num(v as f64))
    }
    reject!("a number"; bool, str, seq, map);
}

impl<'de> Deserialize<'de> for Num {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(NumVisitor)
    }
}

/// An array of exactly `N` values of `T`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Arr<T, const N: usize>(pub [T; N]);

struct ArrVisitor<T, const N: usize>(std::marker::PhantomData<T>);

impl<'de, T: Deserialize<'de>, const N: usize> Visitor<'de> for ArrVisitor<T, N> {
    type Value = Arr<T, N>;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        write!(f, "an array of {N} elements")
    }
    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Self::Value, A::Error> {
        let mut v = Vec::with_capacity(N);
        while let Some(x) = seq.next_element::<T>()? {
            if v.len() == N {
                // Count the rest without keeping them (values of any type).
                let mut n = N + 1;
                while seq.next_element::<de::IgnoredAny>()?.is_some() {
                    n += 1;
                }
                return Err(de::Error::custom(format!(
                    "expected an array of {N} elements, found {n}"
                )));
            }
            v.push(x);
        }
        let n = v.len();
        v.try_into()
            .map(Arr)
            .map_err(|_| de::Error::custom(format!("expected an array of {N} elements, found {n}")))
    }
    reject!(format!("an array of {N} elements"); bool, int, float, str, map);
}

impl<'de, T: Deserialize<'de>, const N: usize> Deserialize<'de> for Arr<T, N> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(ArrVisitor::<T, N>(std::marker::PhantomData))
    }
}

/// `[a, b, c]`, finite numbers.
pub type Vec3 = Arr<Num, 3>;
/// Three points `[[..], [..], [..]]`.
pub type Points = Arr<Vec3, 3>;

impl Arr<Num, 3> {
    /// As a nalgebra vector.
    pub fn vector(&self) -> Vector3<f64> {
        Vector3::new(self.0[0].0, self.0[1].0, self.0[2].0)
    }
}

impl Arr<Vec3, 3> {
    /// As three nalgebra vectors.
    pub fn points(&self) -> [Vector3<f64>; 3] {
        std::array::from_fn(|i| self.0[i].vector())
    }
}

/// One element of an inertia array: a principal moment or a row of the 3×3 tensor.
enum InertiaItem {
    Moment(f64),
    Row(Vector3<f64>),
}

struct ItemVisitor;

impl<'de> Visitor<'de> for ItemVisitor {
    type Value = InertiaItem;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a number or an array of 3 numbers")
    }
    fn visit_f64<E: de::Error>(self, v: f64) -> Result<InertiaItem, E> {
        NumVisitor.visit_f64(v).map(|n| InertiaItem::Moment(n.0))
    }
    fn visit_i64<E: de::Error>(self, v: i64) -> Result<InertiaItem, E> {
        Ok(InertiaItem::Moment(v as f64))
    }
    fn visit_u64<E: de::Error>(self, v: u64) -> Result<InertiaItem, E> {
        Ok(InertiaItem::Moment(v as f64))
    }
    fn visit_seq<A: SeqAccess<'de>>(self, seq: A) -> Result<InertiaItem, A::Error> {
        ArrVisitor::<Num, 3>(std::marker::PhantomData)
            .visit_seq(seq)
            .map(|a| InertiaItem::Row(a.vector()))
    }
    reject!("a number or an array of 3 numbers"; bool, str, map);
}

impl<'de> Deserialize<'de> for InertiaItem {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(ItemVisitor)
    }
}

/// Inertia tensor about the COM (kg·m²): three principal values `[Ia, Ib, Ic]` (diagonal) or a
/// 3×3 array of rows. Physical validity is checked by [`super::check_inertia`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Inertia(pub Matrix3<f64>);

impl<'de> Deserialize<'de> for Inertia {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let a = Arr::<InertiaItem, 3>::deserialize(d)?;
        match &a.0 {
            [InertiaItem::Moment(x), InertiaItem::Moment(y), InertiaItem::Moment(z)] => {
                Ok(Inertia(Matrix3::from_diagonal(&Vector3::new(*x, *y, *z))))
            }
            [InertiaItem::Row(r0), InertiaItem::Row(r1), InertiaItem::Row(r2)] => {
                Ok(Inertia(Matrix3::from_rows(&[
                    r0.transpose(),
                    r1.transpose(),
                    r2.transpose(),
                ])))
            }
            _ => Err(de::Error::custom(
                "expected three principal moments [Ia, Ib, Ic] or a 3x3 array, found a mix",
            )),
        }
    }
}

/// A TOML integer (range checked by the validation pass).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Int(pub i64);

struct IntVisitor;

impl<'de> Visitor<'de> for IntVisitor {
    type Value = Int;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("an integer")
    }
    fn visit_i64<E: de::Error>(self, v: i64) -> Result<Int, E> {
        Ok(Int(v))
    }
    fn visit_u64<E: de::Error>(self, v: u64) -> Result<Int, E> {
        i64::try_from(v)
            .map(Int)
            .map_err(|_| E::custom(format!("integer {v} out of range")))
    }
    reject!("an integer"; bool, float, str, seq, map);
}

impl<'de> Deserialize<'de> for Int {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(IntVisitor)
    }
}

/// A TOML string.
#[derive(Debug, Clone, PartialEq)]
pub struct Text(pub String);

struct TextVisitor;

impl<'de> Visitor<'de> for TextVisitor {
    type Value = Text;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a string")
    }
    fn visit_str<E: de::Error>(self, v: &str) -> Result<Text, E> {
        Ok(Text(v.to_string()))
    }
    reject!("a string"; bool, int, float, seq, map);
}

impl<'de> Deserialize<'de> for Text {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(TextVisitor)
    }
}

/// A float in TOML syntax that reads back to the same bits (Rust's shortest round-trip
/// formatting; `nan`, `inf`, `-inf` for the non-finite values).
pub fn fmt_f64(x: f64) -> String {
    if x.is_nan() {
        "nan".into()
    } else if x.is_infinite() {
        if x > 0.0 {
            "inf".into()
        } else {
            "-inf".into()
        }
    } else {
        format!("{x:?}")
    }
}
