//! GPU (f32) against the CPU f64 twin, through the same code path as `vkbrdf parity`.

mod common;

use vkbrdf::model::{Diffuse, Fresnel, Geometry, Ndf, Specular, TermEnum};
use vkbrdf::{Grid, Material, Model};

fn preset(name: &str) -> Material {
    Material::new(&Model::preset(name).unwrap()).unwrap()
}

fn check(model: &Model, grid: &Grid) -> vkbrdf::analysis::parity::ParityReport {
    let ev = common::evaluator().expect("device");
    let rep = vkbrdf::analysis::parity::run(ev, &ev.prepare(model).unwrap(), grid).unwrap();
    common::assert_no_validation_messages(ev);
    rep
}

fn assert_pass(rep: &vkbrdf::analysis::parity::ParityReport) {
    assert!(
        rep.pass,
        "{} [{}]: max_rel {:.3e} > tol {:.1e} or bad values (gpu nan/inf/neg {}/{}/{}, cpu {}/{}/{}); worst {:?}",
        rep.model,
        rep.variant,
        rep.max_rel_err,
        rep.tolerance,
        rep.gpu_nan,
        rep.gpu_inf,
        rep.gpu_negative,
        rep.cpu_nan,
        rep.cpu_inf,
        rep.cpu_negative,
        rep.worst.first()
    );
}

#[test]
fn presets_pass_on_the_hard_grid() {
    if common::evaluator().is_none() {
        return;
    }
    for p in vkbrdf::model::PRESETS {
        let rep = check(&Model::preset(p.name).unwrap(), &common::hard_grid());
        assert_pass(&rep);
    }
}

#[test]
fn ue4_and_frostbite_meet_1e_5() {
    if common::evaluator().is_none() {
        return;
    }
    for name in ["ue4", "frostbite"] {
        let rep = check(&Model::preset(name).unwrap(), &common::hard_grid());
        assert!(rep.max_rel_err <= 1e-5, "{name}: {:.3e}", rep.max_rel_err);
        assert_eq!(rep.gpu_nan + rep.gpu_inf + rep.gpu_negative, 0);
    }
}

#[test]
fn every_d_g_f_combination_passes() {
    if common::evaluator().is_none() {
        return;
    }
    let grid = common::grid(
        "0:90:13",
        "0:90:13",
        "0:360:13",
        &[1e-4, 1e-2, 0.2, 0.6, 1.0],
    );
    for d in Ndf::ALL {
        for g in Geometry::ALL {
            for f in Fresnel::ALL {
                let spec = format!(
                    "diffuse=burley,d={},g={},f={}",
                    d.name(),
                    g.name(),
                    f.name()
                );
                let mut m = Model::parse(&spec).unwrap();
                if *d == Ndf::Gtr {
                    m.set("gamma", &[1.5]).unwrap();
                }
                assert_pass(&check(&m, &grid));
            }
        }
    }
}

#[test]
fn every_diffuse_and_phong_lobe_passes() {
    if common::evaluator().is_none() {
        return;
    }
    let grid = common::grid(
        "0:90:19",
        "0:90:19",
        "0:360:19",
        &[1e-4, 1e-2, 0.2, 0.6, 1.0],
    );
    for d in Diffuse::ALL.iter().filter(|d| **d != Diffuse::None) {
        for l2 in [0.0, 1.0] {
            let mut m = Model::parse(&format!("diffuse={}", d.name())).unwrap();
            m.set("oren_nayar_l2", &[l2]).unwrap();
            assert_pass(&check(&m, &grid));
        }
    }
    for s in Specular::ALL
        .iter()
        .filter(|s| !matches!(s, Specular::None | Specular::Microfacet))
    {
        for exp in [None, Some(0.0), Some(32.0), Some(1e4)] {
            let mut m = Model::parse(&format!("diffuse=lambert,specular={}", s.name())).unwrap();
            if let Some(e) = exp {
                m.set("exponent", &[e]).unwrap();
            }
            for mode in [0.0, 1.0, 2.0] {
                m.set("blinn_norm", &[mode]).unwrap();
                assert_pass(&check(&m, &grid));
            }
        }
    }
}

