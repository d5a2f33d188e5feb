//! A user BRDF's GLSL made compilable by glslang at 4.50, in f32 as written or promoted to f64.
//!
//! BRDF Explorer compiles its files as desktop GLSL, so they lean on what desktop GLSL allows:
//! implicit int → float conversions, `bool` parameters used as conditions, and helpers that reuse
//! a built-in's name with another meaning (`vec3 reflect(vec3 I, vec3 N)` returning 2(I·N)N − I).
//! glslang rejects a redefined built-in, so such a helper is renamed `u_NAME` with every call to
//! it: the user's definition wins, as it does in BRDF Explorer.
//!
//! The f64 build is the same token stream with `float`/`vecN`/`matN` promoted to
//! `double`/`dvecN`/`dmatN`, every float literal widened to a double literal (its digits kept), and
//! the functions GLSL lacks at f64 (`exp`, `log`, `pow`, `sin`, …) routed to `math64.glsl`.
//! Whitespace and comments pass through untouched and a `#line` directive opens the shader text,
//! so compile errors carry the file's own line numbers.

use crate::error::{Error, Result};
use crate::model::user::UserBrdf;
use crate::model::user::UserKind;

/// Which precision a translation targets.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Precision {
    /// As written.
    F32,
    /// Promoted to double, transcendental functions from `math64.glsl`.
    F64,
}

/// The include name the user's translated source is compiled under.
pub const USER_INCLUDE: &str = "user/brdf.glsl";

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kind {
    Ident,
    Number,
    Punct,
    /// Whitespace and comments.
    Space,
}

#[derive(Clone, Debug)]
struct Tok {
    kind: Kind,
    text: String,
}

/// Built-ins GLSL has no f64 overload of: the f64 build calls `vkb_NAME` from `math64.glsl`.
/// (`inversesqrt` has one, but drivers may approximate it: 1/sqrt is correctly rounded twice.)
pub const MATH64: &[&str] = &[
    "exp",
    "log",
    "exp2",
    "log2",
    "pow",
    "sin",
    "cos",
    "tan",
    "asin",
    "acos",
    "atan",
    "sinh",
    "cosh",
    "tanh",
    "radians",
    "degrees",
    "inversesqrt",
];

fn tokenize(src: &str) -> Vec<Tok> {
    let b = src.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    let tok = |kind, s: &[u8]| Tok {
        kind,
        text: String::from_utf8_lossy(s).into_owned(),
    };
    while i < b.len() {
        let c = b[i];
        let start = i;
        if c.is_ascii_whitespace() {
            while i < b.len() && b[i].is_ascii_whitespace() {
                i += 1;
            }
            out.push(tok(Kind::Space, &b[start..i]));
        } else if c == b'/' && b.get(i + 1) == Some(&b'/') {
            while i < b.len() && b[i] != b'\n' {
                i += 1;
            }
            out.push(tok(Kind::Space, &b[start..i]));
        } else if c == b'/' && b.get(i + 1) == Some(&b'*') {
            i += 2;
            while i < b.len() && !(b[i] == b'*' && b.get(i + 1) == Some(&b'/')) {
                i += 1;
            }
            i = (i + 2).min(b.len());
            out.push(tok(Kind::Space, &b[start..i]));
        } else if c.is_ascii_alphabetic() || c == b'_' {
            while i < b.len() && (b[i].is_ascii_alphanumeric() || b[i] == b'_') {
                i += 1;
            }
            out.push(tok(Kind::Ident, &b[start..i]));
        } else if c.is_ascii_digit() || (c == b'.' && b.get(i + 1).is_some_and(u8::is_ascii_digit))
        {
            if c == b'0' && matches!(b.get(i + 1), Some(b'x') | Some(b'X')) {
                i += 2;
                while i < b.len() && b[i].is_ascii_hexdigit() {
                    i += 1;
                }
            } else {
                while i < b.len() && (b[i].is_ascii_digit() || b[i] == b'.') {
                    i += 1;
                }
                if i < b.len()
                    && (b[i] == b'e' || b[i] == b'E')
                    && (b.get(i + 1).is_some_and(u8::is_ascii_digit)
                        || (matches!(b.get(i + 1), Some(b'+') | Some(b'-'))
                            && b.get(i + 2).is_some_and(u8::is_ascii_digit)))
                {
                    i += 2;
                    while i < b.len() && b[i].is_ascii_digit() {
                        i += 1;
                    }
                }
            }
            // Suffixes: f, F, lf, LF, u, U.
            while i < b.len() && matches!(b[i], b'f' | b'F' | b'l' | b'L' | b'u' | b'U') {
                i += 1;
            }
            out.push(tok(Kind::Number, &b[start..i]));
        } else {
            // One byte, or a whole UTF-8 character (glslang reports it).
            i += 1;
            while i < b.len() && (b[i] & 0xc0) == 0x80 {
                i += 1;
            }
            out.push(tok(Kind::Punct, &b[start..i]));
        }
    }
    out
}

