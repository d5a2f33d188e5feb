//! Accuracy end to end: the device's values against f64 at the exact angles and the exact vectors
//! the user gave, not at the kernel's rounded inputs (grazing forward scattering, mirror pairs,
//! anisotropic direction pairs in their own tangent frames).

mod common;

use vkbrdf::Model;
use vkbrdf::analysis::parity;
use vkbrdf::grid::{rough_table, rough_values};

/// A small deterministic generator (splitmix64) for the pair sets.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// The worst floored relative error of `a` against `reference` (values below 1e-6 of the
/// reference's peak judged absolutely, as `parity` does).
fn worst(a: &[f32], reference: &[f64]) -> f64 {
    let peak = reference.iter().fold(0.0f64, |m, &x| m.max(x.abs()));
    a.iter()
        .zip(reference)
        .map(|(&g, &r)| (f64::from(g) - r).abs() / r.abs().max(1e-6 * peak))
        .fold(0.0, f64::max)
}

/// The device at the f32 vectors against the CPU f64 twin at the same vectors' exact records.
fn pairs_error(spec: &str, sets: &[(&str, f64)], term: Option<&str>, alpha: f64, v: &[f32]) -> f64 {
    let ev = common::evaluator().unwrap();
    let mut m = Model::parse(spec).unwrap();
    for (k, x) in sets {
        m.set(k, &[*x]).unwrap();
    }
    let mut mat = ev.prepare(&m).unwrap();
    if let Some(t) = term {
        mat = mat
            .with_output(vkbrdf::model::terms::parse_term(t).unwrap())
            .unwrap();
    }
    let rt = rough_table(&rough_values(&[alpha], true));
    let gpu = ev.eval_vectors(&mat, v, &rt).unwrap().values;
    let wide: Vec<f64> = v.iter().map(|&x| f64::from(x)).collect();
    let exact: Vec<f64> = vkbrdf::engine::try_eval_cpu_vectors_exact(&mat, &wide, &rt).unwrap();
    worst(&gpu, &exact)
}

#[test]
fn grazing_forward_pairs_keep_their_digits() {
    if common::evaluator().is_none() {
        return;
    }
    let v = vkbrdf::analysis::cost::grazing_forward_pairs(20_000, 3.0);
    for alpha in [0.05, 0.5] {
        let e = pairs_error(
            "diffuse=none,d=ggx,g=smith-correlated,f=none",
            &[],
            None,
            alpha,
            &v,
        );
        // Was 7.3e-2 at α 0.05 with cos φ carried in f32.
        assert!(e <= 1e-5, "GGX D·V at α {alpha}: {e:e}");
    }
}

#[test]
fn sampler_densities_at_grazing_pairs_keep_their_digits() {
    if common::evaluator().is_none() {
        return;
    }
    let v = vkbrdf::analysis::cost::grazing_forward_pairs(20_000, 3.0);
    for sampler in [1.0, 2.0, 3.0, 6.0] {
        let e = pairs_error(
            "diffuse=none,d=ggx,g=smith-correlated,f=none",
            &[("sampler", sampler)],
            Some("pdf"),
            0.5,
            &v,
        );
        // Was 3.5e-3 to 5.2e-3. Beckmann's VNDF runs through erf and exp: the exp/log budget.
        assert!(e <= 3e-5, "sampler {sampler}: {e:e}");
    }
}

/// Pairs whose half vectors sit at θh = 20° and azimuths 0°…180° about ω_i at θi = 40°.
fn half_vector_pairs() -> Vec<f32> {
    let ti = 40f64.to_radians();
    let wi = [ti.sin(), 0.0, ti.cos()];
    let mut v = Vec::new();
    for az in [0.0f64, 45.0, 90.0, 135.0, 180.0] {
        let (th, a) = (20f64.to_radians(), az.to_radians());
        let h = [th.sin() * a.cos(), th.sin() * a.sin(), th.cos()];
        let d = 2.0 * (wi[0] * h[0] + wi[2] * h[2]);
        let wo = [d * h[0] - wi[0], d * h[1], d * h[2] - wi[2]];
        v.extend([wi[0], wi[1], wi[2], wo[0], wo[1], wo[2]].map(|x| x as f32));
    }
    v
}

