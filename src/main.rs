//! The `vkbrdf` command line.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use clap::{Args, Parser, Subcommand};
use serde_json::json;

use vkbrdf::eval::{Layout, rounded_dirs, try_eval_cpu, try_eval_cpu_key};
use vkbrdf::grid::{Axis, CONVENTIONS, Grid, parse_values, rough_table, rough_values};
use vkbrdf::model::{Output, PARAMS, PRESETS, TermEnum};
use vkbrdf::output::exr_out::Slice;
use vkbrdf::output::{check_writable, png_out, write_json, write_npy};
use vkbrdf::vk::DeviceSelector;
use vkbrdf::{Backend, Evaluator, Model};

#[derive(Parser)]
#[command(
    name = "vkbrdf",
    version,
    about = "Headless Vulkan compute BRDF evaluator with a CPU f64 reference"
)]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Subcommand)]
enum Cmd {
    /// List Vulkan devices.
    Devices {
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
    /// List every term, parameter and preset.
    Models {
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
    /// Evaluate a model over a grid and write a .npy with a JSON sidecar.
    Eval {
        #[command(flatten)]
        m: ModelArgs,
        #[command(flatten)]
        g: GridArgs,
        /// Who evaluates: gpu, cpu (f32) or cpu-f64.
        #[arg(long, default_value = "gpu")]
        backend: Backend,
        /// Output .npy (float32, shape [roughness, theta_i, theta_o, phi, 3]).
        #[arg(long)]
        out: PathBuf,
        /// Stream the grid to the file chunk by chunk (bounded memory; GPU backend).
        #[arg(long)]
        stream: bool,
        #[command(flatten)]
        d: DeviceArgs,
    },
    /// Compare GPU f32 against the CPU f64 reference over a grid.
    Parity {
        #[command(flatten)]
        m: ModelArgs,
        #[command(flatten)]
        g: GridArgs,
        /// Write the report as JSON.
        #[arg(long)]
        json: Option<PathBuf>,
        #[command(flatten)]
        d: DeviceArgs,
    },
    /// Write a 2-D slice as EXR (any two axes, or the Rusinkiewicz (θh, θd) slice).
    Slice(SliceArgs),
    /// Render a sphere lit by one directional light (EXR and/or PNG).
    Sphere {
        #[command(flatten)]
        m: ModelArgs,
        /// Light polar angle from the view axis, degrees.
        #[arg(long, default_value_t = 45.0)]
        light_theta: f64,
        /// Light azimuth, degrees.
        #[arg(long, default_value_t = 0.0)]
        light_phi: f64,
        /// Perceptual roughness.
        #[arg(long, default_value_t = 0.5)]
        roughness: f64,
        /// Image size in pixels.
        #[arg(long, default_value_t = 256)]
        size: usize,
        /// Output .exr or .png (both written when the other is given with --png).
        #[arg(long)]
        out: PathBuf,
        /// Also write a tone-mapped PNG here.
        #[arg(long)]
        png: Option<PathBuf>,
        #[command(flatten)]
        d: DeviceArgs,
    },
    /// Probe every GLSL term alone against its Rust twin.
    Probe {
        /// Write the table as JSON.
        #[arg(long)]
        json: Option<PathBuf>,
        #[command(flatten)]
        d: DeviceArgs,
    },
    /// Physical checks on the GPU: positivity census, reciprocity, white furnace (directional albedo).
    Check {
        #[command(flatten)]
        m: ModelArgs,
        #[command(flatten)]
        g: GridArgs,
        /// Monte Carlo samples per albedo value.
        #[arg(long, default_value_t = 1 << 14)]
        samples: u32,
        /// Independently scrambled replicas (the error estimate's sample count).
        #[arg(long, default_value_t = 16)]
        replicas: u32,
        /// Write the report as JSON.
        #[arg(long)]
        json: Option<PathBuf>,
        /// Plot E(mu) per roughness with error bars (.png or .svg).
        #[arg(long)]
        plot: Option<PathBuf>,
        #[command(flatten)]
        d: DeviceArgs,
    },
    /// Albedo tables E(mu, alpha) and E_avg(alpha) of a microfacet D x G pair (F = 1), as EXR and .npy.
    Lut {
        /// Model whose d= and g= (and gamma) are tabulated, e.g. d=ggx,g=smith-correlated.
        #[arg(long, default_value = "d=ggx,g=smith-correlated")]
        model: String,
        /// Parameter NAME=V (gamma matters for d=gtr).
        #[arg(long = "set", value_name = "NAME=V")]
        set: Vec<String>,
        /// Nodes per axis (mu and alpha).
        #[arg(long, default_value_t = 32)]
        size: usize,
        /// mu axis: masking (t = mu/(mu + alpha sin theta)), sqrt or linear.
        #[arg(long, default_value = "masking")]
        mu_axis: String,
        /// alpha axis uniform in alpha instead of r = sqrt(alpha).
        #[arg(long)]
        linear_alpha: bool,
        /// Monte Carlo samples per node.
        #[arg(long, default_value_t = 1 << 14)]
        samples: u32,
        /// Measure the bilinear interpolation error at every cell centre against a direct estimate.
        #[arg(long)]
        measure: bool,
        /// Output EXR (R = E, G = E_avg).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Output .npy (E, float32 [alpha, mu]) with a JSON sidecar.
        #[arg(long)]
        npy: Option<PathBuf>,
        #[command(flatten)]
        d: DeviceArgs,
    },
    /// Write a model in the MERL measured-BRDF format (90x90x180, f64, channel-planar, scaled).
    ExportMerl {
        #[command(flatten)]
        m: ModelArgs,
        /// Perceptual roughness r (alpha = r^2).
        #[arg(long, default_value_t = 0.5)]
        roughness: f64,
        /// Who evaluates: gpu, cpu or cpu-f64.
        #[arg(long, default_value = "gpu")]
        backend: Backend,
        /// Output .binary.
        #[arg(long)]
        out: PathBuf,
        #[command(flatten)]
        d: DeviceArgs,
    },
    /// Compare a model with a MERL file: relative-error statistics and an EXR of the (theta_h, theta_d) difference.
    Compare {
        /// MERL .binary file.
        #[arg(long)]
        merl: PathBuf,
        #[command(flatten)]
        m: ModelArgs,
        /// Perceptual roughness r (alpha = r^2).
        #[arg(long, default_value_t = 0.5)]
        roughness: f64,
        /// Write the statistics as JSON.
        #[arg(long)]
        json: Option<PathBuf>,
        /// Write |model - merl| on the (theta_h, theta_d) slice at phi_d = 90 deg, with merl.* and model.* layers.
        #[arg(long)]
        exr: Option<PathBuf>,
        #[command(flatten)]
        d: DeviceArgs,
    },
    /// Evaluate every material of a scene file and write its outputs and a JSON report.
    Run {
        /// Scene file (TOML; see examples/scene.toml).
        scene: PathBuf,
        /// Print, per material, the terms compiled in and why, and the functions in its SPIR-V.
        #[arg(long)]
        explain: bool,
        /// Accuracy budget for automatic culling (overrides the scene's [budget] tolerance).
        #[arg(long)]
        tolerance: Option<f64>,
        /// Output folder.
        #[arg(long, default_value = "vkbrdf-run")]
        out: PathBuf,
        #[command(flatten)]
        d: DeviceArgs,
    },
    /// What accuracy costs in time: error vs f64 and GPU time for every approximation axis.
    Cost {
        /// θi axis.
        #[arg(long, default_value = "0:90:31", allow_hyphen_values = true)]
        theta_i: String,
        /// θo axis.
        #[arg(long, default_value = "0:90:31", allow_hyphen_values = true)]
        theta_o: String,
        /// φ axis.
        #[arg(long, default_value = "0:360:61", allow_hyphen_values = true)]
        phi: String,
        /// Perceptual roughness values.
        #[arg(long, default_value = "0.05:1:8", allow_hyphen_values = true)]
        roughness: String,
        /// Smaller table and sample-count sweeps.
        #[arg(long)]
        quick: bool,
        /// Write the rows as JSON.
        #[arg(long)]
        json: Option<PathBuf>,
        /// Write the Markdown table to a file (it is printed either way).
        #[arg(long)]
        md: Option<PathBuf>,
        /// Pareto plot of error against time (.png or .svg).
        #[arg(long)]
        plot: Option<PathBuf>,
        #[command(flatten)]
        d: DeviceArgs,
    },
    /// Throughput of every backend side by side, and the fraction of the device's roofline.
    Bench {
        /// Models to benchmark (repeatable; default: every preset).
        #[arg(long = "model")]
        models: Vec<String>,
        /// θi axis.
        #[arg(long, default_value = "0:90:90", allow_hyphen_values = true)]
        theta_i: String,
        /// θo axis.
        #[arg(long, default_value = "0:90:90", allow_hyphen_values = true)]
        theta_o: String,
        /// φ axis.
        #[arg(long, default_value = "0:360:180", allow_hyphen_values = true)]
        phi: String,
        /// Perceptual roughness values.
        #[arg(long, default_value = "0.05:1:16", allow_hyphen_values = true)]
        roughness: String,
        /// Timed runs per figure (after one warm-up); medians are reported.
        #[arg(long, default_value_t = 3)]
        runs: usize,
        /// Write the reports as JSON.
        #[arg(long)]
        json: Option<PathBuf>,
        /// Bar chart of the table (.png or .svg).
        #[arg(long)]
        plot: Option<PathBuf>,
        #[command(flatten)]
        d: DeviceArgs,
    },
    /// The stability suite: hard cases on the GPU (f32) against the CPU (f64), with properties.
    Stress {
        #[command(flatten)]
        m: ModelArgs,
        /// Every term and preset instead of --model.
        #[arg(long)]
        all: bool,
        /// Write the report as JSON.
        #[arg(long)]
        json: Option<PathBuf>,
        /// Print every row, not only the failures and a per-model summary.
        #[arg(long)]
        verbose: bool,
        #[command(flatten)]
        d: DeviceArgs,
    },
    /// The main job on an embedded default: ue4 and frostbite parity, throughput, EXR/.npy outputs.
    Demo {
        /// Output folder.
        #[arg(long, default_value = "vkbrdf-out")]
        out: PathBuf,
        #[command(flatten)]
        d: DeviceArgs,
    },
}

#[derive(Args, Clone)]
struct ModelArgs {
    /// Preset (ue4, frostbite, classic, oren-nayar-blinn) or terms, e.g. diffuse=lambert,d=ggx,g=smith-correlated,f=schlick.
    #[arg(long, default_value = "ue4")]
    model: String,
    /// Parameter NAME=V[,V,V] (repeatable), e.g. --set albedo=0.8,0.6,0.4 --set metallic=1.
    #[arg(long = "set", value_name = "NAME=V")]
    set: Vec<String>,
}

impl ModelArgs {
    fn build(&self) -> Result<Model> {
        let mut m = Model::parse(&self.model)?;
        for s in &self.set {
            m.set_str(s)?;
        }
        Ok(m)
    }
}

#[derive(Args, Clone)]
struct GridArgs {
    /// θi axis START:END:COUNT in degrees (0..90).
    #[arg(long, default_value = "0:90:91", allow_hyphen_values = true)]
    theta_i: String,
    /// θo axis START:END:COUNT in degrees (0..90).
    #[arg(long, default_value = "0:90:91", allow_hyphen_values = true)]
    theta_o: String,
    /// φ (relative azimuth) axis START:END:COUNT in degrees (0..360; 180 = mirror plane).
    #[arg(long, default_value = "0:360:180", allow_hyphen_values = true)]
    phi: String,
    /// Midpoint rule ((k+0.5)/COUNT) instead of endpoints included.
    #[arg(long)]
    midpoints: bool,
    /// Perceptual roughness r (α = r²): list 0.1,0.5,1 or range START:END:COUNT.
    #[arg(
        long,
        default_value = "0.05:1:16",
        conflicts_with = "alpha",
        allow_hyphen_values = true
    )]
    roughness: String,
    /// α given directly: list or range.
    #[arg(long, allow_hyphen_values = true)]
    alpha: Option<String>,
}

