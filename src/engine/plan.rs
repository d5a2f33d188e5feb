//! The grid decides the dispatch: pure planners that cut a grid into dispatches within the device's
//! limits (binding range, workgroup count, memory budget), each checked by doctests and tests.

/// A block of the grid evaluated by one dispatch.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Chunk {
    /// First direction pair.
    pub dir0: usize,
    /// Direction pairs.
    pub dirs: usize,
    /// First roughness index.
    pub rough0: usize,
    /// Roughness values.
    pub roughs: usize,
}

/// Most roughness values one invocation loops over (see [`plan_chunks`]).
pub const MAX_ROUGH_PER_INVOCATION: usize = 4096;

/// Consecutive direction pairs per invocation of `eval.comp` (its `EVAL_DIRS`, a multiple of 8):
/// their RGB floats are `3 · DIRS_PER_INVOCATION / 4` 16-byte words per roughness value, stored 32
/// bytes at a time.
pub const DIRS_PER_INVOCATION: usize = 8;
const _: () = assert!(
    DIRS_PER_INVOCATION.is_multiple_of(8),
    "store.glsl stores 32 bytes at a time"
);

/// Local size of the evaluation kernels.
pub const LOCAL_SIZE: usize = 64;

/// Direction pairs a chunk's output plane holds: `dirs` rounded up to whole invocations.
pub fn dir_stride(dirs: usize) -> usize {
    dirs.next_multiple_of(DIRS_PER_INVOCATION)
}

/// Bytes of a chunk's output: `roughs` planes of [`dir_stride`] RGB f32 values.
pub fn chunk_bytes(c: &Chunk) -> usize {
    dir_stride(c.dirs) * c.roughs * 12
}

/// Smallest output a chunk can have (one invocation's directions, one roughness value).
pub const MIN_OUTPUT_BYTES: usize = DIRS_PER_INVOCATION * 12;

/// In which order [`plan_chunks`] cuts the grid.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ChunkOrder {
    /// Chunks follow the file's order (roughness-major), so each can be written as it arrives.
    File,
    /// Every chunk holds all roughness values (up to [`MAX_ROUGH_PER_INVOCATION`]) of a block of
    /// direction pairs: each invocation's geometry then serves the whole roughness loop.
    AllRoughness,
}

/// Splits a grid into chunks whose output ([`chunk_bytes`]) fits `cap_bytes` (at least
/// [`MIN_OUTPUT_BYTES`]) and the workgroup-count limit. Direction splits fall on whole invocations.
pub fn plan_chunks(
    dirs: usize,
    roughs: usize,
    cap_bytes: usize,
    max_groups: usize,
    order: ChunkOrder,
) -> Vec<Chunk> {
    let per = 12usize; // RGB f32
    let cap_bytes = cap_bytes.max(MIN_OUTPUT_BYTES);
    let q = DIRS_PER_INVOCATION;
    // At most MAX_ROUGH_PER_INVOCATION roughness values per invocation: llvmpipe's loop limiter
    // ends a loop after ~65535 iterations per invocation.
    let all = roughs.clamp(1, MAX_ROUGH_PER_INVOCATION);
    // Most direction pairs (whole invocations, within the workgroup-count limit) whose output fits
    // with `rough_per` roughness values each.
    let max_dirs = |rough_per: usize| {
        ((cap_bytes / (per * rough_per)) / q * q)
            .max(q)
            .min(q * LOCAL_SIZE * max_groups * max_groups)
    };
    let (rough_per, dir_per) = match order {
        ChunkOrder::File => {
            let rough_per = (cap_bytes / (per * dir_stride(dirs.max(1)))).clamp(1, all);
            let dir_per = if rough_per > 1 {
                dirs
            } else {
                dirs.min(max_dirs(1))
            };
            (rough_per, dir_per)
        }
        ChunkOrder::AllRoughness => {
            // As many whole invocations as fit with every roughness value, then fewer roughness
            // values only if even one invocation's worth does not fit.
            let rough_per = (cap_bytes / (per * q)).clamp(1, all);
            (rough_per, dirs.min(max_dirs(rough_per)))
        }
    };
    let mut out = Vec::new();
    let mut r0 = 0;
    while r0 < roughs {
        let rn = rough_per.min(roughs - r0);
        let mut d0 = 0;
        while d0 < dirs {
            let dn = dir_per.min(dirs - d0);
            out.push(Chunk {
                dir0: d0,
                dirs: dn,
                rough0: r0,
                roughs: rn,
            });
            d0 += dn;
        }
        r0 += rn;
    }
    out
}

