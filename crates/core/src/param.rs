//! The parameter registry: every configurable value has a name, a type with bounds, a default,
//! a unit and a help text. Scenario files and `--set` both go through [`Registry::resolve`], so
//! a wrong key or value is caught once, with a message that names the key, the bounds and the
//! nearest valid key (the "configurables" of LpzRobots' selforg).

use std::collections::BTreeMap;
use std::fmt;

use serde::Serialize;

use crate::error::Error;
use crate::suggest::nearest;

/// A parameter value as written in a scenario file.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub enum Value {
    /// A number (integers are numbers too).
    Num(f64),
    /// A flag.
    Bool(bool),
    /// A word from a fixed set, or free text.
    Text(String),
}

impl fmt::Display for Value {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Value::Num(x) => write!(f, "{x}"),
            Value::Bool(b) => write!(f, "{b}"),
            Value::Text(s) => write!(f, "\"{s}\""),
        }
    }
}

/// The type and bounds of a parameter.
#[derive(Debug, Clone, PartialEq)]
pub enum Kind {
    /// A real number in `[min, max]`.
    Num {
        /// Smallest accepted value.
        min: f64,
        /// Largest accepted value.
        max: f64,
    },
    /// An integer in `[min, max]`.
    Int {
        /// Smallest accepted value.
        min: i64,
        /// Largest accepted value.
        max: i64,
    },
    /// `true` or `false`.
    Bool,
    /// One of a fixed set of words.
    Choice(&'static [&'static str]),
    /// A file's path (non-empty text; whether the file exists is the reader's to say).
    Path,
}

impl Kind {
    fn describe(&self) -> String {
        match self {
            Kind::Num { min, max } => format!("a number in [{min}, {max}]"),
            Kind::Int { min, max } => format!("an integer in [{min}, {max}]"),
            Kind::Bool => "true or false".into(),
            Kind::Choice(c) => format!("one of {}", c.join(", ")),
            Kind::Path => "a file's path in quotes".into(),
        }
    }

    fn check(&self, key: &str, v: &Value) -> Result<Value, Error> {
        let bad = || Error::BadValue {
            key: key.to_string(),
            value: v.to_string(),
            expected: self.describe(),
        };
        match (self, v) {
            (Kind::Num { min, max }, Value::Num(x)) if x.is_finite() && x >= min && x <= max => {
                Ok(v.clone())
            }
            (Kind::Int { min, max }, Value::Num(x))
                if x.fract() == 0.0 && *x >= *min as f64 && *x <= *max as f64 =>
            {
                Ok(v.clone())
            }
            (Kind::Bool, Value::Bool(_)) => Ok(v.clone()),
            (Kind::Choice(c), Value::Text(s)) if c.contains(&s.as_str()) => Ok(v.clone()),
            (Kind::Path, Value::Text(s)) if !s.trim().is_empty() => Ok(v.clone()),
            _ => Err(bad()),
        }
    }
}

/// One declared parameter.
#[derive(Debug, Clone)]
pub struct ParamSpec {
    /// Key in the scenario table.
    pub name: &'static str,
    /// Type and bounds.
    pub kind: Kind,
    /// Value used when the key is absent.
    pub default: Value,
    /// SI unit, `"1"` if dimensionless, `""` for words and flags.
    pub unit: &'static str,
    /// One sentence for `somalab params`.
    pub help: &'static str,
    /// A compatibility key translated into canonical ones: it has no default and appears in
    /// resolved parameters only when given.
    pub translated: bool,
}

impl ParamSpec {
    /// A real-valued parameter.
    pub fn num(
        name: &'static str,
        default: f64,
        min: f64,
        max: f64,
        unit: &'static str,
        help: &'static str,
    ) -> Self {
        Self {
            name,
            kind: Kind::Num { min, max },
            default: Value::Num(default),
            unit,
            help,
            translated: false,
        }
    }

    /// An integer parameter.
    pub fn int(
        name: &'static str,
        default: i64,
        min: i64,
        max: i64,
        unit: &'static str,
        help: &'static str,
    ) -> Self {
        Self {
            name,
            kind: Kind::Int { min, max },
            default: Value::Num(default as f64),
            unit,
            help,
            translated: false,
        }
    }

