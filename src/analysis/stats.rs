//! The order statistics the reports share, one definition each.

/// The median (upper of the middle two for an even count) of a non-empty list.
pub(crate) fn median(v: &[f64]) -> f64 {
    if v.is_empty() {
        return f64::NAN; // nothing measured (a user file has no CPU twin to time)
    }
    let mut v = v.to_vec();
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// The element at fraction `p` of a sorted list, index ⌊(n − 1) p⌋; the default when empty.
pub(crate) fn quantile<T: Copy + Default>(sorted: &[T], p: f64) -> T {
    sorted
        .get(((sorted.len().max(1) - 1) as f64 * p) as usize)
        .copied()
        .unwrap_or_default()
}

/// [`quantile`] with the index rounded to nearest, round((n − 1) p).
pub(crate) fn quantile_rounded<T: Copy + Default>(sorted: &[T], p: f64) -> T {
    sorted
        .get(((sorted.len().max(1) - 1) as f64 * p).round() as usize)
        .copied()
        .unwrap_or_default()
}

/// splitmix64 (Steele, Lea & Flood 2014): a small, well-mixed generator, so samples are
/// reproducible from a seed.
pub(crate) struct SplitMix64(pub(crate) u64);

impl SplitMix64 {
    pub(crate) fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1), 53 bits.
    pub(crate) fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Any double, NaN aside: a uniform bit pattern.
    pub(crate) fn any(&mut self) -> f64 {
        loop {
            let x = f64::from_bits(self.next());
            if !x.is_nan() {
                return x;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_follow_their_index_rule() {
        let v: Vec<u64> = (0..=10).collect();
        assert_eq!(quantile(&v, 0.99), 9);
        assert_eq!(quantile_rounded(&v, 0.99), 10);
        assert_eq!(quantile::<f64>(&[], 0.5), 0.0);
        assert_eq!(median(&[3.0, 1.0, 2.0, 4.0]), 3.0);
    }
}