impl GridArgs {
    /// Endpoint axes and perceptual roughness values (commands with their own grid defaults).
    fn endpoints(theta_i: String, theta_o: String, phi: String, roughness: String) -> GridArgs {
        GridArgs {
            theta_i,
            theta_o,
            phi,
            midpoints: false,
            roughness,
            alpha: None,
        }
    }

    fn build(&self) -> Result<Grid> {
        let ti = Axis::parse("theta-i", &self.theta_i, self.midpoints, (0.0, 90.0))?;
        let to = Axis::parse("theta-o", &self.theta_o, self.midpoints, (0.0, 90.0))?;
        let ph = Axis::parse("phi", &self.phi, self.midpoints, (0.0, 360.0))?;
        let (vals, alpha) = match &self.alpha {
            Some(a) => (parse_values("alpha", a)?, true),
            None => (parse_values("roughness", &self.roughness)?, false),
        };
        Ok(Grid::new(ti, to, ph, &vals, alpha)?)
    }
}

#[derive(Args, Clone)]
struct DeviceArgs {
    /// Vulkan device: INDEX or NAME-SUBSTRING (default: a GPU if present, else a CPU device).
    #[arg(long, default_value = "auto")]
    device: String,
}

impl DeviceArgs {
    fn open(&self) -> Result<Evaluator> {
        let sel: DeviceSelector = self.device.parse()?;
        Ok(Evaluator::new(&sel)?)
    }
}

#[derive(Args)]
struct SliceArgs {
    #[command(flatten)]
    m: ModelArgs,
    #[command(flatten)]
    g: GridArgs,
    /// Horizontal axis: theta-i, theta-o, phi or roughness (its samples come from the grid flags).
    #[arg(long, default_value = "theta-o")]
    x: String,
    /// Vertical axis (bottom row = first sample; y grows upwards).
    #[arg(long, default_value = "phi")]
    y: String,
    /// Fixed value of another axis, AXIS=VALUE (degrees, or r for roughness); repeatable.
    /// Defaults: theta-i=45, theta-o=45, phi=180, roughness=0.5.
    #[arg(long = "fix", value_name = "AXIS=VALUE")]
    fix: Vec<String>,
    /// The Rusinkiewicz (θh across, θd down) slice at --phi-d, as BRDF Explorer shows it.
    #[arg(long)]
    rusinkiewicz: bool,
    /// φd of the Rusinkiewicz slice, degrees.
    #[arg(long, default_value_t = 90.0)]
    phi_d: f64,
    /// Samples per axis of the Rusinkiewicz slice.
    #[arg(long, default_value_t = 256)]
    size: usize,
    /// One term alone: d, g, f, diffuse or specular (default: the full BRDF).
    #[arg(long)]
    term: Option<String>,
    /// Add layers cpu.* (f64 reference) and diff.* (|gpu - cpu|).
    #[arg(long)]
    layers: bool,
    /// Output .exr.
    #[arg(long)]
    out: PathBuf,
    /// Also write a tone-mapped PNG preview.
    #[arg(long)]
    png: Option<PathBuf>,
    #[command(flatten)]
    d: DeviceArgs,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = run(cli);
    // Under VKBRDF_VALIDATION=1 any validation message fails the run (the CLI tests rely on it).
    let n = vkbrdf::vk::validation_message_count();
    if n > 0 {
        eprintln!("vkbrdf: error: the Vulkan validation layer reported {n} message(s)");
        return ExitCode::FAILURE;
    }
    match result {
        Ok(code) => code,
        Err(e) => {
            let msg = format!("{e:#}").replace('\n', " ");
            eprintln!("vkbrdf: error: {msg}");
            ExitCode::FAILURE
        }
    }
}

