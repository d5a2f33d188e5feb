//! The command line: one file per command, the flag groups they share, and the one place that
//! reads the environment (`VKBRDF_*`, mapped onto [`EvalOptions`]) or prints.

/// Prints a line of a command's report with [`say_line`]: on stdout, or on stderr when stdout
/// carries the data (`--out /dev/stdout`); a failed write is an error of the run.
macro_rules! say {
    ($($t:tt)*) => {
        $crate::cli::say_line(format_args!($($t)*))?
    };
}

pub mod bench;
pub mod check;
pub mod chi2;
pub mod compare;
pub mod cost;
pub mod demo;
pub mod devices;
pub mod eval;
pub mod explore;
pub mod export_merl;
pub mod fit;
pub mod lut;
pub mod models;
pub mod parity;
pub mod print;
pub mod probe;
pub mod report;
pub mod run;
pub mod slice;
pub mod sphere;
pub mod stress;

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use anyhow::{Context, Result};
use clap::Args;

use vkbrdf::grid::GridSpec;
use vkbrdf::io::check_writable;
use vkbrdf::vk::DeviceSelector;
use vkbrdf::{EvalOptions, Evaluator, Grid, Model};

/// The model flags every command that evaluates a model takes.
#[derive(Args, Clone, Debug)]
pub struct ModelArgs {
    /// Preset (ue4, frostbite, classic, oren-nayar-blinn) or terms, e.g. diffuse=lambert,d=ggx,g=smith-correlated,f=schlick.
    #[arg(long, default_value = "ue4")]
    pub model: String,
    /// Parameter NAME=V[,V,V] (repeatable), e.g. --set albedo=0.8,0.6,0.4 --set metallic=1.
    #[arg(long = "set", value_name = "NAME=V")]
    pub set: Vec<String>,
    /// A user file's float parameter on the roughness axis: NAME=V,V,… or NAME=START:END:COUNT
    /// (values as given).
    #[arg(long, value_name = "NAME=VALUES")]
    pub sweep: Option<String>,
}

impl ModelArgs {
    /// The model with every `--set` applied (and the `--sweep` parameter bound).
    pub fn build(&self) -> Result<Model> {
        let sweep = self.sweep_values()?;
        read_model_input(&self.model);
        Ok(vkbrdf::io::brdf::load_model(
            &self.model,
            &self.set,
            sweep.as_ref().map(|(n, _)| n.as_str()),
        )?)
    }

    /// `--sweep` as (name, values).
    fn sweep_values(&self) -> Result<Option<(String, Vec<f64>)>> {
        let Some(s) = &self.sweep else {
            return Ok(None);
        };
        let (name, vals) = s
            .split_once('=')
            .with_context(|| format!("--sweep `{s}` is not NAME=V,V,… or NAME=START:END:COUNT"))?;
        let values = vkbrdf::grid::parse_sweep(name.trim(), vals)?;
        Ok(Some((name.trim().to_string(), values)))
    }

    /// `grid` for `model` ([`vkbrdf::io::brdf::fit_grid`] with `--sweep`); `g` the grid flags as
    /// given: a user file without `--sweep` has no roughness axis, so `--roughness` or `--alpha`
    /// given with it applies to nothing and is refused.
    /// The roughness axis is fitted to what `term` (the whole BRDF without one) reads
    /// ([`vkbrdf::io::brdf::fit_roughness`]).
    pub fn fit_grid(
        &self,
        model: &Model,
        g: &GridArgs,
        grid: Grid,
        term: Option<&str>,
    ) -> Result<Grid> {
        let sweep = self.sweep_values()?;
        if model.measured.is_some() && (g.roughness.is_some() || g.alpha.is_some()) {
            anyhow::bail!(
                "{}: a measured file has no roughness axis: --roughness/--alpha apply to nothing",
                self.model
            );
        }
        if model.measured.is_some() && grid.phi_i.is_some() {
            anyhow::bail!(
                "{}: the measurement is isotropic: every --phi-i slice would be the same (drop --phi-i)",
                self.model
            );
        }
        if model.user.is_some() && sweep.is_none() && (g.roughness.is_some() || g.alpha.is_some()) {
            anyhow::bail!(
                "{}: a user file has no roughness axis: --roughness/--alpha apply to nothing (sweep one of its parameters with --sweep NAME=…)",
                self.model
            );
        }
        let output = term
            .map(vkbrdf::model::terms::parse_term)
            .transpose()?
            .unwrap_or(vkbrdf::model::terms::Output::Brdf);
        let grid = vkbrdf::io::brdf::fit_roughness(
            model,
            output,
            grid,
            g.roughness.is_some() || g.alpha.is_some(),
        )?;
        Ok(vkbrdf::io::brdf::fit_grid(
            model,
            grid,
            sweep.as_ref().map(|(n, v)| (n.as_str(), v.as_slice())),
        )?)
    }
}

