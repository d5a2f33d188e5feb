//! `vkbrdf bench`: throughput of every backend side by side (medians after warm-up), and the
//! device's roofline — measured FMA rate and write bandwidth — against each model's counted cost.

use std::time::Instant;

use serde::Serialize;

use crate::engine::tuning::store_preamble;
use crate::engine::{
    DIRS_PER_INVOCATION, Evaluator, Material, groups_for, rounded_dirs, try_eval_cpu,
};
use crate::error::Result;
use crate::grid::Grid;
use crate::kernels::{FmaPush, ROOFLINE_FMA, ROOFLINE_WRITE, WritePush};
use crate::model::Model;
use crate::shader::Preamble;
use crate::vk::BufferUse;

/// The device's measured ceilings.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Roofline {
    /// FMA flop/s (2 flops per FMA), median of 5.
    pub flops_per_s: f64,
    /// Buffer write bandwidth in bytes/s, median of 5.
    pub write_bytes_per_s: f64,
}

use super::stats::median;

/// Invocations of the FMA probe.
const FMA_INVOCATIONS: usize = 1 << 16;

/// Planes of the write probe.
const WRITE_PER: usize = 16;

/// Bytes the write probe's invocation stores per plane: eval.comp's [`DIRS_PER_INVOCATION`] RGB
/// f32 values.
const WRITE_INVOCATION_BYTES: usize = DIRS_PER_INVOCATION * 12;

/// The probes' output buffers, made once per measurement.
struct Probes {
    fma: crate::vk::Buffer,
    write: crate::vk::Buffer,
}

impl Probes {
    /// The FMA probe's buffer, and the write probe's (128 MiB, or the device's storage-buffer range
    /// if smaller). Both have one uncounted pass, which pays their first-touch page faults.
    fn new(ev: &Evaluator) -> Result<Probes> {
        let g = ev.gpu();
        let per_invocation = (WRITE_PER * WRITE_INVOCATION_BYTES) as u64;
        let bytes =
            ev.device().max_storage_buffer_range.min(128 << 20) / per_invocation * per_invocation;
        let p = Probes {
            fma: g.buffer(
                (FMA_INVOCATIONS * 16) as u64,
                BufferUse::Readback,
                "roofline fma",
            )?,
            write: g.buffer(bytes, BufferUse::Readback, "roofline write")?,
        };
        p.once(ev)?;
        Ok(p)
    }

    /// One pass of each probe: (FMA flop/s, write bytes/s).
    fn once(&self, ev: &Evaluator) -> Result<(f64, f64)> {
        let g = ev.gpu();
        let max = g.info().max_workgroup_count_x;
        let n = FMA_INVOCATIONS;
        let iters = 1024u32;
        let fma = ev.kernel(&ROOFLINE_FMA, &Preamble::new(), "roofline")?;
        let (groups, row) = groups_for(n, max);
        let push = FmaPush {
            count: n as u32,
            row_invocations: row,
            iters,
        };
        let t = g.dispatch(&fma, &[&self.fma], bytemuck::bytes_of(&push), groups)?;
        let flops = (n as f64) * 2.0 * 4.0 * 8.0 * f64::from(iters) / t;
        let wpipe = ev.kernel(
            &ROOFLINE_WRITE,
            &store_preamble(ev.stores()),
            ev.stores().name(),
        )?;
        let m = (self.write.size() as usize) / (WRITE_PER * WRITE_INVOCATION_BYTES);
        let (groups, row) = groups_for(m, max);
        let push = WritePush {
            count: m as u32,
            row_invocations: row,
            per: WRITE_PER as u32,
        };
        let t = g.dispatch(&wpipe, &[&self.write], bytemuck::bytes_of(&push), groups)?;
        Ok((flops, (m * WRITE_PER * WRITE_INVOCATION_BYTES) as f64 / t))
    }
}

/// Measures the roofline with the two probe kernels: medians of 5 passes after a warm-up.
pub fn roofline(ev: &Evaluator) -> Result<Roofline> {
    let probes = Probes::new(ev)?;
    let (mut f, mut w) = (Vec::new(), Vec::new());
    for _ in 0..5 {
        let (a, b) = probes.once(ev)?;
        f.push(a);
        w.push(b);
    }
    Ok(Roofline {
        flops_per_s: median(&f),
        write_bytes_per_s: median(&w),
    })
}