fn run(cli: Cli) -> Result<ExitCode> {
    match cli.cmd {
        Cmd::Devices { json } => devices(json),
        Cmd::Models { json } => models(json),
        Cmd::Eval {
            m,
            g,
            backend,
            out,
            stream: true,
            d,
        } => {
            if backend != Backend::Gpu {
                bail!("--stream evaluates on the GPU; drop --backend {backend} or --stream");
            }
            eval_stream(&mut m.build()?, &g.build()?, &out, &d)
        }
        Cmd::Eval {
            m,
            g,
            backend,
            out,
            stream: false,
            d,
        } => eval(&mut m.build()?, &g.build()?, backend, &out, &d),
        Cmd::Parity { m, g, json, d } => {
            let model = m.build()?;
            let grid = g.build()?;
            if let Some(j) = &json {
                check_writable(j)?;
            }
            let ev = d.open()?;
            let rep = vkbrdf::parity::run(&ev, &model, &grid)?;
            print_parity(&rep);
            if let Some(j) = &json {
                write_json(j, &rep)?;
            }
            Ok(if rep.pass {
                ExitCode::SUCCESS
            } else {
                ExitCode::FAILURE
            })
        }
        Cmd::Slice(a) => slice(&a),
        Cmd::Sphere {
            m,
            light_theta,
            light_phi,
            roughness,
            size,
            out,
            png,
            d,
        } => sphere(
            &m.build()?,
            light_theta,
            light_phi,
            roughness,
            size,
            &out,
            png.as_deref(),
            &d,
        ),
        Cmd::Probe { json, d } => {
            if let Some(j) = &json {
                check_writable(j)?;
            }
            let ev = d.open()?;
            let reps = vkbrdf::probe::run(&ev)?;
            println!(
                "per-term probe on {} (GPU f32 vs Rust twin f64)",
                ev.device().name
            );
            println!(
                "{:<30} {:>8} {:>12} {:>8} {:>10}  ok",
                "term", "samples", "max_rel", "ulp_p99", "tolerance"
            );
            for r in &reps {
                println!(
                    "{:<30} {:>8} {:>12.3e} {:>8} {:>10.1e}  {}",
                    r.term,
                    r.samples,
                    r.max_rel_err,
                    r.ulp_p99,
                    r.tolerance,
                    if r.pass { "yes" } else { "NO" }
                );
            }
            if let Some(j) = &json {
                write_json(j, &reps)?;
            }
            Ok(if reps.iter().all(|r| r.pass) {
                ExitCode::SUCCESS
            } else {
                ExitCode::FAILURE
            })
        }
        Cmd::Demo { out, d } => demo(&out, &d),
        Cmd::Lut {
            model,
            set,
            size,
            mu_axis,
            linear_alpha,
            samples,
            measure,
            out,
            npy,
            d,
        } => {
            let mut m = Model::parse(&model)?;
            for s in &set {
                m.set_str(s)?;
            }
            if m.specular != vkbrdf::model::Specular::Microfacet {
                bail!("lut tabulates a microfacet lobe: give d= and g=");
            }
            for p in out.iter().chain(npy.iter()) {
                check_writable(p)?;
            }
            if !(2..=1024).contains(&size) || !(16..=1 << 24).contains(&samples) {
                bail!("--size must be in 2..=1024 and --samples in 16..=2^24");
            }
            let spec = vkbrdf::lut::LutSpec {
                n_mu: size,
                n_alpha: size,
                mu_axis: mu_axis.parse()?,
                alpha_r: !linear_alpha,
                samples,
            };
            let ev = d.open()?;
            let t0 = Instant::now();
            let t = vkbrdf::lut::build(&ev, &m, spec)?;
            println!(
                "{} [{}]: {size}x{size} table ({} mu axis, alpha axis uniform in {}) in {:.2} s",
                m.name,
                vkbrdf::lut::single_scatter(&m).variant_key(),
                mu_axis,
                if linear_alpha {
                    "alpha"
                } else {
                    "r = sqrt(alpha)"
                },
                t0.elapsed().as_secs_f64()
            );
            if measure {
                let e = vkbrdf::lut::interpolation_error(&ev, &m, &t, (samples * 4).min(1 << 24))?;
                println!(
                    "  bilinear interpolation error at cell centres (mu >= 1e-3): max {:.2e} at mu {:.3e} alpha {:.3e}, rms {:.2e} (direct estimate 1 sigma <= {:.1e})",
                    e.max, e.worst_mu, e.worst_alpha, e.rms, e.mc_sigma
                );
            }
            vkbrdf::lut::write(&t, &m, out.as_deref(), npy.as_deref())?;
            Ok(ExitCode::SUCCESS)
        }
        Cmd::ExportMerl {
            m,
            roughness,
            backend,
            out,
            d,
        } => {
            let mut model = m.build()?;
            check_writable(&out)?;
            let values = merl_values(&mut model, roughness, backend, &d)?;
            let merl = vkbrdf::merl::Merl {
                values: (0..3)
                    .flat_map(|c| values.chunks(3).map(move |p| f64::from(p[c])))
                    .collect(),
            };
            merl.write(&out)?;
            println!(
                "{}: MERL 90x90x180 ({backend}) -> {}",
                model.name,
                out.display()
            );
            Ok(ExitCode::SUCCESS)
        }
        Cmd::Compare {
            merl,
            m,
            roughness,
            json,
            exr,
            d,
        } => {
            let mut model = m.build()?;
            for p in json.iter().chain(exr.iter()) {
                check_writable(p)?;
            }
            let table = vkbrdf::merl::Merl::read(&merl)?;
            let values = merl_values(&mut model, roughness, Backend::Gpu, &d)?;
            let c = vkbrdf::merl::compare(&model.name, &values, &table);
            println!(
                "{} vs {}: {} samples ({} skipped: unmeasured or below a horizon); relative error median {:.3e}, p90 {:.3e}, p99 {:.3e}; rms log ratio {:.3e}; max abs {:.3e}",
                c.model,
                merl.display(),
                c.samples,
                c.skipped,
                c.rel_median,
                c.rel_p90,
                c.rel_p99,
                c.rms_log,
                c.max_abs
            );
            if let Some(j) = &json {
                write_json(j, &c)?;
            }
            if let Some(e) = &exr {
                use vkbrdf::merl::{N, N_PD, N_TD, N_TH, index};
                let k = N_PD / 2;
                let (mut diff, mut mv, mut fv) = (
                    vec![0f32; N_TH * N_TD * 3],
                    vec![0f32; N_TH * N_TD * 3],
                    vec![0f32; N_TH * N_TD * 3],
                );
                for j in 0..N_TD {
                    for i in 0..N_TH {
                        let p = index(i, j, k);
                        let o = ((N_TD - 1 - j) * N_TH + i) * 3;
                        for ch in 0..3 {
                            let a = table.values[ch * N + p];
                            let b = f64::from(values[p * 3 + ch]);
                            mv[o + ch] = a as f32;
                            fv[o + ch] = b as f32;
                            diff[o + ch] = if a >= 0.0 { (b - a).abs() as f32 } else { 0.0 };
                        }
                    }
                }
                Slice {
                    width: N_TH,
                    height: N_TD,
                    layers: vec![(String::new(), diff), ("merl".into(), mv), ("model".into(), fv)],
                    attributes: vec![
                        ("model".into(), model.name.clone()),
                        ("merl".into(), merl.display().to_string()),
                        ("axes".into(), "x = theta_h index (theta_h = 90 deg (i/90)^2), y = theta_d index (bottom row 0), phi_d = 90 deg; main layer |model - merl|".into()),
                    ],
                }
                .write(e)?;
            }
            Ok(ExitCode::SUCCESS)
        }
        Cmd::Run {
            scene,
            explain,
            tolerance,
            out,
            d,
        } => run_scene(&scene, explain, tolerance, &out, &d),
        Cmd::Cost {
            theta_i,
            theta_o,
            phi,
            roughness,
            quick,
            json,
            md,
            plot,
            d,
        } => {
            let g = GridArgs::endpoints(theta_i, theta_o, phi, roughness).build()?;
            for p in json.iter().chain(md.iter()).chain(plot.iter()) {
                check_writable(p)?;
            }
            let ev = d.open()?;
            let rows = vkbrdf::cost::report(&ev, &g, quick)?;
            let table = vkbrdf::cost::markdown(&rows);
            println!(
                "cost report on {} ({} points per model evaluation)\n\n{table}",
                ev.device().name,
                g.points()
            );
            if let Some(p) = &json {
                write_json(p, &rows)?;
            }
            if let Some(p) = &md {
                vkbrdf::output::write_bytes(p, table.as_bytes())?;
            }
            if let Some(p) = &plot {
                vkbrdf::output::plot::cost_plot(p, &rows)?;
            }
            Ok(ExitCode::SUCCESS)
        }
        Cmd::Bench {
            models,
            theta_i,
            theta_o,
            phi,
            roughness,
            runs,
            json,
            plot,
            d,
        } => {
            let g = GridArgs::endpoints(theta_i, theta_o, phi, roughness).build()?;
            for p in json.iter().chain(plot.iter()) {
                check_writable(p)?;
            }
            if !(1..=100).contains(&runs) {
                bail!("--runs must be in 1..=100");
            }
            let specs: Vec<String> = if models.is_empty() {
                PRESETS.iter().map(|p| p.name.to_string()).collect()
            } else {
                models
            };
            let ms = specs
                .iter()
                .map(|s| Model::parse(s))
                .collect::<vkbrdf::Result<Vec<_>>>()?;
            let ev = d.open()?;
            let roof = vkbrdf::bench::roofline(&ev)?;
            println!(
                "device {} ({}, {} stores): roofline {:.3e} FMA flop/s, {:.2} GB/s writes; grid {} points; medians of {runs} runs after a warm-up",
                ev.device().name,
                ev.device().driver,
                ev.stores.name(),
                roof.flops_per_s,
                roof.write_bytes_per_s * 1e-9,
                g.points()
            );
            println!(
                "{:<20} {:>12} {:>12} {:>12} {:>12} {:>12} {:>7} {:>12} {:>9}",
                "model",
                "gpu kernel/s",
                "gpu e2e/s",
                "e2e reuse/s",
                "cpu f32/s",
                "cpu f64/s",
                "flops",
                "roofline/s",
                "fraction"
            );
            let mut reps = Vec::new();
            for m in &ms {
                let r = vkbrdf::bench::bench(&ev, m, &g, runs, roof)?;
                println!(
                    "{:<20} {:>12.3e} {:>12.3e} {:>12.3e} {:>12.3e} {:>12.3e} {:>7} {:>12.3e} {:>9.3}",
                    r.model,
                    r.gpu_evals_per_s,
                    r.gpu_end_to_end_evals_per_s,
                    r.gpu_end_to_end_reused_evals_per_s,
                    r.cpu_f32_evals_per_s,
                    r.cpu_f64_evals_per_s,
                    r.cost.flops,
                    r.roofline_evals_per_s,
                    r.fraction_of_roofline
                );
                reps.push(r);
            }
            // The medians' spread: on a shared machine one busy run moves a figure by 2×.
            if runs > 1 {
                let spread: Vec<String> = reps
                    .iter()
                    .filter_map(|r| {
                        let (lo, hi) = r.samples.kernel_rate_range(r.points)?;
                        Some(format!("{} {lo:.2e}–{hi:.2e}", r.model))
                    })
                    .collect();
                println!("gpu kernel/s over the {runs} runs: {}", spread.join(", "));
            }
            if let Some(p) = &json {
                write_json(p, &reps)?;
            }
            if let Some(p) = &plot {
                vkbrdf::output::plot::bench_plot(p, &reps)?;
            }
            Ok(ExitCode::SUCCESS)
        }
        Cmd::Check {
            m,
            g,
            samples,
            replicas,
            json,
            plot,
            d,
        } => {
            let model = m.build()?;
            let grid = g.build()?;
            for p in json.iter().chain(plot.iter()) {
                check_writable(p)?;
            }
            if replicas < 2 || samples < replicas || samples > (1 << 26) {
                bail!("--replicas must be at least 2 and --samples between --replicas and 2^26");
            }
            let ev = d.open()?;
            let s = vkbrdf::physics::Sampling {
                samples,
                replicas,
                seed: 0x5eed,
            };
            let rep = vkbrdf::physics::check(&ev, &model, &grid, s)?;
            print_check(&rep);
            if let Some(j) = &json {
                write_json(j, &rep)?;
            }
            if let Some(p) = &plot {
                vkbrdf::output::plot::albedo_plot(p, &rep)?;
            }
            Ok(if rep.pass {
                ExitCode::SUCCESS
            } else {
                ExitCode::FAILURE
            })
        }
        Cmd::Stress {
            m,
            all,
            json,
            verbose,
            d,
        } => {
            if let Some(j) = &json {
                check_writable(j)?;
            }
            let models = if all {
                vkbrdf::stress::all_models()
            } else {
                vec![m.build()?]
            };
            let ev = d.open()?;
            let rep = vkbrdf::stress::run(&ev, &models, all)?;
            print_stress(&rep, verbose);
            if let Some(j) = &json {
                write_json(j, &rep)?;
            }
            Ok(if rep.failures == 0 {
                ExitCode::SUCCESS
            } else {
                ExitCode::FAILURE
            })
        }
    }
}

