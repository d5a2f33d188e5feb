//! Throughput of every preset, side by side in one run on the same grid: GPU kernel only
//! (timestamp queries), GPU end to end (upload, dispatch, readback into a fresh array, and into one
//! reused array), CPU f32 on all cores, CPU f64.
//!
//! `cargo bench --bench throughput`; set VKBRDF_BENCH_GRID=small for a quick pass.

use std::time::Duration;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use vkbrdf::engine::{eval_cpu, rounded_dirs};
use vkbrdf::grid::Grid;
use vkbrdf::model::PRESETS;
use vkbrdf::{EvalOptions, Evaluator, Material, Model};

fn grid() -> Grid {
    let small = std::env::var("VKBRDF_BENCH_GRID").is_ok_and(|v| v == "small");
    let (n, p, r) = if small { (23, 37, 4) } else { (46, 73, 8) };
    Grid::whole_domain(n, n, p, 0.05, r).expect("bench grid")
}

fn bench(c: &mut Criterion) {
    let grid = grid();
    let ev = Evaluator::new(&EvalOptions::default()).ok();
    let dirs = rounded_dirs(&grid);
    for p in PRESETS {
        let model = Material::new(&Model::preset(p.name).expect("preset")).expect("material");
        let mut g = c.benchmark_group(p.name);
        g.throughput(Throughput::Elements(grid.points() as u64));
        g.sample_size(10)
            .measurement_time(Duration::from_secs(3))
            .warm_up_time(Duration::from_millis(500));
        if let Some(ev) = &ev {
            let name = format!("gpu_kernel ({})", ev.device().name);
            g.bench_function(name, |b| {
                b.iter_custom(|iters| {
                    let mut t = 0.0;
                    for _ in 0..iters {
                        t += ev.eval(&model, &grid).expect("gpu eval").kernel_s;
                    }
                    Duration::from_secs_f64(t)
                })
            });
            g.bench_function("gpu_end_to_end", |b| {
                b.iter(|| ev.eval(&model, &grid).expect("gpu eval"))
            });
            // Into one array reused between iterations, as a parameter sweep would: a device array
            // written in place, and a host array the values are copied into.
            let mut arr = ev.device_array(&grid).expect("device array");
            g.bench_function("gpu_end_to_end_reused", |b| {
                b.iter(|| ev.eval_in_place(&model, &grid, &mut arr).expect("gpu eval"))
            });
            let mut out = vkbrdf::vk::host::zeroed_vec(grid.points() * 3);
            g.bench_function("gpu_end_to_end_into_host", |b| {
                b.iter(|| ev.eval_into(&model, &grid, &mut out).expect("gpu eval"))
            });
        } else {
            eprintln!("no Vulkan device: GPU benchmarks skipped");
        }
        g.bench_function(
            format!("cpu_f32 ({} threads)", rayon::current_num_threads()),
            |b| b.iter(|| eval_cpu::<f32>(&model, &grid, &dirs)),
        );
        g.bench_function("cpu_f64", |b| {
            b.iter(|| eval_cpu::<f64>(&model, &grid, &dirs))
        });
        g.finish();
    }
}

/// A Lambert-only material against a minimal hand-written Lambert kernel on the same grid
/// (specialisation: the generated kernel holds only what the material uses), and the full model.
fn specialization(c: &mut Criterion) {
    let Ok(ev) = Evaluator::new(&EvalOptions::default()) else {
        eprintln!("no Vulkan device: specialisation benchmark skipped");
        return;
    };
    let grid = grid();
    let mut g = c.benchmark_group("specialization");
    g.throughput(Throughput::Elements(grid.points() as u64));
    g.sample_size(10)
        .measurement_time(Duration::from_secs(3))
        .warm_up_time(Duration::from_millis(500));
    let material = |spec| Material::new(&Model::parse(spec).expect("model")).expect("material");
    let lambert = material("diffuse=lambert");
    let full = material("diffuse=burley,d=gtr,g=smith-correlated,f=conductor");
    let hand = vkbrdf::engine::Kernel {
        spec: vkbrdf::kernels::BENCH_LAMBERT,
        ..Default::default()
    };
    let cases = [
        (
            "lambert (generated)",
            &lambert,
            vkbrdf::engine::Kernel::default(),
        ),
        ("lambert (hand-written)", &lambert, hand),
        (
            "burley+gtr+smith+conductor (generated)",
            &full,
            vkbrdf::engine::Kernel::default(),
        ),
    ];
    for (name, m, k) in cases {
        g.bench_function(name, |b| {
            b.iter_custom(|iters| {
                let mut t = 0.0;
                for _ in 0..iters {
                    t += ev.eval_kernel(&k, m, &grid).expect("gpu eval").kernel_s;
                }
                Duration::from_secs_f64(t)
            })
        });
    }
    g.finish();
}

criterion_group! {
    name = benches;
    // No HTML plots: criterion's plotters backend needs system fonts it may not find (it panicked
    // with FontUnavailable on the Debian machine); the numbers are printed and saved either way.
    config = Criterion::default().without_plots();
    targets = bench, specialization
}
criterion_main!(benches);
