//! `vkbrdf explore`: each view's numbers equal the output of the command line it shows, bit for
//! bit; the server answers bad requests with a one-line 4xx and goes on serving, a user file that
//! fails to compile included; a newer request supersedes an older one of the same page and view.

mod common;

use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Command, Stdio};

use vkbrdf::serve::api::{Explorer, ModelReq, ViewKind, ViewReq, view_values};
use vkbrdf::serve::http::{Work, coalesce};

fn model(spec: &str, set: &[&str]) -> ModelReq {
    ModelReq {
        spec: spec.into(),
        set: set.iter().map(|s| s.to_string()).collect(),
    }
}

/// Runs a command line the explorer shows (`vkbrdf …`, no quoting needed here) with its `--out`
/// in `dir`, and returns the output's path.
fn run_shown(cmd: &str, dir: &Path) -> std::path::PathBuf {
    let words: Vec<&str> = cmd.split_whitespace().collect();
    assert_eq!(words[0], "vkbrdf", "{cmd}");
    let k = words.iter().position(|w| *w == "--out").expect("--out");
    let out = dir.join(words[k + 1]);
    let mut args: Vec<String> = words[1..].iter().map(|s| s.to_string()).collect();
    args[k] = out.to_string_lossy().to_string();
    let o = Command::new(env!("CARGO_BIN_EXE_vkbrdf"))
        .args(&args)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "{cmd}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    out
}

fn npy(path: &Path) -> Vec<f32> {
    let bytes = std::fs::read(path).unwrap();
    npyz::NpyFile::new(&bytes[..])
        .unwrap()
        .into_vec::<f32>()
        .unwrap()
}

#[test]
fn every_view_is_the_output_of_its_command_line_bit_for_bit() {
    let Some(ev) = common::evaluator() else {
        return;
    };
    let ward = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/brdf/ward.brdf");
    // A measured file (the shared RGL-EPFL data, or VKBRDF_RGL_DIR) is a model here too.
    let rgl = std::env::var("VKBRDF_RGL_DIR")
        .unwrap_or_else(|_| format!("{}/../shared/data/rgl", env!("CARGO_MANIFEST_DIR")))
        + "/paper_white_rgb.bsdf";
    let mut ex = Explorer::new(ev, &[ward.to_string(), rgl.clone()]);
    let dir = tempfile::tempdir().unwrap();
    let models = [
        model("ue4", &["metallic=0.25"]),
        model("d=ggx,g=smith-correlated,f=schlick", &["anisotropy=0.6"]),
        model(ward, &["alpha_x=0.2"]),
        model(&rgl, &[]),
    ];
    for m in &models {
        for view in [
            ViewKind::Polar,
            ViewKind::Sphere,
            ViewKind::Rusinkiewicz,
            ViewKind::Slice,
            ViewKind::Albedo,
        ] {
            let mut req = ViewReq::new(view, vec![m.clone()]);
            req.theta_i = 60.0;
            req.phi_i = 30.0;
            req.roughness = 0.4;
            // Small sizes keep the test quick; the command lines carry them.
            req.size = Some(match view {
                ViewKind::Sphere => 48,
                ViewKind::Rusinkiewicz => 32,
                ViewKind::Slice => 19,
                ViewKind::Polar => 91,
                _ => 10,
            });
            let resp = ex.view(&req).unwrap();
            let got = resp.values(0);
            assert!(
                got.iter().all(|v| v.is_finite() && *v >= 0.0),
                "{view:?} {m:?}"
            );
            let cmd = &resp.series[0].command;
            let out = run_shown(cmd, dir.path());
            let want = if out.extension().is_some_and(|e| e == "exr") {
                let (w, h, rgb) = vkbrdf::io::exr::read_rgb(&out).unwrap();
                assert_eq!((w, h), (resp.width, resp.height), "{cmd}");
                rgb
            } else {
                npy(&out)
            };
            assert_eq!(got.len(), want.len(), "{cmd}");
            let same = got
                .iter()
                .zip(&want)
                .all(|(a, b)| a.to_bits() == b.to_bits());
            assert!(same, "{cmd}: the view's numbers differ from the command's");
        }
    }
    // The metrics of two models are `explore --dump metrics`'s, and zero against itself.
    let req = ViewReq::new(
        ViewKind::Metrics,
        vec![models[0].clone(), models[1].clone(), models[0].clone()],
    );
    let resp = ex.view(&req).unwrap();
    assert_eq!(resp.series.len(), 2);
    assert!(resp.values(0).iter().all(|&x| x > 0.0));
    assert!(resp.values(1).iter().all(|&x| x == 0.0));
    let out = run_shown(&resp.series[0].command, dir.path());
    assert_eq!(npy(&out), resp.values(0));
    assert_eq!(view_values(&resp).len(), 2 * resp.metrics.len());
}