/// A model's counted cost, from the float instructions of its optimised `eval.comp` SPIR-V, each
/// weighted by its result's component count (a vec3 add is 3 flops, an FMA 2 per component).
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Cost {
    /// Flops per evaluation inside the roughness loop (the loop body's count over the
    /// [`DIRS_PER_INVOCATION`] direction pairs it evaluates).
    pub flops: f64,
    /// Special functions (sqrt, inversesqrt, exp, log, pow, trigonometry) per evaluation in the loop.
    pub special: f64,
    /// Flops per direction pair outside the loop (geometry), shared by every roughness value.
    pub setup_flops: f64,
    /// Bytes written per evaluation (RGB f32).
    pub bytes: u32,
}

impl Cost {
    /// Flops per evaluation on a grid with `roughs` roughness values per direction pair.
    pub fn flops_per_eval(&self, roughs: usize) -> f64 {
        self.flops + self.setup_flops / roughs.max(1) as f64
    }
}

/// GLSL.std.450 instructions that are special functions (not single arithmetic instructions).
fn is_special(ext: u32) -> bool {
    // 13..=25 trigonometry, 26 pow, 27..=30 exp/log, 31 sqrt, 32 inversesqrt.
    (13..=32).contains(&ext)
}

/// Counts a variant's float instructions in its optimised SPIR-V, inside and outside the loop.
pub fn counted_cost(model: &Model) -> Result<Cost> {
    counted_cost_with(model, &Preamble::new())
}

/// [`counted_cost`] of the kernel built with extra defines (the cost report's `USE_POW`).
pub fn counted_cost_with(model: &Model, extra: &Preamble) -> Result<Cost> {
    let key = model.variant_key();
    let spirv = if model.is_user() || model.is_measured() {
        // A user file: user.comp with its translated source; the loop over a chunk's pairs holds
        // one evaluation's work (ω_i, ω_o and the inlined BRDF).
        let m = crate::engine::Material::new(model)?;
        let preamble = m
            .preamble(crate::shader::user::Precision::F32)
            .define(
                "EVAL_DIRS",
                format!("{}u", crate::engine::DIRS_PER_INVOCATION),
            )
            .with(extra);
        // A reconstruction that runs in f64 where the device allows is counted so.
        let preamble = preamble.flag("MEASURED_F64", m.measured_f64(true, extra));
        crate::shader::compile("user.comp", &preamble, &m.label(), true, None)?
    } else {
        // The common path: a branch that few points take (the anisotropic D's compensated half
        // vector) is left out of the count, as it is out of most lanes' work.
        let preamble = crate::engine::tuning::variant_preamble(&key)
            .flag("VKB_COUNT_COMMON_PATH", true)
            .with(extra);
        crate::shader::compile("eval.comp", &preamble, &key.to_string(), true, None)?
    };
    let mut cost = counted_spirv(&spirv, DIRS_PER_INVOCATION as f64)?;
    if let Some(m) = &model.measured {
        // A table lookup moves the words it gathers as well as the RGB it writes.
        cost.bytes += m.table.gathered_bytes();
    }
    Ok(cost)
}