#[test]
fn chunked_dispatch_equals_one_dispatch() {
    let Some(ev) = common::evaluator() else {
        return;
    };
    // φ counts with and without whole invocations per φ row (eval.comp's two geometry paths).
    for phi in ["0:360:29", "0:360:36"] {
        let grid = common::grid("0:90:23", "0:90:17", phi, &[0.01, 0.3, 1.0]);
        let model = preset("frostbite");
        let whole = ev.eval(&model, &grid).unwrap();
        assert_eq!(whole.chunks, 1);
        // A second evaluator with a tiny chunk budget forces many dispatches.
        let small = common::evaluator_with_chunk(12 * 1000);
        let parts = small.eval(&model, &grid).unwrap();
        assert!(parts.chunks > 3, "{} chunks", parts.chunks);
        assert_eq!(whole.values, parts.values);
        // Into the caller's array, chunked, over values left by another model: every value is
        // overwritten with the same bits.
        let mut out = ev.eval(&preset("ue4"), &grid).unwrap().values;
        let into = small.eval_into(&model, &grid, &mut out).unwrap();
        assert!(into.values.is_empty() && into.chunks == parts.chunks);
        assert_eq!(out, whole.values);
        assert!(small.gpu().take_validation_messages().is_empty());
    }
    // An array of the wrong size is an error that names both sizes, and nothing is dispatched.
    let grid = common::grid("0:90:4", "0:90:4", "0:360:8", &[0.5]);
    let mut short = vec![7.0f32; grid.points() * 3 - 1];
    let e = ev
        .eval_into(&preset("ue4"), &grid, &mut short)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains(&format!("{}", grid.points() * 3 - 1))
            && e.contains(&format!("{}", grid.points() * 3)),
        "{e}"
    );
    assert!(short.iter().all(|&x| x == 7.0));
}