    /// A flag.
    pub fn flag(name: &'static str, default: bool, help: &'static str) -> Self {
        Self {
            name,
            kind: Kind::Bool,
            default: Value::Bool(default),
            unit: "",
            help,
            translated: false,
        }
    }

    /// A choice among words; the first listed need not be the default.
    pub fn choice(
        name: &'static str,
        default: &'static str,
        choices: &'static [&'static str],
        help: &'static str,
    ) -> Self {
        Self {
            name,
            kind: Kind::Choice(choices),
            default: Value::Text(default.to_string()),
            unit: "",
            help,
            translated: false,
        }
    }

    /// A file's path; `default` may be empty, meaning "none given" (the reader says what it
    /// needs).
    pub fn path(name: &'static str, default: &'static str, help: &'static str) -> Self {
        Self {
            name,
            kind: Kind::Path,
            default: Value::Text(default.to_string()),
            unit: "",
            help,
            translated: false,
        }
    }

    /// Marks the parameter as a translated compatibility key (see [`ParamSpec::translated`]).
    pub fn translated(mut self) -> Self {
        self.translated = true;
        self
    }

    /// The same parameter holding `value` as its default (a live parameter's value now).
    pub fn with_value(mut self, value: Value) -> Self {
        self.default = value;
        self
    }

    /// How the bounds read in help and errors.
    pub fn describe_kind(&self) -> String {
        self.kind.describe()
    }
}

/// An accepted alternative name for a parameter (DEP-RL's or LpzRobots' spelling).
#[derive(Debug, Clone)]
pub struct Alias {
    /// The alternative key.
    pub alias: &'static str,
    /// The canonical key it stands for.
    pub canonical: &'static str,
    /// What differs in meaning, if anything.
    pub note: &'static str,
}

/// The parameters of one body, brain or section.
#[derive(Debug, Clone, Default)]
pub struct Registry {
    /// Section name used in messages (`brain`, `body` …).
    pub section: String,
    /// Declared parameters, in display order.
    pub specs: Vec<ParamSpec>,
    /// Accepted alternative names.
    pub aliases: Vec<Alias>,
}

impl Registry {
    /// An empty registry for a section.
    pub fn new(section: impl Into<String>) -> Self {
        Self {
            section: section.into(),
            specs: Vec::new(),
            aliases: Vec::new(),
        }
    }

    /// Adds a parameter.
    pub fn with(mut self, spec: ParamSpec) -> Self {
        self.specs.push(spec);
        self
    }

    /// Adds an alias.
    pub fn alias(
        mut self,
        alias: &'static str,
        canonical: &'static str,
        note: &'static str,
    ) -> Self {
        self.aliases.push(Alias {
            alias,
            canonical,
            note,
        });
        self
    }

    /// The spec of a key (canonical or alias).
    pub fn spec(&self, key: &str) -> Option<&ParamSpec> {
        let canonical = self
            .aliases
            .iter()
            .find(|a| a.alias == key)
            .map(|a| a.canonical)
            .unwrap_or(key);
        self.specs.iter().find(|s| s.name == canonical)
    }

    fn unknown(&self, key: &str) -> Error {
        let names = self
            .specs
            .iter()
            .map(|s| s.name)
            .chain(self.aliases.iter().map(|a| a.alias));
        Error::UnknownKey {
            section: self.section.clone(),
            key: key.to_string(),
            suggestion: nearest(key, names),
        }
    }

    /// Checks one key and value, returning the canonical key and the checked value.
    pub fn check(&self, key: &str, value: &Value) -> Result<(&'static str, Value), Error> {
        let spec = self.spec(key).ok_or_else(|| self.unknown(key))?;
        let full = format!("{}.{}", self.section, key);
        Ok((spec.name, spec.kind.check(&full, value)?))
    }

    /// Resolves the given values against the registry: every key checked, every default filled.
    pub fn resolve(&self, given: &BTreeMap<String, Value>) -> Result<Params, Error> {
        let mut values = BTreeMap::new();
        for spec in self.specs.iter().filter(|s| !s.translated) {
            values.insert(spec.name.to_string(), spec.default.clone());
        }
        let mut seen: BTreeMap<&str, &str> = BTreeMap::new();
        for (key, value) in given {
            let (canonical, v) = self.check(key, value)?;
            if let Some(first) = seen.insert(canonical, key) {
                return Err(Error::BadValue {
                    key: format!("{}.{}", self.section, key),
                    value: value.to_string(),
                    expected: format!(
                        "only one of `{first}` and `{key}` (they are the same parameter)"
                    ),
                });
            }
            values.insert(canonical.to_string(), v);
        }
        Ok(Params {
            section: self.section.clone(),
            values,
        })
    }
}

