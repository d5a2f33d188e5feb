//! Hostile and careless inputs, second round: user shaders that declare resources, include files,
//! carry NUL bytes or grow the compiler without bound; sizes over the memory budget; outputs that
//! would overwrite the files a run reads; flags that apply to nothing; χ² with no degrees of
//! freedom. Each is refused with one line and a non-zero exit (or, where the input is valid,
//! evaluated), and the process never dies of it.

mod common;

use std::path::Path;
use std::process::{Command, Output};

fn vkbrdf_in(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_vkbrdf"))
        .current_dir(dir)
        .env("VKBRDF_NO_CACHE", "1")
        .args(args)
        .output()
        .unwrap()
}

fn err(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Refused: exit 1 (not a signal, not a panic's 101), one line naming `what`.
fn refused(o: &Output, what: &str) {
    let e = err(o);
    assert_eq!(o.status.code(), Some(1), "exit status {:?}: {e}", o.status);
    assert_eq!(e.trim().lines().count(), 1, "one line: {e}");
    assert!(e.contains(what), "`{what}` in: {e}");
}

const SMALL: [&str; 6] = [
    "--theta-i",
    "0:90:4",
    "--theta-o",
    "0:90:4",
    "--phi",
    "0:360:4",
];

/// A BRDF Explorer file with one parameter `k` and `shader` as its shader section.
fn file(dir: &Path, name: &str, shader: &str) -> String {
    std::fs::write(
        dir.join(name),
        format!(
            "analytic\n::begin parameters\nfloat k 0 2 1\n::end parameters\n::begin shader\n{shader}::end shader\n"
        ),
    )
    .unwrap();
    name.to_string()
}

const BRDF: &str = "vec3 BRDF(vec3 L, vec3 V, vec3 N, vec3 X, vec3 Y)";

fn eval(dir: &Path, model: &str) -> Output {
    let mut args = vec!["eval", "--model", model, "--out", "o.npy"];
    args.extend(SMALL);
    vkbrdf_in(dir, &args)
}

#[test]
fn a_user_shader_that_declares_a_resource_is_refused_before_the_driver() {
    if common::evaluator().is_none() {
        return;
    }
    let d = tempfile::tempdir().unwrap();
    for (name, decl, body, what) in [
        (
            "tex.brdf",
            "layout(binding = 3) uniform sampler2D t;",
            "texture(t, vec2(0.5)).rgb * k",
            "`t` (a sampler or image)",
        ),
        (
            "img.brdf",
            "layout(binding = 5, rgba32f) uniform image2D im;",
            "imageLoad(im, ivec2(0)).rgb * k",
            "`im` (a sampler or image)",
        ),
        (
            "shared.brdf",
            "shared float sh[64];",
            "vec3(sh[0] * k)",
            "`sh` (shared memory)",
        ),
        (
            "buf.brdf",
            "layout(std430, binding = 1) buffer B { float b[]; };",
            "vec3(b[0] * k)",
            "`B` (a buffer)",
        ),
        (
            "unused.brdf",
            "layout(std430, binding = 7) buffer U { float u[]; };",
            "vec3(k)",
            "`U` (a buffer)",
        ),
    ] {
        let f = file(
            d.path(),
            name,
            &format!("{decl}\n{BRDF} {{ return {body}; }}\n"),
        );
        let o = eval(d.path(), &f);
        // file:line of the declaration (the shader starts on line 6).
        refused(&o, &format!("{name}:6: declares a resource"));
        assert!(err(&o).contains(what), "{name}: {}", err(&o));
    }
}

#[test]
fn a_user_file_cannot_include_and_nul_bytes_are_refused() {
    let d = tempfile::tempdir().unwrap();
    for inc in ["user/brdf.glsl", "self.brdf", "../eval.comp"] {
        let f = file(
            d.path(),
            "self.brdf",
            &format!("#include \"{inc}\"\n{BRDF} {{ return vec3(k); }}\n"),
        );
        refused(&eval(d.path(), &f), "cannot include other files");
    }
    std::fs::write(
        d.path().join("nul.brdf"),
        "analytic\n::begin shader\nvec3 BRDF(vec3 L, vec3 V, vec3 N, vec3 X, vec3 Y) { return vec3(1\0); }\n::end shader\n",
    )
    .unwrap();
    refused(&eval(d.path(), "nul.brdf"), "nul.brdf:3: a NUL byte");
}

#[test]
fn a_byte_order_mark_is_read_and_declared_defaults_are_enforced() {
    let d = tempfile::tempdir().unwrap();
    let shader = format!("::begin shader\n{BRDF} {{ return vec3(k); }}\n::end shader\n");
    std::fs::write(
        d.path().join("bom.brdf"),
        format!("\u{feff}analytic\n::begin parameters\nfloat k 0 2 1\n::end parameters\n{shader}"),
    )
    .unwrap();
    let o = vkbrdf_in(d.path(), &["models", "--file", "bom.brdf"]);
    assert!(o.status.success(), "{}", err(&o));
    for (decl, what) in [
        (
            "float k 0 1 5",
            "bad.brdf:3: float k: DEFAULT 5 is outside its range [0, 1]",
        ),
        (
            "color c 0.5 2 0.5",
            "bad.brdf:3: color c: DEFAULT 0.5 2 0.5 is outside [0, 1]",
        ),
        (
            "float exp 0 2 1",
            "bad.brdf:3: `exp` cannot name a parameter",
        ),
        ("float pc 0 2 1", "bad.brdf:3: `pc` cannot name a parameter"),
        (
            "float tables 0 2 1",
            "bad.brdf:3: `tables` cannot name a parameter",
        ),
        (
            "float vkb_x 0 2 1",
            "names starting with `vkb_` are reserved",
        ),
    ] {
        std::fs::write(
            d.path().join("bad.brdf"),
            format!("analytic\n::begin parameters\n{decl}\n::end parameters\n{shader}"),
        )
        .unwrap();
        refused(
            &vkbrdf_in(d.path(), &["models", "--file", "bad.brdf"]),
            what,
        );
    }
}

#[test]
fn the_compiler_runs_bounded_a_long_sum_compiles_and_a_macro_bomb_is_refused() {
    if common::evaluator().is_none() {
        return;
    }
    let d = tempfile::tempdir().unwrap();
    // 20,000 terms: glslang's tree walks recurse that deep (it overflowed the stack before).
    let sum = vec!["k"; 20_000].join("+");
    let f = file(
        d.path(),
        "sum.brdf",
        &format!("{BRDF} {{ return vec3(({sum}) * 1e-4); }}\n"),
    );
    let o = eval(d.path(), &f);
    assert!(o.status.success(), "{}", err(&o));
    // Each macro doubles the last: 2^40 tokens, which glslang would grow towards without end.
    let mut bomb = String::from("#define M0 k+\n");
    for i in 0..40 {
        bomb += &format!("#define M{} M{i} M{i}\n", i + 1);
    }
    let f = file(
        d.path(),
        "bomb.brdf",
        &format!("{bomb}{BRDF} {{ return vec3(M40 1.0); }}\n"),
    );
    let o = eval(d.path(), &f);
    assert_eq!(o.status.code(), Some(1), "{}", err(&o));
    assert_eq!(err(&o).trim().lines().count(), 1, "{}", err(&o));
    assert!(err(&o).contains("bomb.brdf"), "{}", err(&o));
}

#[test]
fn sizes_over_the_memory_budget_are_refused_before_they_are_allocated() {
    let d = tempfile::tempdir().unwrap();
    let o = vkbrdf_in(
        d.path(),
        &[
            "eval",
            "--model",
            "d=ggx,g=smith-correlated,f=schlick",
            "--set",
            "anisotropy=0.5",
            "--phi-i",
            "0:360:1000000000",
            "--out",
            "o.npy",
        ],
    );
    refused(&o, "over the memory budget");
    // A points file whose header claims 10⁸ pairs: judged by its header, none of it read.
    let mut npy = Vec::new();
    let header = "{'descr': '<f8', 'fortran_order': False, 'shape': (100000000, 6), }";
    let pad = 64 - (10 + header.len() + 1) % 64;
    npy.extend_from_slice(b"\x93NUMPY\x01\x00");
    npy.extend_from_slice(&((header.len() + pad + 1) as u16).to_le_bytes());
    npy.extend_from_slice(header.as_bytes());
    npy.extend(std::iter::repeat_n(b' ', pad));
    npy.push(b'\n');
    std::fs::write(d.path().join("p.npy"), &npy).unwrap();
    let o = vkbrdf_in(
        d.path(),
        &[
            "--memory-budget",
            "1G",
            "eval",
            "--model",
            "ue4",
            "--points",
            "p.npy",
            "--out",
            "o.npy",
        ],
    );
    refused(&o, "over the memory budget of 1.074 GB");
    // A malformed budget is a usage error (clap's, exit 2).
    let o = vkbrdf_in(d.path(), &["--memory-budget", "lots", "models"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(err(&o).contains("not a positive byte count"), "{}", err(&o));
}

#[test]
fn no_output_overwrites_a_file_the_run_reads() {
    if common::evaluator().is_none() {
        return;
    }
    let d = tempfile::tempdir().unwrap();
    let f = file(
        d.path(),
        "m.brdf",
        &format!("{BRDF} {{ return vec3(k); }}\n"),
    );
    let before = std::fs::read(d.path().join(&f)).unwrap();
    let mut eval_out = vec!["eval", "--model", "m.brdf", "--out", "m.brdf"];
    eval_out.extend(SMALL);
    for args in [
        eval_out,
        vec![
            "sphere", "--model", "m.brdf", "--size", "16", "--out", "s.exr", "--png", "m.brdf",
        ],
        vec![
            "compare",
            "--model",
            "ue4",
            "--against",
            "m.brdf",
            "--json",
            "m.brdf",
        ],
        vec!["parity", "--model", "m.brdf", "--json", "m.brdf"],
    ] {
        refused(
            &vkbrdf_in(d.path(), &args),
            "a run never overwrites its input",
        );
    }
    assert_eq!(std::fs::read(d.path().join(&f)).unwrap(), before);
    // χ²'s numbered pictures are outputs too, after their expansion.
    let o = vkbrdf_in(
        d.path(),
        &[
            "chi2",
            "--sampler",
            "ggx-vndf",
            "--theta-i",
            "30,60",
            "--samples",
            "10000",
            "--png",
            "c.png",
            "--json",
            "c-1.png",
        ],
    );
    refused(&o, "is also the output");
}

#[test]
fn flags_that_apply_to_nothing_are_refused_and_a_test_without_dof_fails() {
    let d = tempfile::tempdir().unwrap();
    let f = file(
        d.path(),
        "m.brdf",
        &format!("{BRDF} {{ return vec3(k); }}\n"),
    );
    let mut a = vec![
        "eval",
        "--model",
        &f,
        "--roughness",
        "0.1,0.5,0.9",
        "--out",
        "o.npy",
    ];
    a.extend(SMALL);
    refused(
        &vkbrdf_in(d.path(), &a),
        "a user file has no roughness axis",
    );
    for (flag, v) in [
        ("--gamma", "1.5"),
        ("--weight", "0.3"),
        ("--alpha-y", "0.1"),
    ] {
        let o = vkbrdf_in(
            d.path(),
            &[
                "chi2",
                "--sampler",
                "ggx-vndf",
                flag,
                v,
                "--samples",
                "1000",
            ],
        );
        refused(
            &o,
            &format!("{flag} applies to none of this run's samplers"),
        );
    }
    if common::evaluator().is_none() {
        return;
    }
    // --gamma with gtr and phong together applies to one of them: allowed.
    let o = vkbrdf_in(
        d.path(),
        &[
            "chi2",
            "--sampler",
            "gtr",
            "--sampler",
            "phong",
            "--gamma",
            "1.5",
            "--theta-i",
            "30",
            "--alpha",
            "0.3",
            "--samples",
            "100000",
        ],
    );
    assert!(o.status.success(), "{}", err(&o));
    // Ten samples over 101² cells: no cell survives pooling, so there is no verdict to give.
    let o = vkbrdf_in(
        d.path(),
        &[
            "chi2",
            "--sampler",
            "ggx-vndf",
            "--theta-i",
            "30",
            "--samples",
            "10",
        ],
    );
    assert_eq!(o.status.code(), Some(1));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("no degrees of freedom"), "{out}");
}

#[test]
fn huge_and_tiny_finite_vectors_are_directions() {
    if common::evaluator().is_none() {
        return;
    }
    let raw = [
        1e300, 0.0, 1e300, -1e300, 0.0, 1e300, 1e-200, 0.0, 1e-200, -1e-200, 0.0, 1e-200,
    ];
    let p = vkbrdf::io::direction_pairs(&raw).unwrap();
    let s = std::f64::consts::FRAC_1_SQRT_2 as f32;
    assert_eq!(p.vectors[..3], [s, 0.0, s]);
    assert_eq!(p.vectors[9..], [-s, 0.0, s]);
    let e = vkbrdf::io::direction_pairs(&[0.0, 0.0, 0.0, 0.0, 0.0, 1.0])
        .unwrap_err()
        .to_string();
    assert!(e.contains("ω_i is the zero vector"), "{e}");
    let e = vkbrdf::io::direction_pairs(&[0.0, 0.0, 1.0, f64::NAN, 0.0, 1.0])
        .unwrap_err()
        .to_string();
    assert!(e.contains("ω_o") && e.contains("non-finite"), "{e}");
}

#[test]
fn reserved_names_cover_what_the_user_kernel_declares() {
    // Every global name of user.comp and store.glsl (macros, blocks and their instances, structs,
    // functions, constants) is reserved, so no parameter can collide with one in any build.
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("shaders");
    let mut names = Vec::new();
    for f in ["user.comp", "store.glsl"] {
        // One instantiation of the token-pasted names (`outv##N` is `outv_0` … `outv_3`).
        let text = std::fs::read_to_string(root.join(f))
            .unwrap()
            .replace("##N", "_0");
        let words = |l: &str| -> Vec<String> {
            l.split(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
                .filter(|w| !w.is_empty())
                .map(str::to_string)
                .collect()
        };
        for line in text.lines() {
            let l = line.trim_start();
            let w = words(l);
            if l.starts_with("#define") && w.len() > 1 {
                names.push(w[1].clone());
            } else if (l.contains(" buffer ") || l.contains(" uniform ")) && l.contains('{') {
                // `layout(...) buffer Block { T member[]; } [instance];`: the block and its member.
                let head = &l[..l.find('{').unwrap()];
                names.extend(words(head).last().cloned());
                let body = &l[l.find('{').unwrap() + 1..l.rfind('}').unwrap_or(l.len())];
                names.extend(words(body).get(1).cloned());
            } else if !line.starts_with(' ')
                && (l.starts_with("struct ") || l.starts_with("const "))
            {
                names.push(w[if l.starts_with("struct ") { 1 } else { 2 }].clone());
            } else if !line.starts_with(' ') && l.contains('(') && l.ends_with('{') {
                // A function defined at global scope: `type name(…) {`.
                names.extend(w.get(1).cloned());
            }
        }
    }
    // Macro parameters (`OUT_DECL(N, B)`) are no names of the kernel.
    names.retain(|n| !n.starts_with("gl_") && !["main", "N", "B"].contains(&n.as_str()));
    assert!(names.len() > 20, "{names:?}");
    let missing: Vec<&String> = names
        .iter()
        .filter(|n| !vkbrdf::model::user::is_reserved(n))
        .collect();
    assert!(missing.is_empty(), "not reserved: {missing:?}");
}