#[test]
fn in_place_evaluation_equals_eval() {
    let Some(ev) = common::evaluator() else {
        return;
    };
    use vkbrdf::engine::{DIRS_PER_INVOCATION, in_place_chunks};
    let model = preset("frostbite");
    let other = preset("ue4");
    let small = common::evaluator_with_chunk(12 * 1000);
    // 23 × 16 × 29 pairs (a multiple of 8: written in place) and 23 × 17 × 29 (copied).
    for theta_o in ["0:90:16", "0:90:17"] {
        let grid = common::grid("0:90:23", theta_o, "0:360:29", &[0.01, 0.3, 1.0]);
        let whole = ev.eval(&model, &grid).unwrap();
        let dirs = grid.theta_i.count * grid.theta_o.count * grid.phi.count;
        for e in [ev, &small] {
            // Over values left by another model: every value is overwritten with the same bits.
            let mut arr = e.device_array(&grid).unwrap();
            assert!(arr.values().iter().all(|&x| x == 0.0));
            e.eval_in_place(&other, &grid, &mut arr).unwrap();
            let run = e.eval_in_place(&model, &grid, &mut arr).unwrap();
            assert!(run.values.is_empty());
            assert_eq!(
                arr.values(),
                &whole.values[..],
                "{theta_o}, chunk cap {}",
                e.chunk_bytes()
            );
            let plan = in_place_chunks(
                false,
                dirs,
                3,
                e.chunk_bytes(),
                e.device().max_workgroup_count_x as usize,
                e.device().min_storage_buffer_offset_alignment,
            );
            // The in-place path ran where the grid allows it (its chunk count), not the copy.
            assert_eq!(plan.is_some(), dirs.is_multiple_of(DIRS_PER_INVOCATION));
            if let Some(p) = plan {
                assert_eq!(run.chunks, p.len());
            }
        }
        assert!(small.gpu().take_validation_messages().is_empty());
    }
    // Rows over several output bindings of one dispatch (eval.comp's OUT_PARTS): a binding of
    // two rows, so 3 rows take 2 parts and 5 rows 3 (2 + 2 + 1).
    use vkbrdf::engine::in_place_parts;
    let dirs = 23 * 16 * 29;
    let mid = common::evaluator_with_chunk(2 * dirs * 12);
    for (alphas, parts) in [
        (&[0.01, 0.3, 1.0][..], 2),
        (&[0.01, 0.1, 0.3, 0.6, 1.0][..], 3),
    ] {
        let grid = common::grid("0:90:23", "0:90:16", "0:360:29", alphas);
        let whole = ev.eval(&model, &grid).unwrap();
        let align = mid.device().min_storage_buffer_offset_alignment;
        assert_eq!(
            in_place_parts(dirs, alphas.len(), mid.chunk_bytes(), align).map(|p| p.0),
            Some(parts)
        );
        let mut arr = mid.device_array(&grid).unwrap();
        mid.eval_in_place(&other, &grid, &mut arr).unwrap();
        let run = mid.eval_in_place(&model, &grid, &mut arr).unwrap();
        assert_eq!(run.chunks, 1, "{parts} parts in one dispatch");
        assert_eq!(arr.values(), &whole.values[..], "{parts} parts");
    }
    assert!(mid.gpu().take_validation_messages().is_empty());
    // Many chunks of part rows, each bound at its own offset.
    let grid = common::grid("0:90:23", "0:90:16", "0:360:29", &[0.01, 0.3, 1.0]);
    let mut arr = small.device_array(&grid).unwrap();
    assert!(small.eval_in_place(&model, &grid, &mut arr).unwrap().chunks > 10);
    // A wrong-size array, or one of another device, is an error and nothing is written.
    let short = common::grid("0:90:23", "0:90:16", "0:360:29", &[0.5]);
    let e = small
        .eval_in_place(&model, &short, &mut arr)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains(&format!("{}", grid.points() * 3))
            && e.contains(&format!("{}", short.points() * 3)),
        "{e}"
    );
    let e = ev
        .eval_in_place(&model, &grid, &mut arr)
        .unwrap_err()
        .to_string();
    assert!(e.contains("another evaluator"), "{e}");
    assert_eq!(arr.values(), &ev.eval(&model, &grid).unwrap().values[..]);
}

#[test]
fn chunk_plan_covers_the_grid_exactly() {
    use vkbrdf::engine::{ChunkOrder, MIN_OUTPUT_BYTES, chunk_bytes, plan_chunks};
    for (dirs, roughs, cap) in [
        (1000, 7, 12 * 100),
        (10, 100, 12 * 35),
        (5, 3, 1 << 20),
        (1 << 20, 1, 12 * 65535),
        (1001, 16, 12 * 4 * 16 * 10),
        (999, 5000, 12 * 4 * 100),
    ] {
        for order in [ChunkOrder::File, ChunkOrder::AllRoughness] {
            let chunks = plan_chunks(dirs, roughs, cap, 65535, order);
            let mut seen = vec![0u8; dirs * roughs];
            let mut file_pos = 0;
            for c in &chunks {
                assert!(
                    chunk_bytes(c) <= cap.max(MIN_OUTPUT_BYTES),
                    "{order:?} {c:?}"
                );
                assert!(
                    c.dir0 % 4 == 0,
                    "direction splits fall on whole invocations"
                );
                for r in c.rough0..c.rough0 + c.roughs {
                    if order == ChunkOrder::File {
                        assert_eq!(r * dirs + c.dir0, file_pos, "file order");
                        file_pos += c.dirs;
                    }
                    for d in c.dir0..c.dir0 + c.dirs {
                        seen[r * dirs + d] += 1;
                    }
                }
            }
            assert!(
                seen.iter().all(|&s| s == 1),
                "{order:?}: every point exactly once"
            );
        }
    }
}