fn devices(json: bool) -> Result<ExitCode> {
    let list = vkbrdf::vk::list_devices()?;
    if json {
        println!("{}", serde_json::to_string_pretty(&list)?);
        return Ok(ExitCode::SUCCESS);
    }
    if list.is_empty() {
        bail!(
            "no Vulkan device found; install a driver (for a CPU device: `apt-get install mesa-vulkan-drivers`)"
        );
    }
    for d in &list {
        println!(
            "{}: {} ({}, Vulkan {}, {}) maxStorageBufferRange {} MiB, maxWorkGroupCount.x {}, timestamps {}, f64 {}, subgroup {}",
            d.index,
            d.name,
            d.kind,
            d.api_version,
            d.driver,
            d.max_storage_buffer_range >> 20,
            d.max_workgroup_count_x,
            if d.timestamps {
                format!("{} ns/tick", d.timestamp_period_ns)
            } else {
                "no".into()
            },
            d.float64,
            d.subgroup_size
        );
    }
    Ok(ExitCode::SUCCESS)
}

fn family<E: TermEnum>() -> serde_json::Value {
    E::ALL
        .iter()
        .map(|v| json!({"name": v.name(), "citation": v.citation(), "params": v.params()}))
        .collect()
}

fn models(json_out: bool) -> Result<ExitCode> {
    use vkbrdf::model::{Diffuse, Fresnel, Geometry, Ndf, Specular, Weighting};
    if json_out {
        let presets: Vec<_> = PRESETS
            .iter()
            .map(|p| json!({"name": p.name, "what": p.what, "terms": p.spec, "sets": p.sets}))
            .collect();
        let v = json!({
            "diffuse": family::<Diffuse>(), "specular": family::<Specular>(), "d": family::<Ndf>(),
            "g": family::<Geometry>(), "f": family::<Fresnel>(), "weight": family::<Weighting>(),
            "term": family::<Output>(), "params": PARAMS, "presets": presets,
        });
        println!("{}", serde_json::to_string_pretty(&v)?);
        return Ok(ExitCode::SUCCESS);
    }
    fn list<E: TermEnum>(title: &str) {
        println!("{title} ({}=):", E::KEY);
        for v in E::ALL {
            let p = v.params();
            let ps = if p.is_empty() {
                String::new()
            } else {
                format!("  [params: {}]", p.join(", "))
            };
            println!("  {:<24} {}{}", v.name(), v.citation(), ps);
        }
    }
    list::<Diffuse>("diffuse lobes");
    list::<Specular>("specular lobes (specular=microfacet is implied by d=/g=/f=)");
    list::<Ndf>("microfacet distributions");
    list::<Geometry>("masking-shadowing (as visibility V = G/(4 n.l n.v))");
    list::<Fresnel>("Fresnel");
    list::<Weighting>("composition");
    println!("parameters (--set NAME=V[,V,V]):");
    for p in PARAMS {
        let lo = if p.min_exclusive { "(" } else { "[" };
        println!(
            "  {:<14} {} {lo}{}, {}]  {}",
            p.name,
            if p.channels == 3 { "rgb   " } else { "scalar" },
            p.min,
            p.max,
            p.help
        );
    }
    println!(
        "roughness is a grid axis: --roughness r (alpha = r^2) or --alpha; alpha below {} is evaluated at {}",
        vkbrdf::grid::ALPHA_MIN,
        vkbrdf::grid::ALPHA_MIN
    );
    println!("presets (--model NAME):");
    for p in PRESETS {
        let sets: Vec<String> = p.sets.iter().map(|(k, v)| format!("{k}={v:?}")).collect();
        println!(
            "  {:<18} {}\n  {:<18} terms: {} {}",
            p.name,
            p.what,
            "",
            p.spec,
            sets.join(" ")
        );
    }
    Ok(ExitCode::SUCCESS)
}