#[test]
fn equal_alphas_at_direction_pairs_are_isotropic() {
    let Some(ev) = common::evaluator() else {
        return;
    };
    let v = half_vector_pairs();
    let at = |sets: &[(&str, f64)], alpha: f64| {
        let mut m = Model::parse("diffuse=none,d=ggx,g=smith-separable,f=none").unwrap();
        for (k, x) in sets {
            m.set(k, &[*x]).unwrap();
        }
        let mat = ev
            .prepare(&m)
            .unwrap()
            .with_output(vkbrdf::model::terms::parse_term("d").unwrap())
            .unwrap();
        let rt = rough_table(&rough_values(&[alpha], true));
        ev.eval_vectors(&mat, &v, &rt).unwrap().values
    };
    let iso = at(&[], 0.1);
    // The grid's α (0.5) is not the lobe's: α_x = α_y = 0.1 is the isotropic α 0.1.
    let aniso = at(&[("alpha_x", 0.1), ("alpha_y", 0.1)], 0.5);
    for (k, (a, b)) in aniso.iter().zip(&iso).enumerate().step_by(3) {
        assert!(
            (a - b).abs() <= 1e-5 * b,
            "azimuth {}: {a} vs {b}",
            45 * k / 3
        );
        assert!((a - 0.201_11).abs() < 1e-4, "{a}");
    }
}

#[test]
fn anisotropic_pairs_agree_with_the_grid_over_phi_i() {
    let Some(ev) = common::evaluator() else {
        return;
    };
    let phi_i = vkbrdf::grid::Axis::parse("phi-i", "0:315:8", false, (0.0, 360.0)).unwrap();
    let grid = common::grid("5:85:5", "5:85:5", "0:360:9", &[0.1, 0.4])
        .with_phi_i(phi_i)
        .unwrap();
    let mut v = Vec::new();
    let cs = vkbrdf::grid::cos_sin_deg;
    for fi in grid.phi_i_values() {
        for a in grid.theta_i.values() {
            for b in grid.theta_o.values() {
                for p in grid.phi.values() {
                    let ((ca, sa), (cb, sb)) = (cs(a), cs(b));
                    let ((cfi, sfi), (cfo, sfo)) = (cs(fi), cs(fi + p));
                    v.extend([sa * cfi, sa * sfi, ca, sb * cfo, sb * sfo, cb]);
                }
            }
        }
    }
    let v32: Vec<f32> = v.iter().map(|&x| x as f32).collect();
    let rt = rough_table(&grid.roughness);
    let mut cases: Vec<(&str, Vec<(&str, f64)>)> = Vec::new();
    for spec in [
        "d=ggx,g=smith-correlated,f=schlick",
        "d=beckmann,g=smith-separable,f=schlick",
        "specular=ward",
        "specular=ward-bounded",
        "specular=ashikhmin-shirley",
    ] {
        for map in [0.0, 1.0, 2.0] {
            cases.push((spec, vec![("anisotropy", 0.5), ("aniso_map", map)]));
        }
        cases.push((spec, vec![("alpha_x", 0.05), ("alpha_y", 0.2)]));
        cases.push((spec, vec![("anisotropy", -0.7), ("tangent_rotation", 30.0)]));
    }
    for (spec, sets) in cases {
        let mut m = Model::parse(spec).unwrap();
        for (k, x) in &sets {
            m.set(k, &[*x]).unwrap();
        }
        let mat = ev.prepare(&m).unwrap();
        let g = ev.eval(&mat, &grid).unwrap().values;
        let p = ev.eval_vectors(&mat, &v32, &rt).unwrap().values;
        // The grid at its exact angles, the pairs at their exact vectors.
        let exact: Vec<f64> = vkbrdf::try_eval_cpu(&mat, &grid, &grid.dirs_f64()).unwrap();
        let exact_pairs: Vec<f64> =
            vkbrdf::engine::try_eval_cpu_vectors_exact(&mat, &v, &rt).unwrap();
        let (eg, ep) = (worst(&g, &exact), worst(&p, &exact_pairs));
        let tol = Model::parse(spec).unwrap().tolerance();
        assert!(eg <= tol, "{spec} {sets:?}: grid {eg:e}");
        assert!(ep <= tol, "{spec} {sets:?}: pairs {ep:e}");
        // And the two are the same BRDF: they differ by the f32 rounding of the vectors alone.
        let gp = worst(&p, &g.iter().map(|&x| f64::from(x)).collect::<Vec<_>>());
        assert!(gp <= 1e-3, "{spec} {sets:?}: pairs vs grid {gp:e}");
    }
}

