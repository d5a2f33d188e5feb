//! `vkbrdf bench`'s pieces: the roofline probes measure something, the counted cost orders models by
//! what they compute, and a report has the documented keys.

mod common;

use vkbrdf::Model;
use vkbrdf::analysis::bench::{bench, counted_cost, roofline};

#[test]
fn counted_costs_follow_the_terms() {
    let lambert = counted_cost(&Model::parse("diffuse=lambert").unwrap()).unwrap();
    let ue4 = counted_cost(&Model::preset("ue4").unwrap()).unwrap();
    let full = counted_cost(
        &Model::parse("diffuse=oren-nayar,d=gtr,g=smith-correlated,f=conductor").unwrap(),
    )
    .unwrap();
    assert!(
        lambert.flops < ue4.flops && ue4.flops < full.flops,
        "{lambert:?} {ue4:?} {full:?}"
    );
    assert!(full.special > ue4.special, "{ue4:?} {full:?}");
    assert_eq!(ue4.bytes, 12);
}

#[test]
fn bench_reports_every_key() {
    let Some(ev) = common::evaluator() else {
        return;
    };
    let roof = roofline(ev).unwrap();
    assert!(
        roof.flops_per_s > 1e8 && roof.write_bytes_per_s > 1e7,
        "{roof:?}"
    );
    let grid = common::grid("0:90:10", "0:90:10", "0:360:12", &[0.1, 0.5]);
    let ue4 = ev.prepare(&Model::preset("ue4").unwrap()).unwrap();
    let r = bench(ev, &ue4, &grid, 2, roof).unwrap();
    let v = serde_json::to_value(&r).unwrap();
    for k in [
        "device",
        "model",
        "points",
        "gpu_kernel_s",
        "gpu_evals_per_s",
        "gpu_end_to_end_evals_per_s",
        "gpu_end_to_end_reused_evals_per_s",
        "cpu_f32_evals_per_s",
        "cpu_f64_evals_per_s",
        "cpu_threads",
        "roofline_evals_per_s",
        "fraction_of_roofline",
        "driver",
        "output_stores",
    ] {
        assert!(!v[k].is_null(), "missing {k}");
    }
    // One sample per timed run, and the reported median is one of them.
    assert_eq!(
        v["samples"]["gpu_kernel_s"].as_array().map(Vec::len),
        Some(4)
    );
    for k in [
        "gpu_end_to_end_s",
        "gpu_end_to_end_reused_s",
        "gpu_kernel_in_place_s",
        "gpu_end_to_end_host_reused_s",
        "cpu_f32_s",
        "cpu_f64_s",
        "fma_flops_per_s",
        "write_bytes_per_s",
    ] {
        assert_eq!(
            v["samples"][k].as_array().map(Vec::len),
            Some(2),
            "samples.{k}"
        );
    }
    assert!(r.samples.gpu_kernel_s.contains(&r.gpu_kernel_s));
    let (lo, hi) = r.samples.kernel_rate_range(r.points).unwrap();
    assert!(lo <= r.gpu_evals_per_s && r.gpu_evals_per_s <= hi);
    // The store form the evaluator uses, by the name `VKBRDF_STORES` takes.
    assert_eq!(v["output_stores"], ev.stores().name());
    assert!(r.fraction_of_roofline > 0.0 && r.gpu_evals_per_s > 0.0);
    common::assert_no_validation_messages(ev);
}

#[test]
fn the_pairs_row_measures_isotropic_and_anisotropic_pairs() {
    let Some(ev) = common::evaluator() else {
        return;
    };
    let roof = roofline(ev).unwrap();
    let mut aniso = Model::parse("d=ggx,g=smith-correlated,f=schlick").unwrap();
    aniso.set("anisotropy", &[0.5]).unwrap();
    for m in [Model::preset("ue4").unwrap(), aniso] {
        let mat = ev.prepare(&m).unwrap();
        let r = vkbrdf::analysis::bench::pairs_bench(ev, &mat, 1 << 14, 1, roof).unwrap();
        assert_eq!(r.anisotropic, m.variant_key().aniso);
        // 24 bytes of vectors where the kernel makes the records (f64 devices), else 44 of record.
        let bytes = if ev.device().float64 { 36 } else { 56 };
        assert_eq!((r.pairs, r.bytes_per_eval), (1 << 14, bytes));
        assert_eq!(r.records_in_kernel, ev.device().float64);
        assert!(r.gpu_evals_per_s > 0.0 && r.end_to_end_evals_per_s > 0.0);
        assert!(r.flops > 10.0 && r.fraction_of_roofline > 0.0, "{r:?}");
    }
}