fn sidecar(
    model: &Model,
    grid: &Grid,
    backend: Backend,
    device: Option<&str>,
    extra: serde_json::Value,
) -> serde_json::Value {
    json!({
        "model": model.name,
        "variant": model.variant_key().to_string(),
        "terms": model.terms_used().iter().map(|(r, n, c)| json!({"role": r, "term": n, "citation": c})).collect::<Vec<_>>(),
        "params": model.params,
        "f0_used": model.f0(),
        "grid": grid,
        "shape": [grid.roughness.len(), grid.theta_i.count, grid.theta_o.count, grid.phi.count, 3],
        "axes_degrees": {"theta_i": grid.theta_i.values(), "theta_o": grid.theta_o.values(), "phi": grid.phi.values()},
        "conventions": CONVENTIONS,
        "backend": backend,
        "device": device,
        "dtype": "float32",
        "extra": extra,
    })
}

fn eval(
    model: &mut Model,
    grid: &Grid,
    backend: Backend,
    out: &Path,
    d: &DeviceArgs,
) -> Result<ExitCode> {
    check_writable(out)?;
    let side = checked_sidecar(out)?;
    // Multiple-scattering models need their albedo table, which the GPU integrates.
    let needs_table = model.variant_key().ms != vkbrdf::model::MultiScatter::None;
    let ev = if backend == Backend::Gpu || needs_table {
        Some(d.open()?)
    } else {
        None
    };
    if let Some(ev) = &ev {
        ev.attach_lut(model)?;
    }
    let model = &*model;
    let t0 = Instant::now();
    let (values, device, extra) = match backend {
        Backend::Gpu => {
            let ev = ev.as_ref().context("no device")?;
            let run = ev.eval(model, grid)?;
            let extra = json!({"gpu_kernel_s": run.kernel_s, "gpu_wall_s": run.wall_s, "chunks": run.chunks, "alloc_retries": run.alloc_retries});
            (run.values, Some(ev.device().name.clone()), extra)
        }
        Backend::Cpu => (
            try_eval_cpu::<f32>(model, grid, &rounded_dirs(grid))?,
            None,
            json!({}),
        ),
        Backend::CpuF64 => {
            let v: Vec<f64> = try_eval_cpu(model, grid, &rounded_dirs(grid))?;
            (v.into_iter().map(|x| x as f32).collect(), None, json!({}))
        }
    };
    let secs = t0.elapsed().as_secs_f64();
    let shape = [
        grid.roughness.len() as u64,
        grid.theta_i.count as u64,
        grid.theta_o.count as u64,
        grid.phi.count as u64,
        3,
    ];
    write_npy(out, &shape, &values)?;
    write_sidecar(
        side.as_deref(),
        &sidecar(model, grid, backend, device.as_deref(), extra),
    )?;
    println!(
        "{}: {} points by {} in {:.3} s ({:.3e} evals/s) -> {} ({})",
        model.name,
        grid.points(),
        backend,
        secs,
        grid.points() as f64 / secs,
        out.display(),
        sidecar_note(side.as_deref())
    );
    Ok(ExitCode::SUCCESS)
}

/// The sidecar path of `out`, checked writable before any work; none beside a device or pipe.
fn checked_sidecar(out: &Path) -> Result<Option<PathBuf>> {
    let side = vkbrdf::output::sidecar_path(out);
    if let Some(side) = &side {
        check_writable(side)?;
    }
    Ok(side)
}

/// Writes the sidecar where there is one.
fn write_sidecar(side: Option<&Path>, value: &serde_json::Value) -> Result<()> {
    if let Some(side) = side {
        write_json(side, value)?;
    }
    Ok(())
}

/// The summary line's note on the sidecar: `+ x.json`, or why there is none.
fn sidecar_note(side: Option<&Path>) -> String {
    match side {
        Some(p) => format!("+ {}", p.display()),
        None => "no sidecar beside a device or pipe".into(),
    }
}

/// `eval --stream`: the .npy is written chunk by chunk as the GPU produces it (memory bounded by one
/// chunk), atomically like every output.
fn eval_stream(model: &mut Model, grid: &Grid, out: &Path, d: &DeviceArgs) -> Result<ExitCode> {
    use npyz::WriterBuilder;
    check_writable(out)?;
    let side = checked_sidecar(out)?;
    let mut ev = d.open()?;
    // 64 MiB chunks: the output buffer and the file writer's buffer are all the memory this needs.
    ev.chunk_bytes = ev.chunk_bytes.min(64 << 20);
    ev.attach_lut(model)?;
    let shape = [
        grid.roughness.len() as u64,
        grid.theta_i.count as u64,
        grid.theta_o.count as u64,
        grid.phi.count as u64,
        3,
    ];
    let t0 = Instant::now();
    let mut run = None;
    vkbrdf::output::atomic_write(out, |w| {
        let mut npy = npyz::WriteOptions::<f32>::new()
            .default_dtype()
            .shape(&shape)
            .writer(w)
            .begin_nd()?;
        let r = ev
            .stream(model, grid, &mut |vals| {
                // atomic_write names the file once, around whatever this returns.
                npy.extend(vals.iter().copied())
                    .map_err(|e| vkbrdf::Error::invalid(e.to_string()))
            })
            .map_err(std::io::Error::other)?;
        run = Some(r);
        npy.finish()
    })?;
    let run = run.context("stream produced no run")?;
    let secs = t0.elapsed().as_secs_f64();
    let extra = json!({"gpu_kernel_s": run.kernel_s, "gpu_wall_s": run.wall_s, "chunks": run.chunks, "alloc_retries": run.alloc_retries, "streamed": true});
    write_sidecar(
        side.as_deref(),
        &sidecar(model, grid, Backend::Gpu, Some(&ev.device().name), extra),
    )?;
    println!(
        "{}: {} points streamed by gpu in {:.3} s ({:.3e} evals/s, {} chunks) -> {} ({})",
        model.name,
        grid.points(),
        secs,
        grid.points() as f64 / secs,
        run.chunks,
        out.display(),
        sidecar_note(side.as_deref())
    );
    Ok(ExitCode::SUCCESS)
}

fn print_parity(r: &vkbrdf::parity::ParityReport) {
    println!(
        "parity {} [{}] on {}: {} points",
        r.model, r.variant, r.device, r.points
    );
    println!(
        "  max abs err {:.3e}, max rel err {:.3e} (floor {:.0e} of each roughness slice's max), tolerance {:.1e}",
        r.max_abs_err, r.max_rel_err, r.rel_floor, r.tolerance
    );
    println!(
        "  ulp p50 {} p99 {} max {}",
        r.ulp_p50, r.ulp_p99, r.ulp_max
    );
    println!(
        "  gpu nan/inf/neg {}/{}/{}, cpu nan/inf/neg {}/{}/{}",
        r.gpu_nan, r.gpu_inf, r.gpu_negative, r.cpu_nan, r.cpu_inf, r.cpu_negative
    );
    println!(
        "  input rounding alone (f32 direction tables vs exact f64): {:.3e} relative",
        r.input_rounding_rel_err
    );
    println!("  worst points (r, theta_i, theta_o, phi, channel: gpu vs ref, rel, ulp):");
    for w in &r.worst {
        println!(
            "    r={:.4} ti={:.3} to={:.3} phi={:.3} c{}: {:.9e} vs {:.9e}  rel {:.2e}  ulp {}",
            w.roughness,
            w.theta_i,
            w.theta_o,
            w.phi,
            w.channel,
            w.gpu,
            w.reference,
            w.rel_err,
            w.ulp
        );
    }
    println!("  {}", if r.pass { "PASS" } else { "FAIL" });
}