/// A model spec (a preset, terms, or a `.brdf`/`.glsl` file) with `NAME=V` settings applied; a
/// file is recorded as one of the run's inputs ([`read_input`]).
pub fn build_model(spec: &str, set: &[String]) -> Result<Model> {
    read_model_input(spec);
    Ok(vkbrdf::io::brdf::load_model(spec, set, None)?)
}

/// Records a model spec that names a file (a user file or a measured file) as one of the run's
/// inputs ([`read_input`]).
fn read_model_input(spec: &str) {
    if vkbrdf::io::brdf::is_file_spec(spec) || vkbrdf::measured::is_measured_spec(spec) {
        read_input(Path::new(spec));
    }
}

/// A byte count as `--memory-budget` takes it: a number with an optional K, M or G (powers of 1024).
pub fn parse_bytes(s: &str) -> std::result::Result<u64, String> {
    let t = s.trim();
    let (num, mult) = match t.char_indices().last() {
        Some((i, c)) if c.eq_ignore_ascii_case(&'k') => (&t[..i], 1u64 << 10),
        Some((i, c)) if c.eq_ignore_ascii_case(&'m') => (&t[..i], 1 << 20),
        Some((i, c)) if c.eq_ignore_ascii_case(&'g') => (&t[..i], 1 << 30),
        _ => (t, 1),
    };
    num.trim()
        .parse::<u64>()
        .ok()
        .and_then(|n| n.checked_mul(mult))
        .filter(|&n| n > 0)
        .ok_or_else(|| format!("`{s}` is not a positive byte count (e.g. 4G, 512M)"))
}

/// The files this run reads: no output may be one of them ([`check_io`]), whichever command
/// writes it.
static INPUTS: std::sync::Mutex<Vec<PathBuf>> = std::sync::Mutex::new(Vec::new());

/// Records `path` as a file the run reads.
pub fn read_input(path: &Path) {
    if let Ok(mut v) = INPUTS.lock() {
        v.push(path.to_path_buf());
    }
}

/// The grid flags every command that takes a grid takes; each command sets its own defaults
/// through [`GridArgs::or`].
#[derive(Args, Clone, Debug, Default)]
pub struct GridArgs {
    /// θi axis START:END:COUNT in degrees (0..90) [default: the command's].
    #[arg(long, allow_hyphen_values = true)]
    pub theta_i: Option<String>,
    /// θo axis START:END:COUNT in degrees (0..90).
    #[arg(long, allow_hyphen_values = true)]
    pub theta_o: Option<String>,
    /// φ (relative azimuth) axis START:END:COUNT in degrees (0..360; 180 = mirror plane).
    #[arg(long, allow_hyphen_values = true)]
    pub phi: Option<String>,
    /// Midpoint rule ((k+0.5)/COUNT) instead of endpoints included.
    #[arg(long)]
    pub midpoints: bool,
    /// Perceptual roughness r (α = r²): list 0.1,0.5,1 or range START:END:COUNT.
    #[arg(long, conflicts_with = "alpha", allow_hyphen_values = true)]
    pub roughness: Option<String>,
    /// α given directly: list or range.
    #[arg(long, allow_hyphen_values = true)]
    pub alpha: Option<String>,
    /// φ_i axis START:END:COUNT in degrees (0..360): the azimuth of ω_i from the tangent X, ω_o at
    /// φ_i + φ (anisotropic user files); adds an axis to the output.
    #[arg(long, allow_hyphen_values = true)]
    pub phi_i: Option<String>,
}