#[test]
fn grazing_mirror_grids_meet_the_tolerance_end_to_end() {
    let Some(ev) = common::evaluator() else {
        return;
    };
    let grid = common::grid("80:89.9:12", "80:89.9:12", "175:185:21", &[1e-3, 0.01, 0.1]);
    for spec in ["diffuse=none,d=ggx,g=smith-correlated,f=none", "ue4"] {
        let m = ev.prepare(&Model::parse(spec).unwrap()).unwrap();
        let rep = parity::run(ev, &m, &grid).unwrap();
        // Was 5.3e-4 for GGX at α 0.01 with the f32 tables alone.
        assert!(
            rep.pass && rep.max_rel_err <= rep.tolerance,
            "{spec}: end to end {:e} (at the rounded inputs {:e})",
            rep.max_rel_err,
            rep.rounded_input_rel_err
        );
    }
}

#[test]
fn the_anisotropic_samplers_densities_at_term_pdf_follow_their_twins() {
    let Some(ev) = common::evaluator() else {
        return;
    };
    let phi_i = vkbrdf::grid::Axis::parse("phi-i", "0:300:6", false, (0.0, 360.0)).unwrap();
    let grid = common::grid("0:85:9", "0:85:9", "0:360:13", &[0.05, 0.3, 0.8])
        .with_phi_i(phi_i)
        .unwrap();
    let pdf = |spec: &str, sets: &[(&str, f64)], sampler: &str| {
        let mut m = Model::parse(spec).unwrap();
        for (k, x) in sets {
            m.set(k, &[*x]).unwrap();
        }
        // By name, as `chi2 --sampler` spells it.
        m.set_str(&vkbrdf::io::brdf::sampler_by_name(&format!("sampler={sampler}")).unwrap())
            .unwrap();
        ev.prepare(&m)
            .unwrap()
            .with_output(vkbrdf::model::terms::parse_term("pdf").unwrap())
            .unwrap()
    };
    for (spec, sampler) in [
        ("d=ggx,g=smith-correlated,f=none", "ggx-vndf-aniso"),
        ("d=beckmann,g=smith-correlated,f=none", "beckmann-ndf-aniso"),
    ] {
        for sets in [
            vec![("anisotropy", 0.6)],
            vec![
                ("alpha_x", 0.05),
                ("alpha_y", 0.4),
                ("tangent_rotation", 30.0),
            ],
        ] {
            let m = pdf(spec, &sets, sampler);
            let rep = parity::run(ev, &m, &grid).unwrap();
            assert!(
                rep.pass && rep.rounded_input_rel_err <= 1e-5,
                "{sampler} {sets:?}: {:e} / {:e}",
                rep.max_rel_err,
                rep.rounded_input_rel_err
            );
        }
    }
    // Without anisotropy they are the isotropic samplers at α.
    let iso = common::grid("0:85:9", "0:85:9", "0:360:13", &[0.05, 0.3, 0.8]);
    for (spec, aniso, plain) in [
        (
            "d=ggx,g=smith-correlated,f=none",
            "ggx-vndf-aniso",
            "ggx-vndf",
        ),
        (
            "d=beckmann,g=smith-correlated,f=none",
            "beckmann-ndf-aniso",
            "beckmann-ndf",
        ),
    ] {
        let a = ev.eval(&pdf(spec, &[], aniso), &iso).unwrap().values;
        let b = ev.eval(&pdf(spec, &[], plain), &iso).unwrap().values;
        let e = worst(&a, &b.iter().map(|&x| f64::from(x)).collect::<Vec<_>>());
        assert!(e <= 1e-5, "{aniso} vs {plain}: {e:e}");
    }
}

