//! Twin of `shaders/cell.glsl`: the cell of a continuous coordinate.

/// Twin of `floor_index`: floor(x) within [0, n − 1], 0 for NaN (n ≤ 2²³), as the kernels bin a
/// coordinate (χ²'s histogram, the measured tables' bins).
///
/// ```
/// use vkbrdf::cpu::cell::floor_index;
/// assert_eq!(floor_index(2.7, 71), 2);
/// assert_eq!(floor_index(71.0, 71), 70);
/// assert_eq!(floor_index(-0.5, 71), 0);
/// assert_eq!(floor_index(f32::NAN, 71), 0);
/// ```
pub fn floor_index(x: f32, n: u32) -> u32 {
    let c = if x > 0.0 { x.min((n - 1) as f32) } else { 0.0 };
    // floor(c) + 2^23 is exact for c < 2^23: its bits less 2^23's are the integer.
    (c.floor() + 8388608.0).to_bits() - 0x4B00_0000
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The bins the kernels took before (`min(uint(x), n - 1)`, a saturating conversion that
    /// gives 0 for NaN and negatives), over integers, their neighbours and the ends.
    #[test]
    fn floor_index_is_the_saturated_truncation_capped_at_the_last_cell() {
        for &n in &[1u32, 2, 71, 90, 180, 4096, 1 << 23] {
            let mut xs = vec![f32::NAN, f32::NEG_INFINITY, f32::INFINITY, -1.0, -0.0, 0.0];
            for k in [0u32, 1, 2, n / 2, n.saturating_sub(1), n, n + 1] {
                let x = k as f32;
                xs.extend([x, x.next_up(), x.next_down(), x + 0.5]);
            }
            for x in xs {
                let old = (x as u32).min(n - 1);
                assert_eq!(floor_index(x, n), old, "x {x:e}, n {n}");
            }
        }
    }
}
