//! The dependency rule of docs/architecture.md, checked on the sources: each module imports only
//! the layers below it (or its own), nothing below the CLI reads the environment or prints, and
//! `unsafe` stays in `src/vk/`.

use std::path::{Path, PathBuf};

/// The layers, lowest first; a module may use its own layer and those before it.
const LAYERS: &[&[&str]] = &[
    &["error"],
    &["model"],
    &["cpu"],
    &["grid"],
    &["vk"],
    &["shader"],
    &["kernels"],
    &["engine"],
    &["measured"],
    &["fit"],
    &["analysis"],
    &["io", "plot", "views"],
    &["serve"],
];

fn layer_of(module: &str) -> Option<usize> {
    LAYERS.iter().position(|l| l.contains(&module))
}

fn sources(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            sources(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The library's files with their top module (`src/engine/run.rs` → `engine`); the CLI is left out.
fn library_files() -> Vec<(String, PathBuf, String)> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    sources(&src, &mut files);
    files
        .into_iter()
        .filter_map(|p| {
            let rel = p.strip_prefix(&src).unwrap().to_string_lossy().into_owned();
            let top = rel.split('/').next()?.trim_end_matches(".rs").to_string();
            if top == "cli" || top == "main" {
                return None;
            }
            let text = std::fs::read_to_string(&p).unwrap();
            Some((top, p, text))
        })
        .collect()
}

/// Code lines: doc comments (whose examples may print) and line comments left out.
fn code_lines(text: &str) -> impl Iterator<Item = (usize, &str)> {
    text.lines()
        .enumerate()
        .filter(|(_, l)| !l.trim_start().starts_with("//"))
}

/// The top modules a file names through `crate::X`.
fn imports(text: &str) -> Vec<(usize, String)> {
    let mut out = Vec::new();
    for (n, line) in code_lines(text) {
        let mut rest = line;
        while let Some(i) = rest.find("crate::") {
            let after = &rest[i + 7..];
            let name: String = after
                .chars()
                .take_while(|c| c.is_alphanumeric() || *c == '_')
                .collect();
            out.push((n + 1, name));
            rest = &after[1..];
        }
        // `use crate::{a, b}` groups.
        if let Some(i) = line.find("crate::{") {
            for part in line[i + 8..].split(['{', ',', '}']) {
                let name: String = part
                    .trim()
                    .chars()
                    .take_while(|c| c.is_alphanumeric() || *c == '_')
                    .collect();
                if !name.is_empty() {
                    out.push((n + 1, name));
                }
            }
        }
    }
    out
}

#[test]
fn each_layer_imports_only_the_layers_below_it() {
    let mut bad = Vec::new();
    for (top, path, text) in library_files() {
        if top == "lib" {
            continue; // the crate root re-exports every layer
        }
        let own = layer_of(&top).unwrap_or_else(|| panic!("{top} is in no layer"));
        for (line, used) in imports(&text) {
            // Re-exports at the crate root (Error, Result, Material…) are the error and engine layers.
            let used_layer = match used.as_str() {
                "Error" | "Result" => 0,
                "Model" => layer_of("model").unwrap(),
                "Grid" => layer_of("grid").unwrap(),
                "Evaluator" | "Material" | "EvalOptions" | "Backend" | "DeviceArray" | "GpuRun"
                | "eval_cpu" | "rounded_dirs" | "try_eval_cpu" => layer_of("engine").unwrap(),
                m => match layer_of(m) {
                    Some(l) => l,
                    None => continue,
                },
            };
            if used_layer > own {
                bad.push(format!("{}:{line}: {top} uses {used}", path.display()));
            }
        }
    }
    assert!(
        bad.is_empty(),
        "dependency rule broken:\n{}",
        bad.join("\n")
    );
}

#[test]
fn nothing_below_the_cli_reads_the_environment_or_prints() {
    let mut bad = Vec::new();
    for (_, path, text) in library_files() {
        for (n, line) in code_lines(&text) {
            for banned in [
                "env::var",
                "var_os(",
                "println!",
                "eprintln!",
                "print!(",
                "eprint!(",
                "indicatif",
            ] {
                if line.contains(banned) {
                    bad.push(format!("{}:{}: {banned}", path.display(), n + 1));
                }
            }
        }
    }
    assert!(bad.is_empty(), "{}", bad.join("\n"));
}

#[test]
fn unsafe_lives_only_in_vk_with_a_safety_line() {
    for (top, path, text) in library_files() {
        let lines: Vec<&str> = text.lines().collect();
        for (i, line) in lines.iter().enumerate() {
            let code = line.split("//").next().unwrap_or("");
            if !(code.contains("unsafe {")
                || code.contains("unsafe fn")
                || code.contains("unsafe extern"))
            {
                continue;
            }
            assert!(
                top == "vk",
                "{}:{}: unsafe outside src/vk",
                path.display(),
                i + 1
            );
            let before = lines[i.saturating_sub(4)..i].join("\n");
            assert!(
                before.contains("SAFETY:") || code.contains("unsafe extern"),
                "{}:{}: unsafe without a // SAFETY: line",
                path.display(),
                i + 1
            );
        }
    }
}

#[test]
fn the_binary_is_a_thin_face() {
    let main =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("src/main.rs")).unwrap();
    assert!(
        main.lines().count() <= 150,
        "src/main.rs has {} lines",
        main.lines().count()
    );
}
