//! `vkbrdf explore`: BRDF Explorer's views in the browser, evaluated on the device; `--dump VIEW`
//! writes a view's numbers without a server.

use std::net::{IpAddr, Ipv4Addr, SocketAddr};
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result, bail};
use clap::Args;

use vkbrdf::serve::api::{Explorer, ModelReq, ViewKind, ViewReq, view_shape, view_values};
use vkbrdf::serve::http::Explore;

use super::DeviceArgs;

/// Serve BRDF Explorer's views (polar plot, (θh, θd) image, (θo, φ) image, lit sphere, albedo) to
/// a browser, or write one view's numbers with --dump.
#[derive(Args, Debug)]
pub struct ExploreArgs {
    /// Models to open the page with, and the only files the page may ask for: presets, terms,
    /// .brdf/.glsl user files, .bsdf/.binary measured files (repeatable).
    #[arg(long)]
    model: Vec<String>,
    /// `--set NAME=V` for the model before it (repeatable; applies to the last --model given).
    #[arg(long = "set", value_name = "NAME=V")]
    set: Vec<String>,
    /// Port on 127.0.0.1 (0: any free port; the line printed names it).
    #[arg(long, default_value_t = 8737)]
    port: u16,
    /// Listen on another interface (e.g. 0.0.0.0): anyone who reaches it may evaluate. An SSH
    /// tunnel to 127.0.0.1 needs none.
    #[arg(long)]
    bind: Option<IpAddr>,
    /// Write one view's numbers instead of serving: polar, albedo, metrics (and sphere,
    /// rusinkiewicz, slice), as .npy [models][...] with a JSON sidecar naming its axis.
    #[arg(long, value_name = "VIEW")]
    dump: Option<String>,
    /// θi in degrees (--dump).
    #[arg(long, default_value_t = 45.0)]
    theta_i: f64,
    /// φ_i in degrees (--dump).
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    phi_i: f64,
    /// Perceptual roughness (--dump).
    #[arg(long, default_value_t = 0.5)]
    roughness: f64,
    /// Samples or image side (--dump; default the view's own, as on the page).
    #[arg(long)]
    size: Option<usize>,
    /// Output .npy (--dump).
    #[arg(long)]
    out: Option<PathBuf>,
    #[command(flatten)]
    d: DeviceArgs,
}

/// Runs the command; `set_owner[k]` is the index of the `--model` the k-th `--set` follows.
pub fn run(a: &ExploreArgs, set_owner: &[Option<usize>]) -> Result<ExitCode> {
    let mut reqs: Vec<ModelReq> = a
        .model
        .iter()
        .map(|s| ModelReq {
            spec: s.clone(),
            set: Vec::new(),
        })
        .collect();
    // clap keeps each flag's values apart: `set_owner` says which model each --set follows.
    for (k, s) in a.set.iter().enumerate() {
        match set_owner
            .get(k)
            .copied()
            .flatten()
            .and_then(|m| reqs.get_mut(m))
        {
            Some(m) => m.set.push(s.clone()),
            None => bail!(
                "--set {s} comes before any --model: say which model it sets by giving --model first"
            ),
        }
    }
    // The files the run reads: no output may be one of them.
    for r in &reqs {
        if vkbrdf::io::brdf::is_file_spec(&r.spec) || vkbrdf::measured::is_measured_spec(&r.spec) {
            super::read_input(std::path::Path::new(&r.spec));
        }
    }
    if let Some(view) = &a.dump {
        let view: ViewKind = view.parse()?;
        let out = a.out.as_ref().context("--dump needs --out FILE.npy")?;
        if reqs.is_empty() {
            reqs.push(ModelReq {
                spec: "ue4".into(),
                set: Vec::new(),
            });
        }
        let side = out.with_extension("json");
        super::check_io(&[], [out, &side])?;
        let ev = a.d.open()?;
        let files: Vec<String> = reqs.iter().map(|r| r.spec.clone()).collect();
        let mut explorer = Explorer::new(&ev, &files);
        let mut req = ViewReq::new(view, reqs);
        req.theta_i = a.theta_i;
        req.phi_i = a.phi_i;
        req.roughness = a.roughness;
        req.size = a.size;
        let resp = explorer.view(&req)?;
        vkbrdf::io::write_npy(out, &view_shape(&resp), &view_values(&resp))?;
        let meta = serde_json::json!({
            "view": view.name(),
            "shape": view_shape(&resp),
            "axis": resp.axis,
            "metrics": resp.metrics,
            "models": resp.series.iter().map(|s| serde_json::json!({"label": s.label, "variant": s.variant, "command": s.command})).collect::<Vec<_>>(),
            "device": explorer.device(),
        });
        vkbrdf::io::write_json(&side, &meta)?;
        say!(
            "{}: {} view of {} model(s) -> {} (+ {})",
            explorer.device(),
            view.name(),
            resp.series.len(),
            out.display(),
            side.display()
        );
        return Ok(ExitCode::SUCCESS);
    }
    let ip = match a.bind {
        Some(ip) => {
            if !ip.is_loopback() {
                eprintln!(
                    "vkbrdf: warning: explore listens on {ip}: anyone who reaches it may evaluate on this device"
                );
            }
            ip
        }
        None => IpAddr::V4(Ipv4Addr::LOCALHOST),
    };
    let ev = a.d.open()?;
    let files: Vec<String> = reqs.iter().map(|r| r.spec.clone()).collect();
    let mut explorer = Explorer::new(&ev, &files);
    let server = Explore::bind(SocketAddr::new(ip, a.port))?;
    let addr = server.addr().context("the server has no IP address")?;
    let mut query: Vec<String> = Vec::new();
    for r in &reqs {
        query.push(format!("model={}", url_word(&r.spec)));
        query.extend(r.set.iter().map(|s| format!("set={}", url_word(s))));
    }
    let q = if query.is_empty() {
        String::new()
    } else {
        format!("?{}", query.join("&"))
    };
    say!(
        "explore: serving on http://{addr}/{q} ({}); POST /api/quit or Ctrl-C stops it",
        explorer.device()
    );
    server.serve(&mut explorer)?;
    Ok(ExitCode::SUCCESS)
}

/// Percent-encodes a query value.
fn url_word(s: &str) -> String {
    s.bytes()
        .map(|b| {
            if b.is_ascii_alphanumeric() || b"-_.~".contains(&b) {
                (b as char).to_string()
            } else {
                format!("%{b:02X}")
            }
        })
        .collect()
}