/// The chunks of an in-place evaluation into a device array ([`crate::Evaluator::eval_in_place`]):
/// [`ChunkOrder::File`] chunks of at most `cap_bytes`, each a contiguous part of the result
/// (whole roughness rows, as evenly split as the cap allows, or whole invocations of one row),
/// bound at byte `(rough0 · dirs + dir0) · 12`. `None` unless the pair count is a multiple of
/// [`DIRS_PER_INVOCATION`] (a row then has no padding past its last invocation) or, for a point
/// list (`points`), there is one roughness row (its last invocation's padding goes past the end,
/// where [`crate::Evaluator::pairs_array`] leaves room for it); a point list of several rows
/// takes one chunk (each chunk uploads its pairs); and every chunk starts at a multiple of the
/// device's storage offset alignment `align`.
///
/// ```
/// use vkbrdf::engine::in_place_chunks;
/// // 90 × 90 × 180 pairs, 16 roughness values, 128 MiB bindings (7 rows): rows 0..6, 6..12, 12..16.
/// let c = in_place_chunks(false, 1_458_000, 16, 128 << 20, 65535, 16).unwrap();
/// let rows: Vec<_> = c.iter().map(|c| (c.rough0, c.roughs)).collect();
/// assert_eq!(rows, [(0, 6), (6, 6), (12, 4)]);
/// assert!(in_place_chunks(false, 1_458_001, 16, 128 << 20, 65535, 16).is_none());
/// // Row 7 starts at byte 122 472 000, not a multiple of 256.
/// assert!(in_place_chunks(false, 1_458_000, 16, 128 << 20, 65535, 256).is_none());
/// // 10⁶ + 3 pairs of one roughness value: two chunks, the first of whole invocations.
/// let c = in_place_chunks(true, 1_000_003, 1, 8 << 20, 65535, 16).unwrap();
/// assert_eq!((c.len(), c[0].dirs % 8, c[1].dir0 + c[1].dirs), (2, 0, 1_000_003));
/// assert!(in_place_chunks(true, 1_000_003, 2, 8 << 20, 65535, 16).is_none());
/// assert!(in_place_chunks(true, 1_000_000, 2, 8 << 20, 65535, 16).is_none());
/// assert_eq!(in_place_chunks(true, 1_000_000, 2, 32 << 20, 65535, 16).unwrap().len(), 1);
/// ```
pub fn in_place_chunks(
    points: bool,
    dirs: usize,
    roughs: usize,
    cap_bytes: usize,
    max_groups: usize,
    align: u64,
) -> Option<Vec<Chunk>> {
    let padded_tail = points && roughs == 1;
    if dirs == 0 || !(padded_tail || dirs.is_multiple_of(DIRS_PER_INVOCATION)) {
        return None;
    }
    // Whole rows split evenly (16 rows at 7 per binding: 6 + 6 + 4, not 7 + 7 + 2), since each
    // invocation's geometry serves only its chunk's roughness values.
    let row = dir_stride(dirs) * 12;
    let max_rows = (cap_bytes / row).clamp(1, roughs.clamp(1, MAX_ROUGH_PER_INVOCATION));
    let rows = roughs.div_ceil(roughs.div_ceil(max_rows)).max(1);
    let cap = if cap_bytes >= row {
        rows * row
    } else {
        cap_bytes
    };
    let chunks = plan_chunks(dirs, roughs, cap, max_groups, ChunkOrder::File);
    let align = align.max(1) as usize;
    // A point list's table is uploaded per chunk: several rows in it share one upload only when
    // one chunk holds them all.
    let one_upload = !points || roughs == 1 || chunks.len() == 1;
    (one_upload
        && chunks
            .iter()
            .all(|c| ((c.rough0 * dirs + c.dir0) * 12).is_multiple_of(align)))
    .then_some(chunks)
}

/// Most output bindings of one in-place dispatch (`OUT_PARTS` in eval.comp: bindings 3, 5, 6, 7).
pub const MAX_OUT_PARTS: usize = 4;

/// An in-place evaluation as one dispatch over the whole grid whose output is `parts` bindings of
/// `per` roughness rows each (the last may hold fewer), so every invocation serves all roughness
/// values: `Some((parts, per))` when the rows do not fit one binding of `cap_bytes`, fit
/// [`MAX_OUT_PARTS`], and every part starts at a multiple of `align`; the pair count must be a
/// multiple of [`DIRS_PER_INVOCATION`]. The shader derives `per` as `ceil(roughs / parts)`.
///
/// ```
/// use vkbrdf::engine::in_place_parts;
/// // 90 × 90 × 180 pairs (17.5 MB rows), 16 roughness values, 128 MiB bindings: 6 + 6 + 4 rows.
/// assert_eq!(in_place_parts(1_458_000, 16, 128 << 20, 16), Some((3, 6)));
/// assert_eq!(in_place_parts(1_458_000, 7, 128 << 20, 16), None); // one binding holds them
/// assert_eq!(in_place_parts(1_458_000, 64, 128 << 20, 16), None); // more than 4 parts
/// ```
pub fn in_place_parts(
    dirs: usize,
    roughs: usize,
    cap_bytes: usize,
    align: u64,
) -> Option<(usize, usize)> {
    let row = dirs * 12;
    if dirs == 0 || !dirs.is_multiple_of(DIRS_PER_INVOCATION) || row > cap_bytes {
        return None;
    }
    let first = roughs.div_ceil(cap_bytes / row);
    let per = roughs.div_ceil(first);
    let parts = roughs.div_ceil(per);
    let align = align.max(1) as usize;
    (parts > 1
        && parts <= MAX_OUT_PARTS
        && per <= MAX_ROUGH_PER_INVOCATION
        && roughs.div_ceil(parts) == per
        && (0..parts).all(|q| (q * per * row).is_multiple_of(align)))
    .then_some((parts, per))
}

/// Workgroup counts for `n` invocations within a per-dimension limit: (x, y, invocations per row).
pub fn groups_for(n: usize, max: u32) -> ([u32; 3], u32) {
    groups_for_size(n, max, LOCAL_SIZE)
}

/// [`groups_for`] with another local size.
pub(crate) fn groups_for_size(n: usize, max: u32, local: usize) -> ([u32; 3], u32) {
    let groups = n.div_ceil(local).max(1);
    let gx = groups.min(max as usize);
    let gy = groups.div_ceil(gx);
    ([gx as u32, gy as u32, 1], (gx * local) as u32)
}

/// Smallest chunk an allocation failure retries down to.
pub(crate) const MIN_CHUNK_BYTES: usize = 64 << 10;

/// Memory budget of one dispatch's output buffer.
pub(crate) const CHUNK_BUDGET: usize = 256 << 20;