#[test]
fn midpoint_rule_and_alpha_axis() {
    if common::evaluator().is_none() {
        return;
    }
    let grid = Grid::new(
        vkbrdf::grid::Axis::parse("theta-i", "0:90:30", true, (0.0, 90.0)).unwrap(),
        vkbrdf::grid::Axis::parse("theta-o", "0:90:30", true, (0.0, 90.0)).unwrap(),
        vkbrdf::grid::Axis::parse("phi", "0:360:36", true, (0.0, 360.0)).unwrap(),
        &[0.05, 0.5, 1.0],
        false,
    )
    .unwrap();
    assert_pass(&check(&Model::preset("ue4").unwrap(), &grid));
}

#[test]
fn tables_and_roughness_too_large_for_uniform_buffers_use_storage_buffers() {
    if common::evaluator().is_none() {
        return;
    }
    // 2·(3 + 3 + 8200) floats of direction tables exceed a 64 KiB uniform block (16384 floats),
    // 4100 roughness values exceed its 4096 entries: both take the storage-buffer variants.
    let wide_phi = common::grid("0:90:3", "0:90:3", "0:360:8200", &[0.3]);
    let alphas: Vec<f64> = (0..4100).map(|k| 1e-3 + k as f64 / 4100.0).collect();
    let many_rough = common::grid("0:90:2", "0:90:2", "0:360:3", &alphas);
    for grid in [wide_phi, many_rough] {
        assert_pass(&check(&Model::preset("ue4").unwrap(), &grid));
    }
}

#[test]
fn dispatch_rejects_a_binding_over_the_device_range() {
    let Some(ev) = common::evaluator() else {
        return;
    };
    let g = ev.gpu();
    let preamble = vkbrdf::engine::tuning::store_preamble(vkbrdf::engine::OutputStores::Vec4);
    let spirv = vkbrdf::shader::compile("roofline_write.comp", &preamble, "range-test", true, None)
        .unwrap();
    let p = g.pipeline(&spirv, 1, 12).unwrap();
    let big = g
        .buffer(
            ev.device().max_storage_buffer_range + 16,
            vkbrdf::vk::BufferUse::Readback,
            "too big",
        )
        .unwrap();
    let err = g
        .dispatch(&p, &[&big], bytemuck::cast_slice(&[1u32, 64, 1]), [1, 1, 1])
        .unwrap_err();
    assert!(err.to_string().contains("over the device's range"), "{err}");
    // A part of it within the range binds; a misaligned part, or one past the end, does not.
    use vkbrdf::vk::Bind;
    let align = ev.device().min_storage_buffer_offset_alignment.max(1);
    let part = |offset, range| Bind {
        buffer: &big,
        offset,
        range,
    };
    let push = bytemuck::cast_slice(&[1u32, 64, 1]);
    let end = big.size() - 256 * align;
    g.dispatch_bound(&p, &[part(end, 256 * align)], push, [1, 1, 1])
        .unwrap();
    let mut bad = vec![
        part(end, 256 * align + 1),
        part(u64::MAX - 8, 16),
        part(0, 0),
    ];
    if align > 1 {
        bad.push(part(end + 1, 256));
    }
    for bad in bad {
        let err = g.dispatch_bound(&p, &[bad], push, [1, 1, 1]).unwrap_err();
        assert!(err.to_string().contains("not a valid binding"), "{err}");
    }
    // A buffer of another device is never bound.
    let other = vkbrdf::Evaluator::new(&Default::default()).unwrap();
    let foreign = other
        .gpu()
        .buffer(4096, vkbrdf::vk::BufferUse::Readback, "foreign")
        .unwrap();
    let err = g.dispatch(&p, &[&foreign], push, [1, 1, 1]).unwrap_err();
    assert!(err.to_string().contains("another device"), "{err}");
    common::assert_no_validation_messages(ev);
}