/// The float instructions of a compute module, weighted by component count: those inside its
/// outermost loop divided by `per_iteration` (the evaluations one iteration makes), and those
/// outside it.
pub fn counted_spirv(spirv: &[u32], per_iteration: f64) -> Result<Cost> {
    use rspirv::dr::Operand;
    use rspirv::spirv::Op;
    let module = rspirv::dr::load_words(spirv).map_err(|e| crate::Error::invalid(e.to_string()))?;
    // Component count of each float scalar or vector type.
    let mut width = std::collections::HashMap::new();
    for t in &module.types_global_values {
        match (t.class.opcode, t.result_id) {
            (Op::TypeFloat, Some(id)) => {
                width.insert(id, 1u32);
            }
            (Op::TypeVector, Some(id)) => {
                if let [Operand::IdRef(c), Operand::LiteralBit32(n)] = t.operands[..]
                    && width.contains_key(&c)
                {
                    width.insert(id, n);
                }
            }
            _ => {}
        }
    }
    // Result type of every instruction (a dot product's width is its operand's).
    let result_type: std::collections::HashMap<u32, u32> = module
        .functions
        .iter()
        .flat_map(|f| f.blocks.iter().flat_map(|b| b.instructions.iter()))
        .filter_map(|i| Some((i.result_id?, i.result_type?)))
        .collect();
    let width_of = |id: u32| {
        f64::from(
            result_type
                .get(&id)
                .and_then(|t| width.get(t).copied())
                .unwrap_or(1),
        )
    };
    let (mut in_loop, mut outside) = ([0.0f64; 2], [0.0f64; 2]); // [flops, special]
    for f in &module.functions {
        // The outermost structured loop: from its header block to its merge block.
        let mut merge: Option<u32> = None;
        for b in &f.blocks {
            let label = b.label.as_ref().and_then(|l| l.result_id);
            if merge.is_some() && label == merge {
                merge = None;
            }
            let looped = merge.is_some()
                || b.instructions
                    .iter()
                    .any(|i| i.class.opcode == Op::LoopMerge);
            if merge.is_none()
                && let Some(i) = b
                    .instructions
                    .iter()
                    .find(|i| i.class.opcode == Op::LoopMerge)
                && let Some(Operand::IdRef(m)) = i.operands.first()
            {
                merge = Some(*m);
            }
            let acc = if looped { &mut in_loop } else { &mut outside };
            for i in &b.instructions {
                let n = f64::from(
                    i.result_type
                        .and_then(|t| width.get(&t).copied())
                        .unwrap_or(0),
                );
                match i.class.opcode {
                    Op::FAdd
                    | Op::FSub
                    | Op::FMul
                    | Op::FDiv
                    | Op::FNegate
                    | Op::VectorTimesScalar => acc[0] += n,
                    Op::Dot => {
                        if let Some(Operand::IdRef(a)) = i.operands.first() {
                            acc[0] += 2.0 * width_of(*a) - 1.0;
                        }
                    }
                    Op::ExtInst => {
                        let ext = match i.operands.get(1) {
                            Some(Operand::LiteralExtInstInteger(e)) => *e,
                            _ => 0,
                        };
                        // 50: fma.
                        acc[0] += if ext == 50 { 2.0 * n } else { n };
                        if is_special(ext) {
                            acc[1] += n;
                        }
                    }
                    _ => {}
                }
            }
        }
    }
    let q = per_iteration;
    Ok(Cost {
        flops: in_loop[0] / q,
        special: in_loop[1] / q,
        setup_flops: outside[0] / q,
        bytes: 12,
    })
}

/// The `vkbrdf bench` report.
#[derive(Clone, Debug, Serialize)]
pub struct BenchReport {
    /// Device name.
    pub device: String,
    /// Driver name and version (lavapipe's speed depends on the Mesa release).
    pub driver: String,
    /// The kernel's output store form (chosen per device).
    pub output_stores: crate::engine::OutputStores,
    /// Model.
    pub model: String,
    /// Grid points.
    pub points: usize,
    /// Median kernel time (timestamps), s.
    pub gpu_kernel_s: f64,
    /// points / gpu_kernel_s.
    pub gpu_evals_per_s: f64,
    /// Including upload, dispatch and readback into a fresh result array (whose first-touch page
    /// faults a one-off evaluation pays).
    pub gpu_end_to_end_evals_per_s: f64,
    /// The same into a result array reused between runs, as a parameter sweep would: a device
    /// array the kernel writes in place (`Evaluator::eval_in_place`), no readback copy.
    pub gpu_end_to_end_reused_evals_per_s: f64,
    /// CPU twin in f32 on all cores.
    pub cpu_f32_evals_per_s: f64,
    /// CPU twin in f64 on all cores (NaN for a user file, which has none).
    pub cpu_f64_evals_per_s: f64,
    /// A user file's f64 build on the device, kernel rate.
    pub gpu_f64_evals_per_s: Option<f64>,
    /// rayon threads.
    pub cpu_threads: usize,
    /// min(FMA rate / flops per evaluation, bandwidth / bytes per evaluation).
    pub roofline_evals_per_s: f64,
    /// gpu_evals_per_s / roofline_evals_per_s.
    pub fraction_of_roofline: f64,
    /// The roofline measured (medians of passes interleaved with the runs).
    pub roofline: Roofline,
    /// The counted cost.
    pub cost: Cost,
    /// Runs per figure (after one warm-up).
    pub runs: usize,
    /// Every timed run's figures, in run order, so a reader can see the spread behind the medians
    /// on a shared machine.
    pub samples: BenchSamples,
}