/// A command's default grid: θi, θo, φ axes and perceptual roughness.
pub struct GridDefaults {
    /// θi.
    pub theta_i: &'static str,
    /// θo.
    pub theta_o: &'static str,
    /// φ.
    pub phi: &'static str,
    /// Roughness.
    pub roughness: &'static str,
}

/// The grid of `eval`, `parity`, `check`, `slice`: 91 × 91 × 180 × 16.
pub const EVAL_GRID: GridDefaults = GridDefaults {
    theta_i: "0:90:91",
    theta_o: "0:90:91",
    phi: "0:360:180",
    roughness: "0.05:1:16",
};

impl GridArgs {
    /// The grid, flags over `d`'s defaults; `--phi-i` is refused (the command has no φ_i axis).
    pub fn build(&self, d: &GridDefaults) -> Result<Grid> {
        anyhow::ensure!(
            self.phi_i.is_none(),
            "--phi-i is taken by eval, parity and compare; this command evaluates at φ_i = 0"
        );
        Ok(self.spec(d).build()?)
    }

    /// The grid with its `--phi-i` axis when given.
    pub fn build_with_phi_i(&self, d: &GridDefaults) -> Result<Grid> {
        let g = self.spec(d).build()?;
        Ok(match &self.phi_i {
            Some(s) => g.with_phi_i(vkbrdf::grid::Axis::parse(
                "phi-i",
                s,
                self.midpoints,
                (0.0, 360.0),
            )?)?,
            None => g,
        })
    }

    /// The grid as text, flags over `d`'s defaults.
    pub fn spec(&self, d: &GridDefaults) -> GridSpec {
        GridSpec {
            theta_i: self.theta_i.clone().unwrap_or(d.theta_i.into()),
            theta_o: self.theta_o.clone().unwrap_or(d.theta_o.into()),
            phi: self.phi.clone().unwrap_or(d.phi.into()),
            midpoints: self.midpoints,
            roughness: self.roughness.clone().unwrap_or(d.roughness.into()),
            alpha: self.alpha.clone(),
        }
    }
}

/// The report outputs of `check`, `bench` and `cost`.
#[derive(Args, Clone, Debug)]
pub struct ReportArgs {
    /// Write the report as JSON.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Plot the report (.png or .svg): E(mu) with error bars for check, bars for bench, error
    /// against time and flops for cost.
    #[arg(long)]
    pub plot: Option<PathBuf>,
}

/// The image outputs of `slice` and `sphere`.
#[derive(Args, Clone, Debug)]
pub struct ImageArgs {
    /// Output .exr (a sphere may be written as .png alone).
    #[arg(long)]
    pub out: PathBuf,
    /// Also write a tone-mapped PNG preview here.
    #[arg(long)]
    pub png: Option<PathBuf>,
}

impl ImageArgs {
    /// Checks both paths before any work.
    pub fn check(&self) -> Result<()> {
        check_outputs(std::iter::once(&self.out).chain(&self.png))
    }
}

/// The device flag.
#[derive(Args, Clone, Debug)]
pub struct DeviceArgs {
    /// Vulkan device: INDEX or NAME-SUBSTRING (default: a GPU if present, else a CPU device).
    #[arg(long, default_value = "auto")]
    pub device: String,
}

impl DeviceArgs {
    /// The evaluator on the selected device, with the options of the environment.
    pub fn open(&self) -> Result<Evaluator> {
        self.open_with(|_| {})
    }

