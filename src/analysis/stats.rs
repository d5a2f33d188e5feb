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