/// Per-run figures of a [`BenchReport`], in run order (one entry per timed run).
#[derive(Clone, Debug, Default, Serialize)]
pub struct BenchSamples {
    /// Kernel time (timestamps), s: two entries per run, the fresh-array and the host-array
    /// evaluation (the same dispatches: the kernel does not depend on where the host copies its
    /// output).
    pub gpu_kernel_s: Vec<f64>,
    /// Upload, dispatch and readback into a fresh array, s.
    pub gpu_end_to_end_s: Vec<f64>,
    /// Upload and dispatch into a reused device array, written in place
    /// (`Evaluator::eval_in_place`), s.
    pub gpu_end_to_end_reused_s: Vec<f64>,
    /// Kernel time of those in-place runs, s: other dispatches (the output over several bindings,
    /// or fewer roughness values per invocation where the rows need more than four), so not
    /// mixed into `gpu_kernel_s`.
    pub gpu_kernel_in_place_s: Vec<f64>,
    /// Upload, dispatch and readback copy into a reused host array (`Evaluator::eval_into`), s.
    pub gpu_end_to_end_host_reused_s: Vec<f64>,
    /// CPU twin in f32, s.
    pub cpu_f32_s: Vec<f64>,
    /// CPU twin in f64, s.
    pub cpu_f64_s: Vec<f64>,
    /// A user file's f64 build on the device (kernel time), s.
    pub gpu_f64_s: Vec<f64>,
    /// FMA probe, flop/s (the pass run just before each run).
    pub fma_flops_per_s: Vec<f64>,
    /// Write probe, bytes/s (the pass run just before each run).
    pub write_bytes_per_s: Vec<f64>,
}

impl BenchSamples {
    /// Lowest and highest kernel rate over the runs, evaluations/s.
    ///
    /// ```
    /// let s = vkbrdf::analysis::bench::BenchSamples { gpu_kernel_s: vec![0.5, 0.25, 1.0], ..Default::default() };
    /// assert_eq!(s.kernel_rate_range(100), Some((100.0, 400.0)));
    /// assert_eq!(vkbrdf::analysis::bench::BenchSamples::default().kernel_rate_range(100), None);
    /// ```
    pub fn kernel_rate_range(&self, points: usize) -> Option<(f64, f64)> {
        let n = points as f64;
        let fastest = self.gpu_kernel_s.iter().copied().reduce(f64::min)?;
        let slowest = self.gpu_kernel_s.iter().copied().reduce(f64::max)?;
        Some((n / slowest, n / fastest))
    }
}

