//! The catalogue's terms built at f64 on the device (shaders/brdf/ promoted, math64.glsl) agree
//! with the CPU f64 twin to 1e-12 relative (floor 1e-6 of each roughness slice's max), for every
//! model of the stability suite's list (each term in a model of its own, and each preset) but the
//! multiple-scattering ones, whose albedo tables the f64 build does not read yet.

mod common;

use vkbrdf::analysis::parity::max_rel;
use vkbrdf::model::MultiScatter;
use vkbrdf::{rounded_dirs, try_eval_cpu};

#[test]
fn every_term_at_f64_on_the_device_equals_the_f64_twin() {
    let Some(ev) = common::evaluator() else {
        return;
    };
    let grid = common::grid(
        "0:90:16",
        "0:90:16",
        "0:360:19",
        &[1e-4, 1e-2, 0.1, 0.5, 1.0],
    );
    let mut worst = Vec::new();
    for model in vkbrdf::analysis::stress::all_models() {
        if model.variant_key().ms != MultiScatter::None {
            continue;
        }
        let m = ev.prepare(&model).unwrap();
        let gpu = ev.eval_f64(&m, &grid).unwrap().values;
        let cpu: Vec<f64> = try_eval_cpu(&m, &grid, &rounded_dirs(&grid)).unwrap();
        let e = max_rel(&gpu, &cpu, grid.dirs(), grid.rows());
        worst.push((e, model.name.clone()));
    }
    worst.sort_by(|a, b| b.0.total_cmp(&a.0));
    eprintln!("worst: {:?}", &worst[..5.min(worst.len())]);
    assert!(worst.len() > 20);
    assert!(worst[0].0 <= 1e-12, "{:?}", &worst[..5]);
}