/// Resolved parameter values; every declared key is present.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Params {
    /// Section name, for messages.
    #[serde(skip)]
    pub section: String,
    /// Canonical key → value.
    #[serde(flatten)]
    pub values: BTreeMap<String, Value>,
}

impl Params {
    /// The value of `key` as a `T`: an error, never a default, when the key is not declared
    /// with that type. Kinds read their parameters through [`typed_params!`] structs instead.
    pub fn get<T: FromValue>(&self, key: &str) -> Result<T, Error> {
        T::from_param(self, key)
    }

    /// A derived check failure for this section (e.g. two values that conflict).
    pub fn invalid(&self, key: &str, expected: impl Into<String>) -> Error {
        Error::BadValue {
            key: format!("{}.{}", self.section, key),
            value: self
                .values
                .get(key)
                .map(|v| v.to_string())
                .unwrap_or_default(),
            expected: expected.into(),
        }
    }
}

/// A Rust value read from a resolved parameter; the registry has already checked its type and
/// bounds, so a failure here is a mismatch between a declaration and its field type.
pub trait FromValue: Sized {
    /// The value of `key` in `p`.
    fn from_param(p: &Params, key: &str) -> Result<Self, Error>;
}

fn undeclared(p: &Params, key: &str, want: &str) -> Error {
    Error::Other(format!(
        "parameter `{}.{key}` is not a declared {want} (a declaration and its field disagree)",
        p.section
    ))
}

impl FromValue for f64 {
    fn from_param(p: &Params, key: &str) -> Result<Self, Error> {
        match p.values.get(key) {
            Some(Value::Num(x)) => Ok(*x),
            _ => Err(undeclared(p, key, "number")),
        }
    }
}

impl FromValue for i64 {
    fn from_param(p: &Params, key: &str) -> Result<Self, Error> {
        match p.values.get(key) {
            Some(Value::Num(x)) if x.fract() == 0.0 => Ok(*x as i64),
            _ => Err(undeclared(p, key, "integer")),
        }
    }
}

impl FromValue for usize {
    fn from_param(p: &Params, key: &str) -> Result<Self, Error> {
        match p.values.get(key) {
            Some(Value::Num(x)) if x.fract() == 0.0 && *x >= 0.0 => Ok(*x as usize),
            _ => Err(undeclared(p, key, "count")),
        }
    }
}

impl FromValue for bool {
    fn from_param(p: &Params, key: &str) -> Result<Self, Error> {
        match p.values.get(key) {
            Some(Value::Bool(b)) => Ok(*b),
            _ => Err(undeclared(p, key, "flag")),
        }
    }
}

impl FromValue for String {
    fn from_param(p: &Params, key: &str) -> Result<Self, Error> {
        match p.values.get(key) {
            Some(Value::Text(s)) => Ok(s.clone()),
            _ => Err(undeclared(p, key, "word")),
        }
    }
}