    /// [`DeviceArgs::open`] with the options adjusted by `tune` (a smaller chunk for streaming).
    pub fn open_with(&self, tune: impl FnOnce(&mut EvalOptions)) -> Result<Evaluator> {
        let mut opts = options_from_env()?;
        opts.device = self.device.parse::<DeviceSelector>()?;
        tune(&mut opts);
        Ok(Evaluator::new(&opts)?)
    }
}

/// A variable of the environment; empty counts as unset.
fn var(name: &str) -> Option<String> {
    std::env::var(name).ok().filter(|v| !v.is_empty())
}

/// The cache folder: `$VKBRDF_CACHE_DIR`, else `$XDG_CACHE_HOME/vkbrdf`, else `~/.cache/vkbrdf`;
/// none with `VKBRDF_NO_CACHE=1`.
pub fn cache_dir() -> Option<PathBuf> {
    if var("VKBRDF_NO_CACHE").is_some_and(|v| v == "1") {
        return None;
    }
    var("VKBRDF_CACHE_DIR")
        .map(PathBuf::from)
        .or_else(|| var("XDG_CACHE_HOME").map(|x| PathBuf::from(x).join("vkbrdf")))
        .or_else(|| var("HOME").map(|h| PathBuf::from(h).join(".cache/vkbrdf")))
}

/// The evaluator options the documented `VKBRDF_*` variables set (README, docs/faults.md):
/// `VKBRDF_VALIDATION=1`, `VKBRDF_CHUNK_BYTES=N`, `VKBRDF_STORES=vec4|pairs64`,
/// `VKBRDF_LOCAL_SIZE=N`, `VKBRDF_FAULT=KIND:N,…`, `VKBRDF_COPY_PAIRS=1`, and the cache folder ([`cache_dir`]). Warnings go
/// to stderr; a progress bar is drawn when stderr is a terminal.
pub fn options_from_env() -> Result<EvalOptions> {
    let parse_usize = |name: &str| -> Result<Option<usize>> {
        var(name)
            .map(|v| {
                v.trim()
                    .parse::<usize>()
                    .with_context(|| format!("{name}={v} is not a whole number"))
            })
            .transpose()
    };
    Ok(EvalOptions {
        device: DeviceSelector::Auto,
        validation: var("VKBRDF_VALIDATION").is_some_and(|v| v != "0"),
        chunk_bytes: parse_usize("VKBRDF_CHUNK_BYTES")?,
        stores: var("VKBRDF_STORES")
            .map(|v| vkbrdf::engine::OutputStores::parse(&v))
            .transpose()?,
        local_size: parse_usize("VKBRDF_LOCAL_SIZE")?,
        cache_dir: cache_dir(),
        poison_output: false,
        copy_pairs: var("VKBRDF_COPY_PAIRS").is_some_and(|v| v != "0"),
        faults: var("VKBRDF_FAULT")
            .map(|v| v.parse())
            .transpose()?
            .unwrap_or_default(),
        on_warning: Some(Arc::new(|msg: &str| eprintln!("vkbrdf: warning: {msg}"))),
        on_progress: Some(progress_bar()),
        fence_timeout_s: parse_usize("VKBRDF_FENCE_TIMEOUT_S")?.map(|v| v as u64),
        cancel: None,
    })
}

/// A progress bar on stderr, drawn only when stderr is a terminal, for work of several dispatches.
fn progress_bar() -> vkbrdf::engine::ProgressFn {
    let bar: std::sync::Mutex<Option<indicatif::ProgressBar>> = std::sync::Mutex::new(None);
    Arc::new(move |done: u64, total: u64| {
        let Ok(mut slot) = bar.lock() else { return };
        let b = slot.get_or_insert_with(|| {
            stderr_bar(
                total,
                "gpu points [{bar:30}] {pos}/{len} {per_sec} eta {eta}",
            )
        });
        b.set_length(total);
        b.set_position(done);
        if done >= total {
            b.finish_and_clear();
            *slot = None;
        }
    })
}