/// Benchmarks one model on one grid, every backend side by side.
pub fn bench(
    ev: &Evaluator,
    material: &Material,
    grid: &Grid,
    runs: usize,
    roof: Roofline,
) -> Result<BenchReport> {
    let model = material;
    let n = grid.points() as f64;
    let dirs = rounded_dirs(grid);
    let _ = ev.eval(model, grid)?; // warm-up: compile, first touch
    let mut reused = crate::vk::host::try_zeroed_vec(grid.points() * 3).ok_or_else(|| {
        crate::Error::invalid(format!(
            "cannot allocate {} bytes of host memory for bench's reused result array",
            grid.points() * 12
        ))
    })?;
    ev.eval_into(model, grid, &mut reused)?; // its pages mapped once, before the timed runs
    let mut device_array = ev.device_array(grid)?; // zeroed: mapped before the timed runs too
    ev.eval_in_place(model, grid, &mut device_array)?;

    let probes = Probes::new(ev)?;
    let mut s = BenchSamples::default();
    for _ in 0..runs {
        // Interleaved so that drift on a shared machine hits every backend and the roofline alike.
        let (a, b) = probes.once(ev)?;
        s.fma_flops_per_s.push(a);
        s.write_bytes_per_s.push(b);
        let t = Instant::now();
        let r = ev.eval(model, grid)?;
        s.gpu_end_to_end_s.push(t.elapsed().as_secs_f64());
        s.gpu_kernel_s.push(r.kernel_s);
        drop(r);
        let t = Instant::now();
        let r = ev.eval_into(model, grid, &mut reused)?;
        s.gpu_end_to_end_host_reused_s
            .push(t.elapsed().as_secs_f64());
        s.gpu_kernel_s.push(r.kernel_s);
        let t = Instant::now();
        let r = ev.eval_in_place(model, grid, &mut device_array)?;
        s.gpu_end_to_end_reused_s.push(t.elapsed().as_secs_f64());
        s.gpu_kernel_in_place_s.push(r.kernel_s);

        if model.is_user() {
            // No twin: the f64 column is the file's f64 build on the device.
            s.gpu_f64_s.push(ev.eval_f64(model, grid)?.kernel_s);
            continue;
        }
        let t = Instant::now();
        let _v: Vec<f32> = try_eval_cpu(model, grid, &dirs)?;
        s.cpu_f32_s.push(t.elapsed().as_secs_f64());
        let t = Instant::now();
        let _v: Vec<f64> = try_eval_cpu(model, grid, &dirs)?;
        s.cpu_f64_s.push(t.elapsed().as_secs_f64());
    }
    // The roofline's medians include the pass made before the benchmark.
    let with_first = |first: f64, v: &[f64]| median(&[&[first][..], v].concat());
    let roof = Roofline {
        flops_per_s: with_first(roof.flops_per_s, &s.fma_flops_per_s),
        write_bytes_per_s: with_first(roof.write_bytes_per_s, &s.write_bytes_per_s),
    };
    let cost = counted_cost(material.model())?;
    let roof_evals = (roof.flops_per_s / cost.flops_per_eval(grid.roughness.len()).max(1.0))
        .min(roof.write_bytes_per_s / f64::from(cost.bytes));
    let kt = median(&s.gpu_kernel_s);
    Ok(BenchReport {
        device: ev.device().name.clone(),
        driver: ev.device().driver.clone(),
        output_stores: ev.stores(),
        model: material.model().name.clone(),
        points: grid.points(),
        gpu_kernel_s: kt,
        gpu_evals_per_s: n / kt,
        gpu_end_to_end_evals_per_s: n / median(&s.gpu_end_to_end_s),
        gpu_end_to_end_reused_evals_per_s: n / median(&s.gpu_end_to_end_reused_s),
        cpu_f32_evals_per_s: n / median(&s.cpu_f32_s),
        cpu_f64_evals_per_s: n / median(&s.cpu_f64_s),
        gpu_f64_evals_per_s: (!s.gpu_f64_s.is_empty()).then(|| n / median(&s.gpu_f64_s)),
        cpu_threads: rayon::current_num_threads(),
        roofline_evals_per_s: roof_evals,
        fraction_of_roofline: (n / kt) / roof_evals,
        roofline: roof,
        cost,
        runs,
        samples: s,
    })
}

/// Direction pairs as a layout of their own (`bench --pairs N`): N random hemisphere pairs, one
/// roughness value, the kernel reading each pair's record and its tangent frame.
#[derive(Clone, Debug, Serialize)]
pub struct PairsBench {
    /// Model.
    pub model: String,
    /// Whether its lobe is anisotropic (the frame set pair by pair).
    pub anisotropic: bool,
    /// Pairs per run.
    pub pairs: usize,
    /// Median kernel time (timestamps), s.
    pub gpu_kernel_s: f64,
    /// pairs / gpu_kernel_s.
    pub gpu_evals_per_s: f64,
    /// Whether the kernel makes each pair's record itself (f64 on the device, `POINT_VECTORS`),
    /// or reads the vectors as they are (a user or measured file).
    pub records_in_kernel: bool,
    /// Median host time to make the records from the f32 vectors (f64, all of them), s; 0 where
    /// the kernel makes them.
    pub records_s: f64,
    /// Vectors to values: the check, records, upload, dispatch, readback.
    pub end_to_end_evals_per_s: f64,
    /// Vectors to values written in place into a kept device array
    /// ([`crate::Evaluator::eval_pairs_in_place`], what Python's `eval_points` does in a loop
    /// over pairs of one count): the check (the kernel's, where it reads the arrays where they
    /// lie) and dispatch, no readback. 0 where the kernel does not make the records.
    pub in_place_evals_per_s: f64,
    /// Bytes the kernel moves per evaluation: the record read and the RGB written.
    pub bytes_per_eval: u32,
    /// Float operations per evaluation counted in the point-list kernel's SPIR-V.
    pub flops: f64,
    /// min(FMA rate / flops, write bandwidth / bytes), both measured in this run.
    pub roofline_evals_per_s: f64,
    /// gpu_evals_per_s / roofline_evals_per_s.
    pub fraction_of_roofline: f64,
}