/// Whether a number token is a floating-point literal.
fn is_float_literal(t: &str) -> bool {
    !t.starts_with("0x")
        && !t.starts_with("0X")
        && (t.contains('.') || t.contains(['e', 'E']) || t.ends_with(['f', 'F']))
}

/// The names of the functions defined (or declared) at file scope.
fn defined_functions(toks: &[Tok]) -> Vec<String> {
    let mut depth = 0i32;
    let mut names = Vec::new();
    let sig: Vec<(usize, &Tok)> = toks
        .iter()
        .enumerate()
        .filter(|(_, t)| t.kind != Kind::Space)
        .collect();
    for w in 0..sig.len() {
        let t = sig[w].1;
        match t.text.as_str() {
            "{" => depth += 1,
            "}" => depth -= 1,
            _ => {}
        }
        if depth == 0
            && t.kind == Kind::Ident
            && w > 0
            && sig[w - 1].1.kind == Kind::Ident
            && sig.get(w + 1).is_some_and(|n| n.1.text == "(")
            && !["return", "else"].contains(&sig[w - 1].1.text.as_str())
        {
            names.push(t.text.clone());
        }
    }
    names
}

fn type_f64(name: &str) -> Option<String> {
    match name {
        "float" => Some("double".into()),
        "vec2" | "vec3" | "vec4" => Some(format!("d{name}")),
        n if n.starts_with("mat") && n[3..].chars().all(|c| c.is_ascii_digit() || c == 'x') => {
            Some(format!("d{n}"))
        }
        _ => None,
    }
}

/// A translated user source: the include text and what the translation renamed.
#[derive(Clone, Debug)]
pub struct Translation {
    /// The text compiled as [`USER_INCLUDE`].
    pub text: String,
    /// User helpers renamed because they redefine a built-in (`reflect` → `u_reflect`).
    pub renamed: Vec<String>,
}