/// A model's values at the MERL sample directions, RGB interleaved.
fn merl_values(
    model: &mut Model,
    roughness: f64,
    backend: Backend,
    d: &DeviceArgs,
) -> Result<Vec<f32>> {
    if !(0.0..=1.0).contains(&roughness) {
        bail!("--roughness must be in [0, 1]");
    }
    let recs = vkbrdf::merl::sample_records();
    let pts: Vec<f32> = recs.iter().flat_map(|r| r.map(|x| x as f32)).collect();
    let rt = rough_table(&rough_values(&[roughness], false));
    let needs_table = model.variant_key().ms != vkbrdf::model::MultiScatter::None;
    let ev = if backend == Backend::Gpu || needs_table {
        Some(d.open()?)
    } else {
        None
    };
    if let Some(ev) = &ev {
        ev.attach_lut(model)?;
    }
    let key = model.variant_key();
    Ok(match (backend, &ev) {
        (Backend::Gpu, Some(ev)) => ev.eval_points(&key, model, &pts, &rt)?.values,
        _ => {
            let p64: Vec<f64> = pts.iter().map(|&x| f64::from(x)).collect();
            if backend == Backend::Cpu {
                try_eval_cpu_key::<f32>(&key, model, &p64, Layout::Points(recs.len()), &rt)?
            } else {
                let v: Vec<f64> =
                    try_eval_cpu_key(&key, model, &p64, Layout::Points(recs.len()), &rt)?;
                v.into_iter().map(|x| x as f32).collect()
            }
        }
    })
}

fn run_scene(
    path: &Path,
    explain: bool,
    tolerance: Option<f64>,
    out: &Path,
    d: &DeviceArgs,
) -> Result<ExitCode> {
    let scene = vkbrdf::scene::Scene::load(path)?;
    if let Some(t) = tolerance {
        if !(t.is_finite() && t > 0.0 && t < 1.0) {
            bail!("--tolerance {t} must be in (0, 1)");
        }
    }
    let tolerance = tolerance.or(scene.tolerance);
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    check_writable(&out.join("report.json"))?;
    let ev = d.open()?;
    let grid = &scene.grid;
    println!(
        "scene {}: {} materials, {} points each, on {}",
        path.display(),
        scene.materials.len(),
        grid.points(),
        ev.device().name
    );
    let mut report = Vec::new();
    let mut all_pass = true;
    for mat in &scene.materials {
        let mut model = mat.model.clone();
        println!(
            "material {} ({}) [{}]",
            mat.name,
            mat.spec,
            model.variant_key()
        );
        if explain {
            for (role, term, why) in vkbrdf::scene::explain_roles(&mat.spec, &model) {
                println!("  {role:<8} {term:<22} {why}");
            }
            let key = model.variant_key();
            let defines = vkbrdf::eval::eval_defines(&key);
            let spirv =
                vkbrdf::shader::compile_with("eval.comp", &defines, &key.to_string(), false)?;
            let fns = vkbrdf::shader::function_names(&spirv)?;
            let opt = vkbrdf::shader::compile("eval.comp", &defines, &key.to_string())?;
            println!(
                "  SPIR-V: {} words optimised ({} unoptimised); functions compiled in: {}",
                opt.len(),
                spirv.len(),
                fns.join(", ")
            );
        }
        let mut decisions = Vec::new();
        if let Some(t) = tolerance {
            let (chosen, ds) = vkbrdf::cull::cull(&ev, &model, grid, t)?;
            for dcs in &ds {
                println!(
                    "  cull [{}] {}: error {:.2e} -> {} ({})",
                    dcs.axis,
                    dcs.change,
                    dcs.error,
                    if dcs.kept { "kept" } else { "not kept" },
                    dcs.why
                );
            }
            model = chosen;
            decisions = ds;
        }
        ev.attach_lut(&mut model)?;
        let rep = vkbrdf::parity::run(&ev, &model, grid)?;
        all_pass &= rep.pass;
        println!(
            "  [{}] max rel err {:.2e} (tol {:.0e}), kernel {:.1} ms, {:.3e} evals/s: {}",
            rep.variant,
            rep.max_rel_err,
            rep.tolerance,
            rep.gpu_kernel_s * 1e3,
            grid.points() as f64 / rep.gpu_kernel_s.max(1e-12),
            if rep.pass { "PASS" } else { "FAIL" }
        );
        let mut files = Vec::new();
        if scene.npy || !scene.slices.is_empty() {
            let run = ev.eval(&model, grid)?;
            if scene.npy {
                let shape = [
                    grid.roughness.len() as u64,
                    grid.theta_i.count as u64,
                    grid.theta_o.count as u64,
                    grid.phi.count as u64,
                    3,
                ];
                let npy = out.join(format!("{}.npy", mat.name));
                write_npy(&npy, &shape, &run.values)?;
                write_json(
                    &npy.with_extension("json"),
                    &sidecar(
                        &model,
                        grid,
                        Backend::Gpu,
                        Some(&ev.device().name),
                        json!({"gpu_kernel_s": run.kernel_s, "material": mat.name}),
                    ),
                )?;
                files.push(npy.display().to_string());
            }
        }
        for s in &scene.slices {
            let rus = *s == vkbrdf::scene::SliceKind::Rusinkiewicz;
            let stem = format!(
                "{}-{}",
                mat.name,
                if rus { "rusinkiewicz" } else { "theta-o-phi" }
            );
            let mid_r = grid.roughness[grid.roughness.len() / 2].r;
            let written = standard_slice(&model, rus, mid_r, out, &stem, d)?;
            files.push(written.display().to_string());
        }
        report.push(json!({
            "material": mat.name,
            "model": mat.spec,
            "variant": rep.variant,
            "terms": model.terms_used().iter().map(|(r, n, c)| json!({"role": r, "term": n, "citation": c})).collect::<Vec<_>>(),
            "params": model.params,
            "parity": {"max_rel_err": rep.max_rel_err, "ulp_p99": rep.ulp_p99, "tolerance": rep.tolerance, "pass": rep.pass},
            "gpu_kernel_s": rep.gpu_kernel_s,
            "gpu_evals_per_s": grid.points() as f64 / rep.gpu_kernel_s.max(1e-12),
            "culling": decisions,
            "outputs": files,
        }));
    }
    if scene.report {
        write_json(
            &out.join("report.json"),
            &json!({"scene": path.display().to_string(), "device": ev.device().name, "grid": grid, "tolerance": tolerance, "materials": report, "conventions": CONVENTIONS}),
        )?;
    }
    println!("outputs in {}/", out.display());
    Ok(if all_pass {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    })
}

fn print_check(r: &vkbrdf::physics::CheckReport) {
    println!(
        "check {} [{}] on {}: {} points",
        r.model, r.variant, r.device, r.points
    );
    println!(
        "  census: {} negative, {} NaN, {} Inf",
        r.negative, r.nan, r.inf
    );
    for w in &r.census_worst {
        println!(
            "    r={:.4} ti={:.3} to={:.3} phi={:.3} c{}: {:e}",
            w.0, w.1, w.2, w.3, w.4, w.5
        );
    }
    println!(
        "  reciprocity: max {:.3e}, p99 {:.3e} relative asymmetry{}",
        r.reciprocity_max_rel,
        r.reciprocity_p99_rel,
        if r.reciprocal_by_design {
            ""
        } else {
            " (not reciprocal by design)"
        }
    );
    println!(
        "  white furnace: max E = {:.6} ± {:.1e} (1 sigma; {} samples in {} scrambled replicas per value) -> {}",
        r.max_albedo,
        r.max_albedo_err,
        r.sampling.samples,
        r.sampling.replicas,
        if r.energy_conserving {
            "E <= 1 within 3 sigma"
        } else {
            "GAINS ENERGY"
        }
    );
    if let Some(why) = r.known_energy_gain {
        println!("  known to gain energy: {why}");
    }
    let mut last = f64::NAN;
    for a in &r.albedo {
        if a.roughness != last {
            print!("\n  r={:.3} (alpha {:.4}):", a.roughness, a.alpha);
            last = a.roughness;
        }
        print!(
            " {:.0}deg {:.4}",
            a.theta_o,
            a.albedo.iter().fold(0.0f64, |m, &x| m.max(x))
        );
    }
    println!();
    println!("  {}", if r.pass { "PASS" } else { "FAIL" });
}