/// Declares a kind's parameters once, as a typed struct: each field is a parameter whose key is
/// the field's name, so code reads `p.kappa` and a mistyped key does not compile. It generates
/// `registry()` (the [`Registry`] with every spec, in declaration order) and
/// `from_params(&Params)` (the checked values, read once, in the style of linfa's
/// `params → ValidParams`).
///
/// ```
/// somalab_core::typed_params! {
///     /// A damped spring.
///     pub struct SpringParams in "body" {
///         stiffness: f64 = num(100.0, 0.0, 1e6, "N/m"), "spring rate k";
///         modes: i64 = int(1, 1, 8, "1"), "how many modes";
///         damped: bool = flag(true), "viscous damping on";
///         mount: String = choice("hanging", &["hanging", "upright"]), "base on top or bottom";
///     }
/// }
/// let p = SpringParams::registry().resolve(&Default::default()).unwrap();
/// let s = SpringParams::from_params(&p).unwrap();
/// assert_eq!((s.stiffness, s.modes, s.damped, s.mount.as_str()), (100.0, 1, true, "hanging"));
/// ```
#[macro_export]
macro_rules! typed_params {
    (
        $(#[$meta:meta])*
        $vis:vis struct $name:ident in $section:literal {
            $( $field:ident : $ty:ty = $ctor:ident ( $($arg:expr),* $(,)? ) , $help:literal ; )*
        }
    ) => {
        $(#[$meta])*
        #[derive(Debug, Clone, PartialEq)]
        $vis struct $name {
            $( #[doc = $help] pub $field: $ty, )*
        }

        impl $name {
            /// The parameters' registry: names, defaults, bounds, units and help.
            pub fn registry() -> $crate::Registry {
                let mut r = $crate::Registry::new($section);
                r.specs = Self::specs();
                r
            }

            /// The specs alone, in declaration order, to add to a larger registry.
            pub fn specs() -> Vec<$crate::ParamSpec> {
                vec![ $( $crate::ParamSpec::$ctor(stringify!($field), $($arg,)* $help), )* ]
            }

            /// The checked values of resolved parameters (from [`Self::registry`]).
            pub fn from_params(p: &$crate::Params) -> Result<Self, $crate::Error> {
                Ok(Self {
                    $( $field: <$ty as $crate::param::FromValue>::from_param(p, stringify!($field))?, )*
                })
            }
        }
    };
}

#[cfg(test)]
mod tests {
    use super::*;

    fn reg() -> Registry {
        Registry::new("brain")
            .with(ParamSpec::num("kappa", 0.5, 0.0, 100.0, "1", "gain"))
            .with(ParamSpec::int(
                "tau_ticks",
                100,
                1,
                100_000,
                "ticks",
                "memory",
            ))
            .with(ParamSpec::choice(
                "normalization",
                "per_neuron",
                &["per_neuron", "global"],
                "norm",
            ))
            .alias("synboost", "kappa", "lpzrobots: gain is 0.3·synboost")
    }

    #[test]
    fn defaults_fill_and_values_check() {
        let mut g = BTreeMap::new();
        g.insert("kappa".to_string(), Value::Num(0.3));
        let p = reg().resolve(&g).unwrap();
        assert_eq!(p.get::<f64>("kappa").unwrap(), 0.3);
        assert_eq!(p.get::<i64>("tau_ticks").unwrap(), 100);
        assert_eq!(p.get::<String>("normalization").unwrap(), "per_neuron");
        // A key that is not declared is an error, not a NaN, 0 or "".
        assert!(p.get::<f64>("kapa").is_err());
        assert!(p.get::<String>("kappa").is_err());
    }

    #[test]
    fn unknown_key_names_nearest() {
        let mut g = BTreeMap::new();
        g.insert("kapa".to_string(), Value::Num(0.3));
        let e = reg().resolve(&g).unwrap_err().to_string();
        assert!(e.contains("`kapa`") && e.contains("`kappa`"), "{e}");
    }

    #[test]
    fn out_of_range_names_bounds() {
        let mut g = BTreeMap::new();
        g.insert("kappa".to_string(), Value::Num(-1.0));
        let e = reg().resolve(&g).unwrap_err().to_string();
        assert!(e.contains("brain.kappa") && e.contains("[0, 100]"), "{e}");
        g.insert("kappa".to_string(), Value::Num(f64::NAN));
        assert!(reg().resolve(&g).is_err());
    }

    #[test]
    fn alias_resolves_and_conflicts() {
        let mut g = BTreeMap::new();
        g.insert("synboost".to_string(), Value::Num(2.0));
        assert_eq!(reg().resolve(&g).unwrap().get::<f64>("kappa").unwrap(), 2.0);
        g.insert("kappa".to_string(), Value::Num(1.0));
        assert!(reg().resolve(&g).is_err());
    }

    #[test]
    fn int_rejects_fraction_and_choice_rejects_word() {
        let mut g = BTreeMap::new();
        g.insert("tau_ticks".to_string(), Value::Num(1.5));
        assert!(reg().resolve(&g).is_err());
        let mut g = BTreeMap::new();
        g.insert("normalization".to_string(), Value::Text("l2".into()));
        let e = reg().resolve(&g).unwrap_err().to_string();
        assert!(e.contains("per_neuron, global"), "{e}");
    }
}
