//! The `vkbrdf` command line: parses the command and hands it to its file under `cli/`.

mod cli;

use std::process::ExitCode;

use clap::{CommandFactory, FromArgMatches, Parser, Subcommand};

use cli::{
    bench, check, chi2, compare, cost, demo, devices, eval, explore, export_merl, fit, lut, models,
    parity, probe, report, run, slice, sphere, stress,
};

#[derive(Parser)]
#[command(
    name = "vkbrdf",
    version,
    about = "Headless Vulkan compute BRDF evaluator with a CPU f64 reference"
)]
struct Cli {
    /// The memory budget in bytes (suffixes K, M, G) every size is checked against before it is
    /// allocated [default: half of physical memory].
    #[arg(long, global = true, value_parser = cli::parse_bytes)]
    memory_budget: Option<u64>,
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Subcommand)]
enum Cmd {
    /// List Vulkan devices.
    Devices(devices::DevicesArgs),
    /// List every term, parameter and preset.
    Models(models::ModelsArgs),
    /// Evaluate a model over a grid and write a .npy with a JSON sidecar.
    Eval(eval::EvalArgs),
    /// Compare GPU f32 against the CPU f64 reference over a grid.
    Parity(parity::ParityArgs),
    /// Write a 2-D slice as EXR (any two axes, or the Rusinkiewicz (θh, θd) slice).
    Slice(slice::SliceArgs),
    /// Render a sphere lit by one directional light (EXR and/or PNG).
    Sphere(sphere::SphereArgs),
    /// Probe every GLSL term alone against its Rust twin.
    Probe(probe::ProbeArgs),
    /// Physical checks on the GPU: positivity census, reciprocity, white furnace (directional albedo).
    Check(check::CheckArgs),
    /// Chi-square test of importance samplers against their densities (samples drawn on the GPU).
    Chi2(chi2::Chi2Args),
    /// Albedo tables E(mu, alpha) and E_avg(alpha) of a microfacet D x G pair (F = 1), as EXR and .npy.
    Lut(lut::LutArgs),
    /// Write a model in the MERL measured-BRDF format (90x90x180, f64, channel-planar, scaled).
    ExportMerl(export_merl::ExportMerlArgs),
    /// Fit a model's parameters to a material (a measured file or another model) on the GPU.
    Fit(fit::FitArgs),
    /// Compare a model with a MERL file: relative-error statistics and an EXR of the (theta_h, theta_d) difference.
    Compare(compare::CompareArgs),
    /// Evaluate every material of a scene file and write its outputs and a JSON report.
    Run(run::RunArgs),
    /// What accuracy costs in time: error vs f64 and GPU time for every approximation axis.
    Cost(cost::CostArgs),
    /// Throughput of every backend side by side, and the fraction of the device's roofline.
    Bench(bench::BenchArgs),
    /// The stability suite: hard cases on the GPU (f32) against the CPU (f64), with properties.
    Stress(stress::StressArgs),
    /// The main job on an embedded default: ue4 and frostbite parity, throughput, EXR/.npy outputs.
    Demo(demo::DemoArgs),
    /// BRDF Explorer's views in the browser (polar plot, (theta_h, theta_d), lit sphere, albedo), evaluated on the device.
    Explore(explore::ExploreArgs),
    /// One self-contained HTML page of the checks: parity, physics, stability, chi-square, cost, bench, fits.
    Report(report::ReportArgs),
}

/// For each `explore --set`, the index of the `--model` it follows.
fn set_owners(m: &clap::ArgMatches) -> Vec<Option<usize>> {
    let Some(("explore", e)) = m.subcommand() else {
        return Vec::new();
    };
    let models: Vec<usize> = e.indices_of("model").into_iter().flatten().collect();
    e.indices_of("set")
        .into_iter()
        .flatten()
        .map(|i| models.iter().filter(|&&k| k < i).count().checked_sub(1))
        .collect()
}

fn dispatch(cmd: &Cmd, owners: &[Option<usize>]) -> anyhow::Result<ExitCode> {
    match cmd {
        Cmd::Devices(a) => devices::run(a),
        Cmd::Models(a) => models::run(a),
        Cmd::Eval(a) => eval::run(a),
        Cmd::Parity(a) => parity::run(a),
        Cmd::Slice(a) => slice::run(a),
        Cmd::Sphere(a) => sphere::run(a),
        Cmd::Probe(a) => probe::run(a),
        Cmd::Check(a) => check::run(a),
        Cmd::Chi2(a) => chi2::run(a),
        Cmd::Lut(a) => lut::run(a),
        Cmd::ExportMerl(a) => export_merl::run(a),
        Cmd::Fit(a) => fit::run(a),
        Cmd::Compare(a) => compare::run(a),
        Cmd::Run(a) => run::run(a),
        Cmd::Cost(a) => cost::run(a),
        Cmd::Bench(a) => bench::run(a),
        Cmd::Stress(a) => stress::run(a),
        Cmd::Demo(a) => demo::run(a),
        Cmd::Explore(a) => explore::run(a, owners),
        Cmd::Report(a) => report::run(a),
    }
}

fn main() -> ExitCode {
    let matches = Cli::command().get_matches();
    let cli = Cli::from_arg_matches(&matches).unwrap_or_else(|e| e.exit());
    vkbrdf::grid::set_memory_budget(cli.memory_budget);
    let result = dispatch(&cli.cmd, &set_owners(&matches));
    // Under VKBRDF_VALIDATION=1 any validation message fails the run (the CLI tests rely on it).
    let n = vkbrdf::vk::validation_message_count();
    if n > 0 {
        eprintln!("vkbrdf: error: the Vulkan validation layer reported {n} message(s)");
        return ExitCode::FAILURE;
    }
    match result {
        Ok(code) => code,
        // A reader that closed stdout early (`| head`): quiet, as a shell's SIGPIPE death would be.
        Err(e) if e.is::<cli::ClosedPipe>() => ExitCode::from(141),
        Err(e) => {
            let msg = format!("{e:#}").replace('\n', " ");
            eprintln!("vkbrdf: error: {msg}");
            ExitCode::FAILURE
        }
    }
}