fn print_stress(r: &vkbrdf::stress::Report, verbose: bool) {
    println!(
        "stability suite on {}: GPU f32 vs CPU f64 (rel floor 1e-6 of each case's max)",
        r.device
    );
    println!(
        "{:<44} {:<36} {:>7} {:>10} {:>8} {:>9} {:>10}  result",
        "model", "case", "points", "max_rel", "tol", "nan/inf/-", "recip"
    );
    let mut last = String::new();
    let mut model_rows = (0, 0);
    for row in &r.rows {
        if row.model != last {
            if !last.is_empty() && !verbose {
                println!(
                    "{:<44} {} cases, {} failed",
                    last, model_rows.0, model_rows.1
                );
            }
            last = row.model.clone();
            model_rows = (0, 0);
        }
        model_rows.0 += 1;
        if !row.pass {
            model_rows.1 += 1;
        }
        if verbose || !row.pass {
            let recip = row
                .reciprocity_max_rel
                .map_or("n/a".to_string(), |x| format!("{x:.1e}"));
            let failed: Vec<&str> = row
                .properties
                .iter()
                .filter(|p| !p.1)
                .map(|p| p.0.as_str())
                .collect();
            println!(
                "{:<44} {:<36} {:>7} {:>10.2e} {:>8.0e} {:>4}/{:<4} {:>10}  {}",
                row.model,
                row.case,
                row.points,
                row.max_rel_err,
                row.tolerance,
                row.gpu_bad,
                row.cpu_bad,
                recip,
                if row.pass {
                    "ok".to_string()
                } else {
                    format!("FAIL: {}", failed.join("; "))
                }
            );
            if let (false, Some((rec, a, g, c))) = (row.pass, row.worst) {
                println!(
                    "    worst at cos/sin ti {:e}/{:e} to {:e}/{:e} phi {:e}/{:e}, alpha {a:e}: gpu {g:.9e} ref {c:.9e}",
                    rec[0], rec[1], rec[2], rec[3], rec[4], rec[5]
                );
            }
        }
    }
    if !last.is_empty() && !verbose {
        println!(
            "{:<44} {} cases, {} failed",
            last, model_rows.0, model_rows.1
        );
    }
    for (name, ok, detail) in &r.limits {
        println!(
            "limit: {name}: {} ({detail})",
            if *ok { "ok" } else { "FAIL" }
        );
    }
    println!(
        "{} rows, {} limits, {} failures",
        r.rows.len(),
        r.limits.len(),
        r.failures
    );
}

fn axis_of(name: &str) -> Result<usize> {
    match name {
        "theta-i" | "theta_i" => Ok(0),
        "theta-o" | "theta_o" => Ok(1),
        "phi" => Ok(2),
        "roughness" => Ok(3),
        _ => bail!("unknown axis `{name}`; axes: theta-i, theta-o, phi, roughness"),
    }
}

/// The two slices demo and scene runs write: the Rusinkiewicz (θh, θd) slice at φd = 90°, or θo × φ
/// at θi = 45°, at roughness `r`, as `<stem>.exr` (with cpu and diff layers) and `<stem>.png`.
fn standard_slice(
    model: &Model,
    rusinkiewicz: bool,
    r: f64,
    out: &Path,
    stem: &str,
    d: &DeviceArgs,
) -> Result<PathBuf> {
    let args = SliceArgs {
        m: ModelArgs {
            model: model.name.clone(),
            set: vec![],
        },
        g: GridArgs::endpoints(
            "0:90:91".into(),
            "0:90:181".into(),
            "0:360:361".into(),
            format!("{r}"),
        ),
        x: "theta-o".into(),
        y: "phi".into(),
        fix: vec!["theta-i=45".into(), format!("roughness={r}")],
        rusinkiewicz,
        phi_d: 90.0,
        size: 256,
        term: None,
        layers: true,
        out: out.join(format!("{stem}.exr")),
        png: Some(out.join(format!("{stem}.png"))),
        d: d.clone(),
    };
    slice_model(&args, model.clone())?;
    Ok(args.out)
}

fn slice(a: &SliceArgs) -> Result<ExitCode> {
    slice_model(a, a.m.build()?)
}

fn slice_model(a: &SliceArgs, model: Model) -> Result<ExitCode> {
    let output = match &a.term {
        Some(t) => vkbrdf::model::terms::parse_term::<Output>(t)?,
        None => Output::Brdf,
    };
    let key = model.variant_key().with_output(output)?;
    check_writable(&a.out)?;
    if let Some(p) = &a.png {
        check_writable(p)?;
    }
    let mut fixed = [45.0, 45.0, 180.0, 0.5];
    for f in &a.fix {
        let (k, v) = f
            .split_once('=')
            .with_context(|| format!("--fix `{f}` is not AXIS=VALUE"))?;
        let v: f64 = v
            .trim()
            .parse()
            .ok()
            .filter(|v: &f64| v.is_finite())
            .with_context(|| format!("--fix {k}: `{v}` is not a number"))?;
        fixed[axis_of(k.trim())?] = v;
    }
    let (points, w, h, attrs, rough) = if a.rusinkiewicz {
        let pts = vkbrdf::slice::rusinkiewicz_points(a.size, a.size, a.phi_d, true)?;
        let rv = rough_values(&[fixed[3]], false);
        let attrs = vec![(
            "axes".to_string(),
            format!(
                "x = theta_h in [0, 90] deg with MERL's square-root spacing (theta_h = 90 (k/(n-1))^2); y = theta_d in [0, 90] deg, bottom row 0; phi_d = {} deg; r = {}",
                a.phi_d, fixed[3]
            ),
        )];
        (pts, a.size, a.size, attrs, rv)
    } else {
        let (xa, ya) = (axis_of(&a.x)?, axis_of(&a.y)?);
        if xa == ya {
            bail!("--x and --y must be different axes");
        }
        let grid = a.g.build()?;
        let axis_vals = |i: usize| -> Vec<f64> {
            match i {
                0 => grid.theta_i.values(),
                1 => grid.theta_o.values(),
                2 => grid.phi.values(),
                _ => grid.roughness.iter().map(|r| r.r).collect(),
            }
        };
        let (xs, ys) = (axis_vals(xa), axis_vals(ya));
        let rough_axis = xa == 3 || ya == 3;
        let rvals: Vec<f64> = if rough_axis {
            grid.roughness.iter().map(|r| r.alpha).collect()
        } else {
            vec![
                if grid.roughness_kind == vkbrdf::grid::RoughnessKind::Alpha {
                    fixed[3]
                } else {
                    fixed[3] * fixed[3]
                },
            ]
        };
        if !(0.0..=90.0).contains(&fixed[0])
            || !(0.0..=90.0).contains(&fixed[1])
            || !(0.0..=1.0).contains(&fixed[3])
        {
            bail!("--fix values out of range (theta in 0..90 degrees, roughness in 0..1)");
        }
        let rv = rough_values(&rvals, true);
        // One record per (x, y) for the angle axes; roughness varies through the roughness table.
        let (w, h) = (xs.len(), ys.len());
        let (nx_pts, ny_pts) = (if xa == 3 { 1 } else { w }, if ya == 3 { 1 } else { h });
        let mut pts = Vec::with_capacity(nx_pts * ny_pts * 6);
        for &yv in ys.iter().take(ny_pts) {
            for &xv in xs.iter().take(nx_pts) {
                let mut c = fixed;
                if xa != 3 {
                    c[xa] = xv;
                }
                if ya != 3 {
                    c[ya] = yv;
                }
                let (cti, sti) = vkbrdf::grid::cos_sin_deg(c[0]);
                let (cto, sto) = vkbrdf::grid::cos_sin_deg(c[1]);
                let (cp, sp) = vkbrdf::grid::cos_sin_deg(c[2]);
                pts.extend([cti, sti, cto, sto, cp, sp].map(|x| x as f32));
            }
        }
        let attrs = vec![(
            "axes".to_string(),
            format!(
                "x = {} ({} samples {:?}..{:?}), y = {} (bottom row = first sample), fixed theta_i={} theta_o={} phi={} r={}",
                a.x,
                w,
                xs.first(),
                xs.last(),
                a.y,
                fixed[0],
                fixed[1],
                fixed[2],
                fixed[3]
            ),
        )];
        (pts, w, h, attrs, rv)
    };
    let rt = rough_table(&rough);
    let ev = a.d.open()?;
    let mut model = model;
    ev.attach_lut(&mut model)?;
    let run = ev.eval_points(&key, &model, &points, &rt)?;
    let npts = points.len() / 6;
    let reference: Vec<f64> = try_eval_cpu_key(
        &key,
        &model,
        &points.iter().map(|&x| f64::from(x)).collect::<Vec<_>>(),
        Layout::Points(npts),
        &rt,
    )?;
    // Values are [rough][points][3]: arrange into rows of the image.
    let rough_on_x = !a.rusinkiewicz && axis_of(&a.x)? == 3;
    let rough_on_y = !a.rusinkiewicz && axis_of(&a.y)? == 3;
    let pick = |src: &dyn Fn(usize) -> f32| -> Vec<f32> {
        let mut img = vec![0f32; w * h * 3];
        for j in 0..h {
            for i in 0..w {
                let (ri, pi) = if rough_on_x {
                    (i, j)
                } else if rough_on_y {
                    (j, i)
                } else {
                    (0, j * w + i)
                };
                // Row 0 is the top of the image: the last y sample (y grows upwards, as in a plot
                // and in BRDF Explorer's image slice).
                let row = h - 1 - j;
                for c in 0..3 {
                    img[(row * w + i) * 3 + c] = src((ri * npts + pi) * 3 + c);
                }
            }
        }
        img
    };
    let gpu_img = pick(&|k| run.values[k]);
    let mut layers = vec![(String::new(), gpu_img.clone())];
    if a.layers {
        layers.push(("cpu".into(), pick(&|k| reference[k] as f32)));
        layers.push((
            "diff".into(),
            pick(&|k| (f64::from(run.values[k]) - reference[k]).abs() as f32),
        ));
    }
    let mut attributes = attrs;
    attributes.push(("model".into(), model.name.clone()));
    attributes.push(("variant".into(), key.to_string()));
    attributes.push(("params".into(), serde_json::to_string(&model.params)?));
    attributes.push(("conventions".into(), CONVENTIONS.into()));
    attributes.push(("device".into(), ev.device().name.clone()));
    attributes.push((
        "value".into(),
        format!("{} ({})", output.name(), output.citation()),
    ));
    Slice {
        width: w,
        height: h,
        layers,
        attributes,
    }
    .write(&a.out)?;
    if let Some(p) = &a.png {
        png_out::write_png_log(p, w, h, &gpu_img, 4.0)?;
    }
    println!(
        "{} [{}]: {}x{} slice -> {}",
        model.name,
        key,
        w,
        h,
        a.out.display()
    );
    Ok(ExitCode::SUCCESS)
}