/// A bar of `len` steps on stderr in the style `template`, drawn only when stderr is a terminal.
pub fn stderr_bar(len: u64, template: &str) -> indicatif::ProgressBar {
    let b = indicatif::ProgressBar::with_draw_target(
        Some(len),
        indicatif::ProgressDrawTarget::stderr(),
    );
    if let Ok(style) = indicatif::ProgressStyle::with_template(template) {
        b.set_style(style);
    }
    b
}

/// Checks every output path before any work: each writable, none the same file as another.
pub fn check_outputs<'a>(paths: impl IntoIterator<Item = &'a PathBuf>) -> Result<()> {
    check_io(&[], paths)
}

/// [`check_outputs`] for a command that also reads `inputs`: no output may be one of them.
pub fn check_io<'a>(inputs: &[&Path], paths: impl IntoIterator<Item = &'a PathBuf>) -> Result<()> {
    let outs: Vec<&PathBuf> = paths.into_iter().collect();
    for p in &outs {
        check_writable(p)?;
    }
    let outs: Vec<&Path> = outs.iter().map(|p| p.as_path()).collect();
    let read: Vec<PathBuf> = INPUTS.lock().map(|v| v.clone()).unwrap_or_default();
    let all: Vec<&Path> = inputs
        .iter()
        .copied()
        .chain(read.iter().map(PathBuf::as_path))
        .collect();
    vkbrdf::io::check_distinct(&all, &outs)?;
    if outs.iter().any(|p| is_stdout(p)) {
        REPORT_TO_STDERR.store(true, Ordering::Relaxed);
    }
    Ok(())
}

/// Exit code of a verdict.
pub fn verdict(pass: bool) -> ExitCode {
    if pass {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    }
}

/// `out` and its sidecar path, both checked writable and distinct before any work; no sidecar
/// beside a device or pipe.
pub fn checked_sidecar(out: &PathBuf) -> Result<Option<PathBuf>> {
    let side = vkbrdf::io::sidecar_path(out);
    check_outputs(std::iter::once(out).chain(&side))?;
    Ok(side)
}

/// The summary line's note on the sidecar: `+ x.json`, or why there is none.
pub fn sidecar_note(side: Option<&Path>) -> String {
    match side {
        Some(p) => format!("+ {}", p.display()),
        None => "no sidecar beside a device or pipe".into(),
    }
}

/// The run's report goes to stderr: stdout is one of its outputs.
static REPORT_TO_STDERR: AtomicBool = AtomicBool::new(false);

/// A closed stdout (`vkbrdf models | head -1`): the run ends quietly, with 141 as a shell's
/// SIGPIPE death would give.
#[derive(Debug)]
pub struct ClosedPipe;

impl std::fmt::Display for ClosedPipe {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("stdout was closed")
    }
}

impl std::error::Error for ClosedPipe {}

/// Writes one report line (see [`say!`]).
pub fn say_line(args: std::fmt::Arguments<'_>) -> Result<()> {
    use std::io::Write;
    let r = if REPORT_TO_STDERR.load(Ordering::Relaxed) {
        writeln!(std::io::stderr(), "{args}")
    } else {
        let mut o = std::io::stdout().lock();
        writeln!(o, "{args}").and_then(|()| o.flush())
    };
    r.map_err(|e| {
        if e.kind() == std::io::ErrorKind::BrokenPipe {
            anyhow::Error::new(ClosedPipe)
        } else {
            anyhow::anyhow!("cannot write to stdout: {e}")
        }
    })
}

/// Whether `path` is the file or pipe stdout writes to (links followed).
fn is_stdout(path: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    match (
        std::fs::metadata(path),
        std::fs::metadata("/proc/self/fd/1"),
    ) {
        (Ok(a), Ok(b)) => a.dev() == b.dev() && a.ino() == b.ino(),
        _ => false,
    }
}