/// Translates `brdf` for `prec`: the parameters as private globals loaded by
/// `vkb_load_params()` from the kernel's `VKB_P(i)`, the swept parameter set by
/// `vkb_set_sweep(v)`, then the shader text.
///
/// ```
/// use vkbrdf::model::user::UserBrdf;
/// use vkbrdf::shader::user::{Precision, translate};
/// let b = UserBrdf::parse("p.brdf", "analytic\n::begin parameters\nfloat n 1 100 10\n::end parameters\n\
///     ::begin shader\nvec3 reflect(vec3 I, vec3 N) { return 2*dot(I,N)*N - I; }\n\
///     vec3 BRDF(vec3 L, vec3 V, vec3 N, vec3 X, vec3 Y) { return vec3(pow(max(0, dot(reflect(L,N),V)), n) * 0.5); }\n\
///     ::end shader\n").unwrap();
/// let t = translate(&b, None, Precision::F64).unwrap();
/// assert_eq!(t.renamed, ["reflect"]);
/// assert!(t.text.contains("dvec3 u_reflect(dvec3 I, dvec3 N)"));
/// assert!(t.text.contains("vkb_pow(max(0, dot(u_reflect(L,N),V)), n) * 0.5LF"));
/// ```
pub fn translate(brdf: &UserBrdf, sweep: Option<usize>, prec: Precision) -> Result<Translation> {
    let toks = tokenize(&brdf.shader);
    let defined = defined_functions(&toks);
    let bad = |what: String| Error::invalid(format!("{}: {what}", brdf.path));
    if !defined.iter().any(|n| n == "BRDF") {
        return Err(bad(
            "no `vec3 BRDF(vec3 L, vec3 V, vec3 N, vec3 X, vec3 Y)` function in the shader".into(),
        ));
    }
    if defined.iter().any(|n| n == "main") {
        return Err(bad(
            "the shader defines main(): vkbrdf supplies the kernel, the file only BRDF()".into(),
        ));
    }
    if let Some(t) = toks
        .iter()
        .find(|t| t.kind == Kind::Ident && t.text.starts_with("vkb_"))
    {
        return Err(bad(format!(
            "identifier `{}`: the prefix vkb_ is reserved for vkbrdf's generated code",
            t.text
        )));
    }
    let mut renamed: Vec<String> = defined
        .iter()
        .filter(|n| crate::model::user::BUILTIN_FUNCTIONS.contains(&n.as_str()))
        .cloned()
        .collect();
    renamed.sort();
    renamed.dedup();
    let f64 = prec == Precision::F64;
    let body = rewrite(&toks, &renamed, f64);
    let (real, vec3) = if f64 {
        ("double", "dvec3")
    } else {
        ("float", "vec3")
    };
    let mut text = format!("// {} ({prec:?}), translated by vkbrdf\n", brdf.path);
    let mut load = String::new();
    let mut k = 0usize;
    for p in &brdf.params {
        match p.kind {
            UserKind::Float { .. } => {
                text += &format!("{real} {};\n", p.name);
                load += &format!("    {} = VKB_P({k});\n", p.name);
                k += 1;
            }
            UserKind::Color => {
                text += &format!("{vec3} {};\n", p.name);
                load += &format!(
                    "    {} = {vec3}(VKB_P({}), VKB_P({}), VKB_P({}));\n",
                    p.name,
                    k,
                    k + 1,
                    k + 2
                );
                k += 3;
            }
            UserKind::Bool => {
                text += &format!("bool {};\n", p.name);
                load += &format!("    {} = VKB_P({k}) != 0.0;\n", p.name);
                k += 1;
            }
        }
    }
    text += &format!("void vkb_load_params() {{\n{load}}}\n");
    let set = sweep
        .and_then(|i| brdf.params.get(i))
        .map(|p| format!("{} = v;", p.name))
        .unwrap_or_default();
    text += &format!("void vkb_set_sweep({real} v) {{ {set} }}\n");
    text += &format!("#line {}\n", brdf.first_line);
    text += &body;
    Ok(Translation { text, renamed })
}

/// Any GLSL source promoted to f64 as a user file's f64 build is: `float`/`vecN`/`matN` to
/// `double`/`dvecN`/`dmatN`, float literals widened, the functions GLSL lacks at f64 routed to
/// `math64.glsl`. The catalogue's own `shaders/brdf/` tree is built so for its f64 GPU kernel.
///
/// ```
/// let s = vkbrdf::shader::user::promote_f64("float f(vec3 v) { return exp(v.x * 0.5); }");
/// assert_eq!(s, "double f(dvec3 v) { return vkb_exp(v.x * 0.5LF); }");
/// ```
pub fn promote_f64(src: &str) -> String {
    rewrite(&tokenize(src), &[], true)
}