#[allow(clippy::too_many_arguments)]
fn sphere(
    model: &Model,
    lt: f64,
    lp: f64,
    r: f64,
    size: usize,
    out: &Path,
    png: Option<&Path>,
    d: &DeviceArgs,
) -> Result<ExitCode> {
    if !(0.0..=1.0).contains(&r) || !lt.is_finite() || !lp.is_finite() {
        bail!("--roughness must be in [0, 1] and light angles finite");
    }
    if !(8..=4096).contains(&size) {
        bail!("--size must be in 8..=4096");
    }
    check_writable(out)?;
    if let Some(p) = png {
        check_writable(p)?;
    }
    let px = vkbrdf::slice::sphere_points(size, lt, lp);
    let pts: Vec<f32> = px
        .iter()
        .flat_map(|p| {
            p.map_or([0.0, 1.0, 1.0, 0.0, 1.0, 0.0], |(rec, _)| rec)
                .map(|x| x as f32)
        })
        .collect();
    let rt = rough_table(&rough_values(&[r], false));
    let ev = d.open()?;
    let mut owned = model.clone();
    ev.attach_lut(&mut owned)?;
    let model = &owned;
    let run = ev.eval_points(&model.variant_key(), model, &pts, &rt)?;
    // L_o = f_r E n.l with irradiance E = π (a white Lambertian facing the light has radiance 1).
    let mut img = vec![0f32; size * size * 3];
    for (i, p) in px.iter().enumerate() {
        if let Some((_, nl)) = p {
            for c in 0..3 {
                img[i * 3 + c] = run.values[i * 3 + c] * std::f32::consts::PI * *nl as f32;
            }
        }
    }
    let is_png = out
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("png"));
    if is_png {
        png_out::write_png_clamped(out, size, size, &img)?;
    } else {
        Slice {
            width: size,
            height: size,
            layers: vec![(String::new(), img.clone())],
            attributes: vec![
                ("model".into(), model.name.clone()),
                ("variant".into(), model.variant_key().to_string()),
                ("params".into(), serde_json::to_string(&model.params)?),
                ("view".into(), format!("orthographic camera on +z; directional light theta={lt} phi={lp} deg; L_o = f_r * pi * n.l; r = {r}")),
                ("device".into(), ev.device().name.clone()),
            ],
        }
        .write(out)?;
        if let Some(p) = png {
            png_out::write_png_clamped(p, size, size, &img)?;
        }
    }
    println!("{}: sphere {size}x{size} -> {}", model.name, out.display());
    Ok(ExitCode::SUCCESS)
}

fn demo(out: &Path, d: &DeviceArgs) -> Result<ExitCode> {
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    let ev = d.open()?;
    let dev = ev.device().clone();
    println!("vkbrdf demo on {} ({}, {})", dev.name, dev.kind, dev.driver);
    let grid = Grid::whole_domain(46, 46, 73, 0.01, 8)?;
    println!(
        "grid: theta_i 0:90:46, theta_o 0:90:46, phi 0:360:73, r 0.01:1:8 = {} points",
        grid.points()
    );
    let mut all_pass = true;
    let mut summary = Vec::new();
    for name in ["ue4", "frostbite"] {
        let model = Model::preset(name)?;
        let rep = vkbrdf::parity::run(&ev, &model, &grid)?;
        print_parity(&rep);
        all_pass &= rep.pass;
        // Throughput of each backend on the same grid, side by side.
        let run = ev.eval(&model, &grid)?;
        let t = Instant::now();
        let _f32: Vec<f32> = try_eval_cpu(&model, &grid, &rounded_dirs(&grid))?;
        let cpu32 = t.elapsed().as_secs_f64();
        let n = grid.points() as f64;
        println!(
            "  throughput: gpu kernel {:.3e}/s, gpu end-to-end {:.3e}/s, cpu f32 {:.3e}/s ({} threads), cpu f64 {:.3e}/s",
            n / run.kernel_s,
            n / run.wall_s,
            n / cpu32,
            rayon::current_num_threads(),
            n / rep.cpu_f64_s
        );
        let shape = [grid.roughness.len() as u64, 46, 46, 73, 3];
        let npy = out.join(format!("{name}.npy"));
        write_npy(&npy, &shape, &run.values)?;
        write_json(
            &npy.with_extension("json"),
            &sidecar(
                &model,
                &grid,
                Backend::Gpu,
                Some(&dev.name),
                json!({"gpu_kernel_s": run.kernel_s}),
            ),
        )?;
        write_json(&out.join(format!("{name}-parity.json")), &rep)?;
        for (suffix, rus) in [("rusinkiewicz", true), ("theta-o-phi", false)] {
            standard_slice(&model, rus, 0.5, out, &format!("{name}-{suffix}"), d)?;
        }
        sphere(
            &model,
            45.0,
            0.0,
            0.5,
            256,
            &out.join(format!("{name}-sphere.exr")),
            Some(&out.join(format!("{name}-sphere.png"))),
            d,
        )?;
        summary.push(json!({"model": name, "pass": rep.pass, "max_rel_err": rep.max_rel_err, "gpu_kernel_evals_per_s": n / run.kernel_s, "cpu_f64_evals_per_s": n / rep.cpu_f64_s}));
    }
    write_json(
        &out.join("summary.json"),
        &json!({"device": dev.name, "models": summary}),
    )?;
    println!("outputs in {}/", out.display());
    Ok(if all_pass {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    })
}