#[test]
fn an_isotropic_model_ignores_phi_i_and_an_anisotropic_one_turns_with_it() {
    let Some(ev) = common::evaluator() else {
        return;
    };
    let mut ex = Explorer::new(ev, &[]);
    let at = |ex: &mut Explorer<'_>, m: &ModelReq, phi: f64| {
        let mut r = ViewReq::new(ViewKind::Rusinkiewicz, vec![m.clone()]);
        r.size = Some(24);
        r.phi_i = phi;
        ex.view(&r).unwrap().values(0)
    };
    let iso = model("ue4", &[]);
    assert_eq!(at(&mut ex, &iso, 0.0), at(&mut ex, &iso, 40.0));
    let aniso = model("d=ggx,f=schlick", &["anisotropy=0.8"]);
    assert_ne!(at(&mut ex, &aniso, 0.0), at(&mut ex, &aniso, 40.0));
}

#[test]
fn a_newer_request_of_the_same_page_and_view_supersedes_an_older_one() {
    let at = |client: &str, view: ViewKind, seq: u64| {
        let mut r = ViewReq::new(view, vec![model("ue4", &[])]);
        r.client = client.into();
        r.seq = seq;
        Work::View(r)
    };
    let save = Work::Save(
        ViewReq::new(ViewKind::Polar, vec![model("ue4", &[])]),
        "npy".into(),
    );
    let work = vec![
        at("a", ViewKind::Polar, 1),
        at("a", ViewKind::Sphere, 2),
        at("b", ViewKind::Polar, 1),
        save.clone(),
        at("a", ViewKind::Polar, 5),
        at("a", ViewKind::Polar, 4),
        Work::Model(model("ue4", &[])),
    ];
    let (keep, dropped) = coalesce(work);
    // Page a's polar plot at 5 stands for 1 and 4; page b's and the sphere, the save and the
    // model are each the only one of their kind.
    assert_eq!(keep, vec![1, 2, 3, 4, 6]);
    assert_eq!(dropped, vec![0, 5]);
}

/// A server on a free port, stopped by `POST /api/quit` when dropped.
struct Server {
    child: std::process::Child,
    url: String,
}

impl Server {
    fn start(models: &[&str]) -> Server {
        let mut c = Command::new(env!("CARGO_BIN_EXE_vkbrdf"));
        c.args(["explore", "--port", "0"]);
        for m in models {
            c.args(["--model", m]);
        }
        let mut child = c
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .unwrap();
        // The server listens before it prints its address: the line is the event to wait for.
        let mut line = String::new();
        BufReader::new(child.stdout.take().unwrap())
            .read_line(&mut line)
            .unwrap();
        let url = line
            .split("serving on ")
            .nth(1)
            .and_then(|s| s.split('/').nth(2))
            .map(|hostport| format!("http://{hostport}"))
            .unwrap_or_else(|| panic!("no address in `{line}`"));
        Server { child, url }
    }

    fn agent() -> ureq::Agent {
        ureq::Agent::config_builder()
            .http_status_as_error(false)
            .build()
            .into()
    }

    fn post(&self, path: &str, body: &str) -> (u16, String) {
        let mut r = Self::agent()
            .post(&format!("{}{path}", self.url))
            .content_type("application/json")
            .send(body)
            .unwrap();
        (
            r.status().as_u16(),
            r.body_mut().read_to_string().unwrap_or_default(),
        )
    }

    fn get(&self, path: &str) -> (u16, String) {
        let mut r = Self::agent()
            .get(&format!("{}{path}", self.url))
            .call()
            .unwrap();
        (
            r.status().as_u16(),
            r.body_mut().read_to_string().unwrap_or_default(),
        )
    }