/// `n` uniform hemisphere pairs as two N×3 f32 arrays, some of them not unit length.
fn split_pairs(n: usize) -> (Vec<f32>, Vec<f32>) {
    let mut r = Rng(7);
    let mut dir = |scale: f64| {
        let (c, a) = (r.next(), std::f64::consts::TAU * r.next());
        let s = (1.0 - c * c).sqrt();
        [s * a.cos(), s * a.sin(), c].map(|x| (x * scale) as f32)
    };
    let (mut wi, mut wo) = (Vec::new(), Vec::new());
    for k in 0..n {
        wi.extend(dir(if k % 97 == 5 { 3.0 } else { 1.0 }));
        wo.extend(dir(1.0));
    }
    (wi, wo)
}

#[test]
fn pairs_from_the_callers_arrays_match_the_host_records_in_every_chunk() {
    if common::evaluator().is_none() {
        return;
    }
    // Small chunks: several uploads through the reused point buffer, and a last invocation of
    // fewer than 8 pairs (the kernel's per-pair loads beside its vec4 loads).
    let ev = common::evaluator_with_chunk(1 << 16);
    let n = 10_003;
    let (wi, wo) = split_pairs(n);
    let mut aniso = Model::parse("d=ggx,g=smith-correlated,f=schlick").unwrap();
    aniso.set("anisotropy", &[0.5]).unwrap();
    for m in [Model::preset("ue4").unwrap(), aniso] {
        let mat = ev.prepare(&m).unwrap();
        let rt = rough_table(&rough_values(&[0.1, 0.6], true));
        let pairs = vkbrdf::grid::PairArrays::split(&wi, &wo).unwrap();
        let (run, normalised) = ev.eval_pairs(&mat, &pairs, &rt).unwrap();
        assert!(run.chunks > 1, "{} chunks", run.chunks);
        assert_eq!(normalised, n.div_ceil(97));
        // The same pairs checked on the host, their records made there in f64.
        let p = vkbrdf::io::direction_pairs_split(&wi, &wo).unwrap();
        assert_eq!(p.normalised, normalised);
        let recs = vkbrdf::engine::vectors_to_records(&p.vectors);
        let host = ev.eval_points(&mat, &recs, &rt).unwrap().values;
        assert_eq!(run.values.len(), 2 * n * 3);
        let e = worst(
            &run.values,
            &host.iter().map(|&x| f64::from(x)).collect::<Vec<_>>(),
        );
        assert!(
            e <= 1e-6,
            "{}: records made in the kernel vs on the host: {e:e}",
            m.name
        );
        // And end to end against f64 at the given vectors.
        let wide: Vec<f64> = p.vectors.iter().map(|&x| f64::from(x)).collect();
        let exact: Vec<f64> = vkbrdf::engine::try_eval_cpu_vectors_exact(&mat, &wide, &rt).unwrap();
        let e = worst(&run.values, &exact);
        assert!(e <= 3e-5, "{}: against f64: {e:e}", m.name);
    }
}

