//! Leaf values: the XSD lexical forms of numbers, booleans, strings and unit enumerations.

use crate::types::{
    AngleUnit, CommandState, ForceUnit, GuardLimit, LengthUnit, StopCondition, TorqueUnit,
};

/// A value written as the text of a leaf element.
pub trait XmlValue: Sized {
    /// What the value is, for error messages (`xs:double`, `LengthUnitEnumType`, ...).
    const KIND: &'static str;
    /// The lexical form to write.
    fn to_xml(&self) -> String;
    /// Parse the element text; `None` when it is not a valid lexical form.
    fn from_xml(text: &str) -> Option<Self>;
}

impl XmlValue for f64 {
    const KIND: &'static str = "xs:double";

    /// Rust's `Display` is shortest-round-trip and never uses an exponent, so the text is
    /// valid as xs:double and as xs:decimal, and parses back to the same bits.
    fn to_xml(&self) -> String {
        if self.is_nan() {
            "NaN".into()
        } else if self.is_infinite() {
            if *self > 0.0 { "INF" } else { "-INF" }.into()
        } else {
            format!("{self}")
        }
    }

    fn from_xml(text: &str) -> Option<Self> {
        let t = text.trim();
        match t {
            "INF" | "+INF" => return Some(f64::INFINITY),
            "-INF" => return Some(f64::NEG_INFINITY),
            "NaN" => return Some(f64::NAN),
            _ => {}
        }
        // Rust also accepts "inf"/"nan"/"infinity", which xs:double does not.
        let lexical = !t.is_empty()
            && t.bytes()
                .all(|b| b.is_ascii_digit() || matches!(b, b'.' | b'-' | b'+' | b'e' | b'E'));
        if lexical { t.parse().ok() } else { None }
    }
}

impl XmlValue for i64 {
    const KIND: &'static str = "xs:long";
    fn to_xml(&self) -> String {
        self.to_string()
    }
    fn from_xml(text: &str) -> Option<Self> {
        text.trim().parse().ok()
    }
}

impl XmlValue for i32 {
    const KIND: &'static str = "xs:int";
    fn to_xml(&self) -> String {
        self.to_string()
    }
    fn from_xml(text: &str) -> Option<Self> {
        text.trim().parse().ok()
    }
}

impl XmlValue for bool {
    const KIND: &'static str = "xs:boolean";
    fn to_xml(&self) -> String {
        if *self { "true" } else { "false" }.into()
    }
    fn from_xml(text: &str) -> Option<Self> {
        match text.trim() {
            "true" | "1" => Some(true),
            "false" | "0" => Some(false),
            _ => None,
        }
    }
}

/// `xs:string` keeps its whitespace; token-typed fields are trimmed by the decoder instead.
impl XmlValue for String {
    const KIND: &'static str = "xs:string";
    fn to_xml(&self) -> String {
        self.clone()
    }
    fn from_xml(text: &str) -> Option<Self> {
        Some(text.to_owned())
    }
}

/// Implements [`XmlValue`] for a unit-like enum from its literal table.
macro_rules! enum_value {
    ($ty:ty, $kind:literal, $($variant:path => $lit:literal),+ $(,)?) => {
        impl XmlValue for $ty {
            const KIND: &'static str = $kind;
            fn to_xml(&self) -> String {
                match self { $($variant => $lit,)+ }.into()
            }
            fn from_xml(text: &str) -> Option<Self> {
                match text.trim() { $($lit => Some($variant),)+ _ => None }
            }
        }
    };
}

enum_value!(LengthUnit, "LengthUnitEnumType",
    LengthUnit::Meter => "meter", LengthUnit::Millimeter => "millimeter", LengthUnit::Inch => "inch");
enum_value!(AngleUnit, "AngleUnitEnumType",
    AngleUnit::Degree => "degree", AngleUnit::Radian => "radian");
enum_value!(ForceUnit, "ForceUnitEnumType",
    ForceUnit::Newton => "newton", ForceUnit::Pound => "pound", ForceUnit::Ounce => "ounce");
enum_value!(TorqueUnit, "TorqueUnitEnumType",
    TorqueUnit::NewtonMeter => "newtonMeter", TorqueUnit::FootPound => "footPound");
enum_value!(StopCondition, "StopConditionEnumType",
    StopCondition::Immediate => "Immediate", StopCondition::Fast => "Fast",
    StopCondition::Normal => "Normal");
enum_value!(GuardLimit, "GuardLimitEnumType",
    GuardLimit::OverMax => "OVER_MAX", GuardLimit::UnderMin => "UNDER_MIN",
    GuardLimit::IncreaseOverLimit => "INCREASE_OVER_LIMIT",
    GuardLimit::DecreaseBeyondLimit => "DECREASE_BEYOND_LIMIT");
enum_value!(CommandState, "CommandStateEnumType",
    CommandState::Done => "CRCL_Done", CommandState::Error => "CRCL_Error",
    CommandState::Working => "CRCL_Working", CommandState::Ready => "CRCL_Ready");