/// The token stream written back: helpers in `renamed` as `u_NAME`, a `#version` line dropped (its
/// newline kept for the line count), and with `f64` the types, float literals and functions GLSL
/// lacks at f64 promoted. Whitespace and comments pass through; a `.field` is never rewritten.
fn rewrite(toks: &[Tok], renamed: &[String], f64: bool) -> String {
    let mut out = String::with_capacity(toks.iter().map(|t| t.text.len()).sum::<usize>() * 5 / 4);
    let mut prev_sig: Option<&Tok> = None;
    let mut skip_line = false;
    for t in toks {
        if skip_line {
            if t.kind == Kind::Space && t.text.contains('\n') {
                skip_line = false;
                out.push_str(&t.text[t.text.find('\n').unwrap_or(0)..]);
            }
            continue;
        }
        let after_dot = prev_sig.is_some_and(|p| p.text == ".");
        match t.kind {
            Kind::Ident if t.text == "version" && prev_sig.is_some_and(|p| p.text == "#") => {
                // Drop the `#` already written.
                if let Some(pos) = out.rfind('#') {
                    out.truncate(pos);
                }
                skip_line = true;
            }
            Kind::Ident if !after_dot && renamed.contains(&t.text) => {
                out.push_str("u_");
                out.push_str(&t.text);
            }
            Kind::Ident if f64 && !after_dot && type_f64(&t.text).is_some() => {
                out.push_str(&type_f64(&t.text).unwrap_or_default());
            }
            Kind::Ident if f64 && !after_dot && MATH64.contains(&t.text.as_str()) => {
                out.push_str("vkb_");
                out.push_str(&t.text);
            }
            Kind::Number if f64 && is_float_literal(&t.text) => {
                out.push_str(t.text.trim_end_matches(['f', 'F', 'l', 'L']));
                out.push_str("LF");
            }
            _ => out.push_str(&t.text),
        }
        if t.kind != Kind::Space {
            prev_sig = Some(t);
        }
    }
    out
}

/// A glslang log about [`USER_INCLUDE`] rewritten in the file's terms: `PATH:LINE: message —
/// `the line``, one line per error.
pub fn map_log(brdf: &UserBrdf, log: &str) -> String {
    let lines: Vec<&str> = brdf.shader.lines().collect();
    let mut out = Vec::new();
    for l in log
        .split(['\n', '|'])
        .map(str::trim)
        .filter(|l| !l.is_empty())
    {
        let Some(at) = l.find(USER_INCLUDE) else {
            continue;
        };
        let rest = &l[at + USER_INCLUDE.len()..];
        let Some((num, msg)) = rest.trim_start_matches(':').split_once(':') else {
            continue;
        };
        let Ok(n) = num.trim().parse::<usize>() else {
            continue;
        };
        let msg = msg.trim().trim_start_matches("error:").trim();
        let src = n
            .checked_sub(brdf.first_line)
            .and_then(|i| lines.get(i))
            .map(|s| format!(" — `{}`", s.trim()))
            .unwrap_or_default();
        out.push(format!("{}:{n}: {msg}{src}", brdf.path));
    }
    if out.is_empty() {
        log.trim().to_string()
    } else {
        out.join("; ")
    }
}