#[test]
fn both_output_store_forms_write_the_same_bits() {
    let Some(ev) = common::evaluator() else {
        return;
    };
    if !ev.device().int64 {
        eprintln!("skipping the pairs64 comparison: the device has no shaderInt64");
        return;
    }
    use vkbrdf::engine::OutputStores;
    let with = |stores| {
        vkbrdf::Evaluator::new(&vkbrdf::EvalOptions {
            stores: Some(stores),
            ..common::options()
        })
        .unwrap()
    };
    let (a, b) = (with(OutputStores::Vec4), with(OutputStores::Pairs64));
    // Both geometry paths (φ count a multiple of 4 or not) and a padded last invocation.
    for phi in ["0:360:29", "0:360:36"] {
        let grid = common::grid("0:90:7", "0:90:5", phi, &[0.01, 0.3, 1.0]);
        for m in ["ue4", "classic"] {
            let model = preset(m);
            let (va, vb) = (
                a.eval(&model, &grid).unwrap(),
                b.eval(&model, &grid).unwrap(),
            );
            let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&va.values), bits(&vb.values), "{m} φ {phi}");
        }
    }
    for e in [&a, &b] {
        assert!(e.gpu().take_validation_messages().is_empty());
    }
    // The write probe takes the evaluator's form and measures a bandwidth either way.
    for e in [&a, &b] {
        let r = vkbrdf::analysis::bench::roofline(e).unwrap();
        assert!(r.write_bytes_per_s > 0.0 && r.write_bytes_per_s.is_finite());
    }
}

#[test]
fn output_store_form_follows_the_driver() {
    use vkbrdf::engine::OutputStores;
    let Some(ev) = common::evaluator() else {
        return;
    };
    let mut info = ev.device().clone();
    info.name = "llvmpipe (LLVM 15.0.6, 256 bits)".into();
    info.int64 = true;
    for (driver, want) in [
        (
            "llvmpipe Mesa 25.0.7-2~bpo12+1 (LLVM 15.0.6)",
            OutputStores::Pairs64,
        ),
        ("llvmpipe Mesa 22.3.6 (LLVM 15.0.6)", OutputStores::Vec4),
        ("llvmpipe", OutputStores::Vec4),
    ] {
        info.driver = driver.into();
        assert_eq!(OutputStores::for_device(&info), want, "{driver}");
    }
    info.int64 = false;
    info.driver = "llvmpipe Mesa 25.0.7".into();
    assert_eq!(OutputStores::for_device(&info), OutputStores::Vec4);
    info.int64 = true;
    info.name = "NVIDIA H100".into();
    assert_eq!(OutputStores::for_device(&info), OutputStores::Vec4);
    assert!(OutputStores::parse("pairs32").is_err());
    assert_eq!(
        OutputStores::parse("pairs64").unwrap(),
        OutputStores::Pairs64
    );
}

#[test]
fn chunked_point_lists_equal_one_dispatch() {
    // Point lists (slices, spheres, stress points) are uploaded chunk by chunk; a tiny budget
    // forces many chunks, each reading its own part of the table.
    let Some(ev) = common::evaluator() else {
        return;
    };
    let n = 1000;
    let pts: Vec<f32> = (0..n)
        .flat_map(|i| {
            let ti = (i % 89) as f64 * 1.01f64.to_radians();
            let to = (i * 7 % 83) as f64 * 1.07f64.to_radians();
            let ph = (i * 13 % 359) as f64 * 1.0f64.to_radians();
            vkbrdf::grid::record_f32(&vkbrdf::grid::record_deg(
                ti.to_degrees(),
                to.to_degrees(),
                ph.to_degrees(),
            ))
        })
        .collect();
    let rt = vkbrdf::grid::rough_table(&vkbrdf::grid::rough_values(&[0.05, 0.3, 0.9], true));
    let m = preset("ue4");
    let whole = ev.eval_points(&m, &pts, &rt).unwrap();
    assert_eq!(whole.chunks, 1);
    let small = common::evaluator_with_chunk(12 * 200);
    let parts = small.eval_points(&m, &pts, &rt).unwrap();
    assert!(parts.chunks > 3, "{} chunks", parts.chunks);
    assert_eq!(whole.values, parts.values);
    assert!(small.gpu().take_validation_messages().is_empty());
}
