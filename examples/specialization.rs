//! Side-by-side kernel times (medians of 15 runs, one process): a Lambert-only material, a minimal
//! hand-written Lambert kernel, and a full model, on the same 90x90x180x16 grid.
//! `cargo run --release --example specialization`

use vkbrdf::engine::Kernel;
use vkbrdf::grid::Grid;
use vkbrdf::{EvalOptions, Evaluator, Material, Model};

fn main() -> anyhow::Result<()> {
    let ev = Evaluator::new(&EvalOptions::default())?;
    let grid = Grid::whole_domain(90, 90, 180, 0.05, 16)?;
    let cases: [(&str, Material, Kernel); 3] = [
        (
            "lambert, generated",
            Material::new(&Model::parse("diffuse=lambert")?)?,
            Kernel::default(),
        ),
        (
            "lambert, hand-written",
            Material::new(&Model::parse("diffuse=lambert")?)?,
            Kernel {
                spec: vkbrdf::kernels::BENCH_LAMBERT,
                ..Kernel::default()
            },
        ),
        (
            "burley+gtr+smith-correlated+conductor",
            Material::new(&Model::parse(
                "diffuse=burley,d=gtr,g=smith-correlated,f=conductor",
            )?)?,
            Kernel::default(),
        ),
    ];
    let mut times: Vec<Vec<f64>> = vec![Vec::new(); cases.len()];
    for _ in 0..15 {
        // Interleaved, so drift on a shared machine hits every case alike.
        for (i, (_, m, k)) in cases.iter().enumerate() {
            times[i].push(ev.eval_kernel(k, m, &grid)?.kernel_s);
        }
    }
    println!(
        "device: {}; grid {} points",
        ev.device().name,
        grid.points()
    );
    let base = {
        let mut t = times[1].clone();
        t.sort_by(f64::total_cmp);
        t[t.len() / 2]
    };
    for ((name, _, _), t) in cases.iter().zip(&mut times) {
        t.sort_by(f64::total_cmp);
        let med = t[t.len() / 2];
        println!(
            "{name:<40} median kernel {:.2} ms, {:.3e} evals/s, {:.3}x hand-written Lambert",
            med * 1e3,
            grid.points() as f64 / med,
            med / base
        );
    }
    Ok(())
}
