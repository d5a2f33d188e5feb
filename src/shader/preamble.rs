//! The one preamble builder: every `#define` a kernel is compiled with comes from a [`Preamble`],
//! and the pipeline caches (in memory and on disk) are keyed by a hash of the entry point and the
//! preamble's full text, so two variants can never share a pipeline by accident.

use std::fmt;
use std::hash::{Hash, Hasher};

use crate::model::VariantKey;

/// An ordered list of `#define NAME VALUE` lines (a flag has an empty value).
#[derive(Clone, Debug, Default, PartialEq, Eq, Hash)]
pub struct Preamble {
    lines: Vec<(String, String)>,
    /// Generated include files (a user BRDF's translated source), found before the embedded tree.
    sources: Vec<(String, String)>,
}

impl Preamble {
    /// An empty preamble.
    pub fn new() -> Preamble {
        Preamble::default()
    }

    /// The defines that select a variant's terms ([`VariantKey::defines`]).
    ///
    /// ```
    /// use vkbrdf::shader::Preamble;
    /// let key = vkbrdf::Model::preset("ue4").unwrap().variant_key();
    /// let p = Preamble::for_variant(&key);
    /// assert!(p.text().contains("#define NDF NDF_GGX\n"));
    /// ```
    pub fn for_variant(key: &VariantKey) -> Preamble {
        let mut p = Preamble::new();
        for (name, value) in key.defines() {
            p = p.define(name, value);
        }
        p
    }

    /// Adds `#define name value`.
    pub fn define(mut self, name: &str, value: impl fmt::Display) -> Preamble {
        self.lines.push((name.to_string(), value.to_string()));
        self
    }

    /// Adds `#define name 1` when `on`.
    pub fn flag(self, name: &str, on: bool) -> Preamble {
        if on { self.define(name, 1) } else { self }
    }

    /// Adds every line and source of `other`, after this one's.
    pub fn with(mut self, other: &Preamble) -> Preamble {
        self.lines.extend(other.lines.iter().cloned());
        self.sources.extend(other.sources.iter().cloned());
        self
    }

    /// Adds a generated include file `name` holding `text`; `#include "name"` finds it before the
    /// embedded tree.
    pub fn source(mut self, name: &str, text: impl Into<String>) -> Preamble {
        self.sources.push((name.to_string(), text.into()));
        self
    }

    /// The generated include file `name`.
    pub fn source_text(&self, name: &str) -> Option<&str> {
        self.sources
            .iter()
            .rev()
            .find(|(n, _)| n == name)
            .map(|(_, t)| t.as_str())
    }

    /// The defines and every generated source, whole: what a cache key hashes.
    pub fn identity(&self) -> String {
        let mut s = self.text();
        for (n, t) in &self.sources {
            s.push_str(&format!("//source {n} {}\n{t}", t.len()));
        }
        s
    }

    /// The `#define` lines inserted after `#version`.
    pub fn text(&self) -> String {
        self.lines
            .iter()
            .map(|(n, v)| format!("#define {n} {v}\n"))
            .collect()
    }

    /// Whether `name` is defined.
    pub fn defines(&self, name: &str) -> bool {
        self.lines.iter().any(|(n, _)| n == name)
    }

    /// The cache key of `entry` compiled with this preamble: a hash of both, whole.
    pub fn key(&self, entry: &str) -> u64 {
        let mut h = std::collections::hash_map::DefaultHasher::new();
        entry.hash(&mut h);
        self.identity().hash(&mut h);
        h.finish()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_key_follows_every_line() {
        let a = Preamble::new().define("A", 1);
        let b = Preamble::new().define("A", 2);
        assert_ne!(a.key("eval.comp"), b.key("eval.comp"));
        assert_ne!(a.key("eval.comp"), a.key("probe.comp"));
        assert_eq!(a.key("eval.comp"), a.clone().key("eval.comp"));
        assert_eq!(a.with(&b).text(), "#define A 1\n#define A 2\n");
        assert!(Preamble::new().flag("X", true).defines("X"));
        assert!(!Preamble::new().flag("X", false).defines("X"));
    }
}