/// [`PairsBench`] of `material` over `n` pairs, medians of `runs` after a warm-up.
pub fn pairs_bench(
    ev: &Evaluator,
    material: &Material,
    n: usize,
    runs: usize,
    roof: Roofline,
) -> Result<PairsBench> {
    crate::grid::within_budget("bench --pairs", n as u128 * 128)?;
    // Uniform on the upper hemisphere, deterministic.
    let mut rng = super::stats::SplitMix64(0x5eed);
    let mut dir = || {
        let (c, a) = (rng.unit(), std::f64::consts::TAU * rng.unit());
        let s = (1.0 - c * c).sqrt();
        [s * a.cos(), s * a.sin(), c]
    };
    let vectors: Vec<f32> = (0..n)
        .flat_map(|_| {
            let (l, v) = (dir(), dir());
            [l[0], l[1], l[2], v[0], v[1], v[2]].map(|x| x as f32)
        })
        .collect();
    let rt = crate::grid::rough_table(&crate::grid::rough_values(&[0.25], true));
    // A user file's or a measured file's kernel reads the vectors as given: no records; the
    // catalogue's makes them itself where the device has f64.
    let direct = material.is_user();
    let in_kernel = direct || ev.device().float64;
    let pairs = crate::grid::PairArrays::interleaved(&vectors)?;
    let (mut kernel, mut host, mut e2e, mut placed) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut arr = if in_kernel {
        Some(ev.pairs_array(n, 1)?)
    } else {
        None
    };
    let mut once = |warm: bool| -> Result<()> {
        if let Some(arr) = arr.as_mut() {
            let t = Instant::now();
            ev.eval_pairs_in_place(material, &pairs, &rt, arr)?;
            placed.push(t.elapsed().as_secs_f64());
        }
        let t = Instant::now();
        let r = if in_kernel {
            host.push(0.0);
            ev.eval_pairs(material, &pairs, &rt)?.0
        } else {
            let recs = crate::engine::vectors_to_records(&vectors);
            host.push(t.elapsed().as_secs_f64());
            ev.eval_points(material, &recs, &rt)?
        };
        e2e.push(t.elapsed().as_secs_f64());
        kernel.push(r.kernel_s);
        if warm {
            host.clear();
            e2e.clear();
            kernel.clear();
            placed.clear();
        }
        Ok(())
    };
    once(true)?; // warm-up: compile, first touch
    for _ in 0..runs.max(1) {
        once(false)?;
    }
    let cost = counted_cost_with(
        material.model(),
        &Preamble::new()
            .flag("POINT_LIST", true)
            .flag("POINT_VECTORS", in_kernel && !direct),
    )?;
    let words_in = if in_kernel {
        6
    } else {
        crate::grid::RECORD_WORDS as u32
    };
    let gathered = material.measured().map_or(0, |t| t.gathered_bytes());
    let bytes = 4 * words_in + 12 + gathered;
    let flops = cost.flops_per_eval(1);
    let roof_evals =
        (roof.flops_per_s / flops.max(1.0)).min(roof.write_bytes_per_s / f64::from(bytes));
    let kt = median(&kernel);
    Ok(PairsBench {
        model: material.model().name.clone(),
        anisotropic: material.key().aniso,
        pairs: n,
        gpu_kernel_s: kt,
        gpu_evals_per_s: n as f64 / kt,
        records_in_kernel: in_kernel,
        records_s: median(&host),
        end_to_end_evals_per_s: n as f64 / median(&e2e),
        in_place_evals_per_s: if placed.is_empty() {
            0.0
        } else {
            n as f64 / median(&placed)
        },
        bytes_per_eval: bytes,
        flops,
        roofline_evals_per_s: roof_evals,
        fraction_of_roofline: (n as f64 / kt) / roof_evals,
    })
}