/// The message of a user file whose compiled module declares a resource ([`super::reflect::FOREIGN`]):
/// `PATH:LINE: …` at the first line of the file that names the variable, and the rule.
pub fn explain_foreign(brdf: &UserBrdf, log: &str) -> String {
    let what = log
        .find(super::reflect::FOREIGN)
        .map_or(log, |at| &log[at..])
        .trim();
    let name = what.split('`').nth(1).unwrap_or("");
    let line = (!name.is_empty())
        .then(|| {
            brdf.shader.lines().position(|l| {
                l.split(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
                    .any(|w| w == name)
            })
        })
        .flatten()
        .map_or_else(String::new, |i| format!(":{}", brdf.first_line + i));
    format!(
        "{}{line}: {what}: a user shader declares the BRDF and its helpers only (no bindings, buffers, images, samplers, shared memory or push constants; docs/user-brdf.md)",
        brdf.path
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn brdf(shader: &str) -> UserBrdf {
        UserBrdf::parse(
            "t.brdf",
            &format!(
                "analytic\n::begin parameters\ncolor c 1 1 1\nbool b 1\n::end parameters\n::begin shader\n{shader}::end shader\n"
            ),
        )
        .unwrap()
    }

    #[test]
    fn literals_widen_and_keep_their_digits() {
        let b = brdf(
            "const float PI = 3.14159265358979323846;\nvec3 BRDF(vec3 L, vec3 V, vec3 N, vec3 X, vec3 Y) { return vec3(1e-3f + .5 + 2. + 1) * 0x10; }\n",
        );
        let t = translate(&b, None, Precision::F64).unwrap().text;
        assert!(
            t.contains("const double PI = 3.14159265358979323846LF;"),
            "{t}"
        );
        assert!(t.contains("dvec3(1e-3LF + .5LF + 2.LF + 1) * 0x10"), "{t}");
        let t32 = translate(&b, None, Precision::F32).unwrap().text;
        assert!(t32.contains("vec3(1e-3f + .5 + 2. + 1)"));
    }

    #[test]
    fn fields_and_comments_pass_through() {
        let b = brdf(
            "// float exp\nstruct S { float pow; };\nvec3 BRDF(vec3 L, vec3 V, vec3 N, vec3 X, vec3 Y) { S s; s.pow = exp(1.0); return vec3(s.pow); }\n",
        );
        let t = translate(&b, None, Precision::F64).unwrap().text;
        assert!(t.contains("// float exp\n"));
        assert!(t.contains("s.pow = vkb_exp(1.0LF)"), "{t}");
    }

    #[test]
    fn parameters_become_globals_and_the_sweep_setter() {
        let b =
            brdf("vec3 BRDF(vec3 L, vec3 V, vec3 N, vec3 X, vec3 Y) { return b ? c : vec3(0); }\n");
        let t = translate(&b, None, Precision::F32).unwrap().text;
        assert!(t.contains("vec3 c;\nbool b;\n"));
        assert!(t.contains("c = vec3(VKB_P(0), VKB_P(1), VKB_P(2));"));
        assert!(t.contains("b = VKB_P(3) != 0.0;"));
        assert!(t.contains("#line 7\n"));
    }

    #[test]
    fn refuses_what_cannot_compile() {
        let no_brdf = brdf("vec3 brdf(vec3 L) { return L; }\n");
        assert!(
            translate(&no_brdf, None, Precision::F32)
                .unwrap_err()
                .to_string()
                .contains("no `vec3 BRDF")
        );
        let main = brdf(
            "void main() {}\nvec3 BRDF(vec3 L, vec3 V, vec3 N, vec3 X, vec3 Y) { return L; }\n",
        );
        assert!(translate(&main, None, Precision::F32).is_err());
        let reserved =
            brdf("float vkb_x;\nvec3 BRDF(vec3 L, vec3 V, vec3 N, vec3 X, vec3 Y) { return L; }\n");
        assert!(
            translate(&reserved, None, Precision::F32)
                .unwrap_err()
                .to_string()
                .contains("reserved")
        );
    }

    #[test]
    fn logs_map_to_file_lines() {
        let b = brdf("vec3 BRDF(vec3 L, vec3 V, vec3 N, vec3 X, vec3 Y) {\n  return oops;\n}\n");
        let log = "user/brdf.glsl:8: error: 'oops' : undeclared identifier\n1 error generated.";
        assert_eq!(
            map_log(&b, log),
            "t.brdf:8: 'oops' : undeclared identifier — `return oops;`"
        );
    }
}