    fn quit(mut self) -> std::process::ExitStatus {
        let (code, _) = self.post("/api/quit", "");
        assert_eq!(code, 200);
        self.child.wait().unwrap()
    }
}

fn one_line_error(code: u16, body: &str) -> String {
    let v: serde_json::Value =
        serde_json::from_str(body).unwrap_or_else(|e| panic!("{code}: `{body}` is not JSON: {e}"));
    let e = v["error"].as_str().unwrap_or_default().to_string();
    assert!(!e.is_empty() && !e.contains('\n'), "{code}: {body}");
    e
}

#[test]
fn the_server_answers_bad_requests_with_a_one_line_4xx_and_goes_on() {
    if common::evaluator().is_none() {
        return;
    }
    let broken = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/brdf/broken_syntax.brdf"
    );
    let s = Server::start(&["ue4", broken]);
    let (code, page) = s.get("/");
    assert_eq!(code, 200);
    assert!(page.contains("<script src=\"/explore.js\">"));
    assert!(
        !page.contains("http://") && !page.contains("https://"),
        "the page loads nothing from the network"
    );
    let (code, index) = s.get("/api/index");
    assert_eq!(code, 200);
    let index: serde_json::Value = serde_json::from_str(&index).unwrap();
    // The files are the command line's files; a catalogue spec there (ue4) is not one.
    assert_eq!(index["files"].as_array().map(Vec::len), Some(1));
    assert_eq!(index["files"][0]["spec"], broken);
    let good = r#"{"view":"polar","models":[{"spec":"ue4"}]}"#;
    for (body, want) in [
        (r#"{"view":"polar","#, "malformed request"),
        (
            r#"{"view":"polar","models":[{"spec":"ue5"}]}"#,
            "unknown preset",
        ),
        (
            r#"{"view":"polar","models":[{"spec":"ue4","set":["metallic=3"]}]}"#,
            "outside its range",
        ),
        (
            r#"{"view":"polar","models":[{"spec":"/etc/x.brdf"}]}"#,
            "not a file this explorer",
        ),
        (
            r#"{"view":"polar","models":[{"spec":"ue4"}],"theta_i":100}"#,
            "outside [0, 90]",
        ),
        (
            r#"{"view":"polar","models":[{"spec":"ue4"}],"bogus":1}"#,
            "unknown field",
        ),
        (
            r#"{"view":"metrics","models":[{"spec":"ue4"}]}"#,
            "two or more",
        ),
        (
            r#"{"view":"metrics","models":[{"spec":"ue4"},{"spec":"ue4"}],"size":100000000000}"#,
            "pairs, not",
        ),
        (
            r#"{"view":"sphere","models":[{"spec":"ue4"}],"size":100000}"#,
            "--size",
        ),
    ] {
        let (code, b) = s.post("/api/view", body);
        assert_eq!(code, 400, "{body}: {b}");
        let e = one_line_error(code, &b);
        assert!(e.contains(want), "{body}: {e}");
        // Each bad request leaves the server serving.
        assert_eq!(s.post("/api/view", good).0, 200);
    }
    let (code, b) = s.post("/api/nothing", "{}");
    assert_eq!(code, 404, "{b}");
    one_line_error(code, &b);
    assert_eq!(s.get("/nowhere").0, 404);
    // The file that fails to compile: a 4xx naming the shader's error, and the server goes on.
    let (code, b) = s.post("/api/model", &format!(r#"{{"spec":"{broken}"}}"#));
    assert!((400..500).contains(&code), "{code}: {b}");
    assert!(one_line_error(code, &b).contains("undefined_name"), "{b}");
    let (code, b) = s.post(
        "/api/view",
        &format!(r#"{{"view":"sphere","models":[{{"spec":"{broken}"}}]}}"#),
    );
    assert!((400..500).contains(&code), "{code}: {b}");
    let (code, b) = s.post("/api/view", good);
    assert_eq!(code, 200);
    let v: serde_json::Value = serde_json::from_str(&b).unwrap();
    assert_eq!(v["series"][0]["label"], "ue4");
    // A save is the view's file: an .npy of the polar plot, an EXR refused for a curve.
    let (code, _) = s.post("/api/save?format=exr", good);
    assert_eq!(code, 400);
    let (code, _) = s.post("/api/save?format=npy", good);
    assert_eq!(code, 200);
    let (code, status) = s.get("/api/status");
    assert_eq!(code, 200);
    assert!(status.contains("\"answered\""), "{status}");
    assert!(s.quit().success());
}

use common::vkbrdf;

#[test]
fn explore_and_report_refuse_bad_input_in_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.npy");
    let out = out.to_str().unwrap();
    for (args, want) in [
        (
            vec![
                "explore",
                "--set",
                "albedo=0.5",
                "--dump",
                "polar",
                "--out",
                out,
            ],
            "before any --model",
        ),
        (
            vec!["explore", "--dump", "nope", "--out", out],
            "unknown view",
        ),
        (vec!["explore", "--dump", "polar"], "--dump needs --out"),
        (
            vec![
                "explore",
                "--dump",
                "polar",
                "--theta-i",
                "95",
                "--out",
                out,
            ],
            "outside [0, 90]",
        ),
        (
            vec!["explore", "--dump", "metrics", "--out", out],
            "two or more",
        ),
        (vec!["report", "--out", out], "--from DIR or --run"),
    ] {
        let o = vkbrdf(&args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{args:?}");
        assert_eq!(err.trim().lines().count(), 1, "{args:?}: {err}");
        assert!(err.contains(want), "{args:?}: {err}");
    }
}

#[test]
fn a_report_assembles_the_commands_json_and_lists_what_it_left_out() {
    if common::evaluator().is_none() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("data");
    std::fs::create_dir(&data).unwrap();
    let j = |name: &str| data.join(name).to_string_lossy().to_string();
    let small = [
        "--theta-i",
        "0:90:7",
        "--theta-o",
        "0:90:7",
        "--phi",
        "0:360:12",
    ];
    let mut parity = vec!["parity", "--model", "ue4", "--json"];
    let pj = j("parity.json");
    parity.push(&pj);
    parity.extend(small);
    assert!(vkbrdf(&parity).status.success());
    let cj = j("chi2.json");
    let cp = j("chi2.png");
    let c = vkbrdf(&[
        "chi2",
        "--sampler",
        "ggx-vndf",
        "--theta-i",
        "30",
        "--alpha",
        "0.5",
        "--samples",
        "20000",
        "--res",
        "11",
        "--json",
        &cj,
        "--png",
        &cp,
    ]);
    assert!(c.status.success(), "{}", String::from_utf8_lossy(&c.stderr));
    std::fs::write(data.join("garbage.json"), "{not json").unwrap();
    std::fs::write(data.join("other.json"), r#"{"hello": 1}"#).unwrap();
    let out = dir.path().join("page");
    let o = vkbrdf(&[
        "report",
        "--from",
        data.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let html = std::fs::read_to_string(out.join("index.html")).unwrap();
    for want in [
        "Parity (GPU f32",
        "Chi-square tests",
        "garbage.json: not JSON",
        "other.json: not a report vkbrdf writes",
        "img/001.png",
    ] {
        assert!(html.contains(want), "{want}");
    }
    // The χ² picture beside chi2.json went with it, as a file of the page.
    assert!(out.join("img").join("001.png").is_file());
    assert!(!html.contains("<script"), "the report runs no script");
}

#[test]
fn the_latency_bench_row_times_every_default_view() {
    let Some(ev) = common::evaluator() else {
        return;
    };
    let roof = vkbrdf::analysis::bench::roofline(ev).unwrap();
    let l = vkbrdf::serve::api::latency(ev, 2, &["d=beckmann,f=schlick"], roof).unwrap();
    let views: Vec<ViewKind> = l.views.iter().map(|v| v.view).collect();
    assert_eq!(views, vkbrdf::serve::api::DEFAULT_VIEWS);
    for v in &l.views {
        assert!(v.median_ms > 0.0 && v.p90_ms >= v.median_ms, "{v:?}");
        assert!(
            v.json_bytes > 4 * v.evaluations * 3,
            "{v:?}: base64 of the RGB floats"
        );
        assert!(
            v.fraction_of_roofline > 0.0 && v.fraction_of_roofline.is_finite(),
            "{v:?}"
        );
    }
    assert!(l.move_median_ms >= l.views[0].median_ms);
    assert_eq!(l.new_variant_ms.len(), 1);
    assert!(vkbrdf::serve::api::latency(ev, 0, &[], roof).is_err());
}