/// One sampler's throughput in the χ² kernel (`bench --samplers`).
#[derive(Clone, Debug, Serialize)]
pub struct SamplerBench {
    /// The sampler.
    pub sampler: &'static str,
    /// Samples drawn and histogrammed per run.
    pub samples: u64,
    /// Median kernel time, s.
    pub kernel_s: f64,
    /// Samples per second (kernel).
    pub samples_per_s: f64,
    /// Counted cost per sample (the kernel's sample loop, specialised to this sampler; includes the
    /// hash and the cell lookup).
    pub cost: Cost,
    /// FMA rate / flops per sample: the compute roofline (the histogram's atomic adds are not
    /// plain writes, so no bandwidth bound is claimed).
    pub roofline_samples_per_s: f64,
    /// samples_per_s / roofline_samples_per_s.
    pub fraction_of_roofline: f64,
    /// Median wall time of one whole test at these samples (101² cells, the twin's density):
    /// sampling, readback, the cell integrals and the verdict, s.
    pub test_s: f64,
    /// Median host time of that test's cell integrals, s.
    pub integrals_s: f64,
}

/// Every sampler of the χ² harness timed at ω_i 45° from the normal, α = 0.3, `samples` samples a
/// run, median of `runs` whole tests (after a warm-up), against the roofline `roof` of the same
/// session.
pub fn sampler_bench(
    ev: &Evaluator,
    roof: Roofline,
    samples: u64,
    runs: usize,
) -> Result<Vec<SamplerBench>> {
    use crate::analysis::chi2::{Chi2Options, SAMPLERS, run_at, sampler_preamble};
    let v = [
        std::f64::consts::FRAC_1_SQRT_2,
        0.0,
        std::f64::consts::FRAC_1_SQRT_2,
    ];
    let o = Chi2Options {
        samples,
        ..Chi2Options::default()
    };
    let mut out = Vec::new();
    for (s, name, _) in SAMPLERS {
        let test = || {
            let t0 = std::time::Instant::now();
            let r = run_at(ev, s, v, s.params(0.3), &o, None)?;
            Ok::<_, crate::Error>((r.gpu_s, t0.elapsed().as_secs_f64(), r.integrals_s))
        };
        test()?;
        let (mut kernel, mut wall, mut host) = (Vec::new(), Vec::new(), Vec::new());
        for _ in 0..runs.max(1) {
            let (k, w, i) = test()?;
            kernel.push(k);
            wall.push(w);
            host.push(i);
        }
        let kt = median(&kernel);
        let spirv = ev.compile(crate::kernels::CHI2.entry, &sampler_preamble(s), name)?;
        let cost = counted_spirv(&spirv, 1.0)?;
        let roof_s = roof.flops_per_s / cost.flops.max(1.0);
        let rate = samples as f64 / kt;
        out.push(SamplerBench {
            sampler: name,
            samples,
            kernel_s: kt,
            samples_per_s: rate,
            cost,
            roofline_samples_per_s: roof_s,
            fraction_of_roofline: rate / roof_s,
            test_s: median(&wall),
            integrals_s: median(&host),
        });
    }
    Ok(out)
}