#[test]
fn pairs_written_in_place_equal_the_copied_values() {
    let Some(whole) = common::evaluator() else {
        return;
    };
    let small = common::evaluator_with_chunk(1 << 16);
    let mut aniso = Model::parse("d=ggx,g=smith-correlated,f=schlick").unwrap();
    aniso.set("anisotropy", &[0.5]).unwrap();
    // 10,003 pairs: one roughness row is written in place, its last invocation's padding in the
    // array's room; two rows of a count that is not a multiple of 8 go through the copy; 10,000
    // pairs of two rows are in place again. Small chunks: several dispatches into one array.
    for (n, rows) in [
        (10_003, &[0.3][..]),
        (10_003, &[0.1, 0.6]),
        (10_000, &[0.1, 0.6]),
    ] {
        let (wi, wo) = split_pairs(n);
        let pairs = pairs_of(&wi, &wo);
        let rt = rough_table(&rough_values(rows, true));
        for ev in [whole, &small] {
            for m in [Model::preset("ue4").unwrap(), aniso.clone()] {
                let mat = ev.prepare(&m).unwrap();
                let (copied, k) = ev.eval_pairs(&mat, &pairs, &rt).unwrap();
                let mut arr = ev.pairs_array(n, rows.len()).unwrap();
                // Over another model's values: every value is overwritten with the same bits.
                let other = ev.prepare(&Model::preset("frostbite").unwrap()).unwrap();
                ev.eval_pairs_in_place(&other, &pairs, &rt, &mut arr)
                    .unwrap();
                let (run, k2) = ev.eval_pairs_in_place(&mat, &pairs, &rt, &mut arr).unwrap();
                assert!(run.values.is_empty() && k == k2);
                assert_eq!(
                    arr.values(),
                    &copied.values[..],
                    "{} at {n} pairs × {} rows, chunk cap {}",
                    m.name,
                    rows.len(),
                    ev.chunk_bytes()
                );
            }
        }
        // An array of another size is refused, naming both sizes.
        let mut wrong = whole.pairs_array(n + 1, rows.len()).unwrap();
        let mat = whole.prepare(&Model::preset("ue4").unwrap()).unwrap();
        let e = whole
            .eval_pairs_in_place(&mat, &pairs, &rt, &mut wrong)
            .unwrap_err()
            .to_string();
        assert!(e.contains(&format!("{}", (n + 1) * rows.len() * 3)), "{e}");
    }
}