/// One material × one model fitted again and again (`bench --fit RUNS`): the issue's case, seven
/// free parameters (albedo RGB, f0 RGB, roughness) of Lambert + GGX fitted to data made from it,
/// at the default sample set and starts.
#[derive(Clone, Debug, Serialize)]
pub struct FitBench {
    /// The model fitted.
    pub model: String,
    /// The data (the model with known parameters).
    pub data: String,
    /// Free coordinates.
    pub free: usize,
    /// Sample pairs.
    pub samples: usize,
    /// Starts.
    pub starts: usize,
    /// Timed fits (after a warm-up fit that compiles the variant).
    pub runs: usize,
    /// Median wall time of a fit, s.
    pub median_s: f64,
    /// Fastest and slowest fit, s.
    pub min_s: f64,
    /// Slowest fit, s.
    pub max_s: f64,
    /// Model evaluations per fit (each over the sample set).
    pub evaluations: usize,
    /// Dispatches per fit.
    pub dispatches: usize,
    /// BRDF values per second over the whole fit (values computed / median_s).
    pub evals_per_s: f64,
    /// Float operations per value counted in the batch kernel's SPIR-V.
    pub flops: f64,
    /// Bytes per value: the pair's 24 read, the RGB's 12 written (one parameter block per row
    /// is shared by the row's pairs).
    pub bytes_per_eval: u32,
    /// min(FMA rate / flops, write bandwidth / bytes), measured in this run.
    pub roofline_evals_per_s: f64,
    /// evals_per_s / roofline_evals_per_s: the whole fit's rate, host work included.
    pub fraction_of_roofline: f64,
    /// Largest relative error of a recovered parameter.
    pub max_param_rel_err: f64,
    /// The metric at the fit.
    pub error: f64,
}

/// [`FitBench`]: `runs` fits after a warm-up.
pub fn fit_bench(ev: &Evaluator, runs: usize, roof: Roofline) -> Result<FitBench> {
    use crate::fit::{Data, FitOptions, data_values, fit, free_set, sample_pairs};
    let spec = "diffuse=lambert,d=ggx,g=smith-correlated,f=schlick";
    let (albedo, f0, r) = ([0.3, 0.5, 0.7], [0.04, 0.08, 0.12], 0.4);
    let mut truth = Model::parse(spec)?;
    truth.set("albedo", &albedo)?;
    truth.set("f0", &f0)?;
    let model = Model::parse(spec)?;
    let (free, notes) = free_set(&model, None)?;
    let opts = FitOptions::default();
    let pairs = sample_pairs(opts.samples, opts.theta_max, opts.seed);
    let values = data_values(ev, &truth, r, &pairs)?;
    let data = Data {
        name: "lambert+ggx (albedo 0.3, 0.5, 0.7, f0 0.04, 0.08, 0.12, r 0.4)",
        values: &values,
        pairs: &pairs,
    };
    let mut times = Vec::new();
    let mut last = None;
    for k in 0..=runs.max(1) {
        let t = Instant::now();
        let res = fit(ev, data, &model, (&free, notes.clone()), &opts)?;
        if k > 0 {
            times.push(t.elapsed().as_secs_f64());
        }
        last = Some(res);
    }
    let res = last.ok_or_else(|| crate::Error::invalid("no fit ran"))?;
    let want: Vec<f64> = albedo.iter().chain(&f0).copied().chain([r]).collect();
    let got: Vec<f64> = ["albedo", "f0", "roughness"]
        .iter()
        .flat_map(|n| res.params[*n].clone())
        .collect();
    let max_param_rel_err = got
        .iter()
        .zip(&want)
        .map(|(g, w)| (g - w).abs() / w)
        .fold(0.0, f64::max);
    let cost = counted_cost_with(
        &model,
        &Preamble::new()
            .flag("POINT_LIST", true)
            .flag("POINT_VECTORS", ev.device().float64)
            .flag("PARAMS_ROWS", true),
    )?;
    let flops = cost.flops_per_eval(1);
    let bytes = 24 + 12;
    let roof_evals =
        (roof.flops_per_s / flops.max(1.0)).min(roof.write_bytes_per_s / f64::from(bytes));
    let med = median(&times);
    let per_s = res.values as f64 / med;
    Ok(FitBench {
        model: spec.into(),
        data: data.name.into(),
        free: got.len(),
        samples: opts.samples,
        starts: opts.starts,
        runs: times.len(),
        median_s: med,
        min_s: times.iter().copied().fold(f64::INFINITY, f64::min),
        max_s: times.iter().copied().fold(0.0, f64::max),
        evaluations: res.evaluations,
        dispatches: res.dispatches,
        evals_per_s: per_s,
        flops,
        bytes_per_eval: bytes,
        roofline_evals_per_s: roof_evals,
        fraction_of_roofline: per_s / roof_evals,
        max_param_rel_err,
        error: res.error,
    })
}