#[test]
fn pairs_read_where_they_lie_equal_the_copied_pairs() {
    let Some(ev) = common::evaluator() else {
        return;
    };
    if ev.device().host_import_alignment.is_none() {
        eprintln!("no VK_EXT_external_memory_host: the copy is the only path");
        return;
    }
    let opts = |chunk: usize, copy: bool| vkbrdf::EvalOptions {
        chunk_bytes: Some(chunk),
        copy_pairs: copy,
        ..common::options()
    };
    let mut aniso = Model::parse("d=ggx,g=smith-correlated,f=schlick").unwrap();
    aniso.set("anisotropy", &[0.5]).unwrap();
    let n = 10_003;
    // Unit vectors only (a non-unit one sends the pairs through the check's copy).
    let mut r = Rng(11);
    let mut dir = || {
        let (c, a) = (r.next(), std::f64::consts::TAU * r.next());
        let s = (1.0 - c * c).sqrt();
        [s * a.cos(), s * a.sin(), c].map(|x| x as f32)
    };
    let (mut wi, mut wo, mut both) = (Vec::new(), Vec::new(), Vec::new());
    for _ in 0..n {
        let (a, b) = (dir(), dir());
        wi.extend(a);
        wo.extend(b);
        both.extend(a.iter().chain(&b));
    }
    let rt = rough_table(&rough_values(&[0.05, 0.6], true));
    // Whole and small chunks (several bindings at offsets into the arrays), two (N, 3) arrays
    // and one (N, 6), a last invocation of 3 pairs.
    for chunk in [256 << 20, 1 << 16] {
        let (read, copied) = (
            vkbrdf::Evaluator::new(&opts(chunk, false)).unwrap(),
            vkbrdf::Evaluator::new(&opts(chunk, true)).unwrap(),
        );
        for m in [Model::preset("ue4").unwrap(), aniso.clone()] {
            let (a, b) = (read.prepare(&m).unwrap(), copied.prepare(&m).unwrap());
            for pairs in [
                pairs_of(&wi, &wo),
                vkbrdf::grid::PairArrays::interleaved(&both).unwrap(),
            ] {
                let want = copied.eval_pairs(&b, &pairs, &rt).unwrap().0;
                let got = read.eval_pairs(&a, &pairs, &rt).unwrap().0;
                assert!(got.read_in_place && !want.read_in_place);
                assert!(
                    got.values == want.values,
                    "{} read where they lie, chunk cap {chunk}",
                    m.name
                );
                let mut arr = read.pairs_array(n, 2).unwrap();
                let run = read
                    .eval_pairs_in_place(&a, &pairs, &rt, &mut arr)
                    .unwrap()
                    .0;
                assert!(
                    run.read_in_place && arr.values() == &want.values[..],
                    "{} in place, chunk cap {chunk}",
                    m.name
                );
            }
            // Arrays starting 4 bytes past a 16-byte boundary cannot feed the vec4 loads: copied.
            let (wi4, wo4) = (&wi[1..3 * (n - 1) + 1], &wo[1..3 * (n - 1) + 1]);
            let want = copied
                .eval_pairs(&b, &pairs_of(wi4, wo4), &rt)
                .unwrap()
                .0
                .values;
            let got = read.eval_pairs(&a, &pairs_of(wi4, wo4), &rt).unwrap().0;
            assert!(
                !got.read_in_place && got.values == want,
                "{} at an unaligned start",
                m.name
            );
            // A vector that is not unit goes through the check's copy, which normalises it.
            let mut long = wo.clone();
            long[3 * 500..3 * 501].iter_mut().for_each(|x| *x *= 2.0);
            let (run, normalised) = read.eval_pairs(&a, &pairs_of(&wi, &long), &rt).unwrap();
            assert!(!run.read_in_place && normalised == 1);
            // The kernel's check finds a NaN among unit vectors; the copy then names its pair.
            long[3 * 500..3 * 501].copy_from_slice(&wo[3 * 500..3 * 501]);
            long[3 * 9_000 + 1] = f32::NAN;
            let e = read
                .eval_pairs(&a, &pairs_of(&wi, &long), &rt)
                .unwrap_err()
                .to_string();
            assert!(
                e.contains("pair 9000: ω_o") && e.contains("non-finite"),
                "{e}"
            );
        }
        assert!(read.gpu().take_validation_messages().is_empty());
    }
}

#[test]
fn a_bad_pair_in_a_later_chunk_is_named_by_its_index() {
    if common::evaluator().is_none() {
        return;
    }
    let ev = common::evaluator_with_chunk(1 << 16);
    let (mut wi, mut wo) = split_pairs(20_000);
    wo[3 * 17_001 + 1] = f32::NAN;
    wi[3 * 18_500..3 * 18_501].fill(0.0);
    let mat = ev.prepare(&Model::preset("ue4").unwrap()).unwrap();
    let rt = rough_table(&rough_values(&[0.5], true));
    let pairs = vkbrdf::grid::PairArrays::split(&wi, &wo).unwrap();
    let e = ev.eval_pairs(&mat, &pairs, &rt).unwrap_err().to_string();
    assert!(
        e.contains("pair 17001: ω_o") && e.contains("non-finite"),
        "{e}"
    );
    wo[3 * 17_001 + 1] = 0.5;
    let e = ev
        .eval_pairs(&mat, &pairs_of(&wi, &wo), &rt)
        .unwrap_err()
        .to_string();
    assert!(e.contains("pair 18500: ω_i is the zero vector"), "{e}");
}

fn pairs_of<'a>(wi: &'a [f32], wo: &'a [f32]) -> vkbrdf::grid::PairArrays<'a, f32> {
    vkbrdf::grid::PairArrays::split(wi, wo).unwrap()
}
