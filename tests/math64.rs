//! The f64 math library (shaders/math64.glsl) against Rust's f64 functions: within 4 ulp over the
//! whole domain, and NaN, ±Inf and ±0 where Rust has them.

mod common;

use vkbrdf::analysis::math64::{FUNCTIONS, measure};

#[test]
fn every_function_is_within_4_ulp_of_rust() {
    let Some(ev) = common::evaluator() else {
        return;
    };
    // 2^18 random arguments per function plus the edges: 4.5 million in all.
    let rows = measure(ev, 1 << 18, 0x5eed, None).unwrap();
    assert_eq!(rows.len(), FUNCTIONS.len());
    let mut bad = Vec::new();
    for r in &rows {
        eprintln!(
            "{:<12} {:>8} args  max {:>3} ulp  mean {:.3}  worst at {:?}: {:e} vs {:e}  specials {}",
            r.name,
            r.samples,
            r.max_ulp,
            r.mean_ulp,
            r.worst_at,
            r.worst.0,
            r.worst.1,
            r.special_mismatches
        );
        if r.max_ulp > 4 || r.special_mismatches > 0 {
            bad.push(format!(
                "{} max {} ulp at {:?}, specials {} (first {:?})",
                r.name, r.max_ulp, r.worst_at, r.special_mismatches, r.first_special
            ));
        }
    }
    assert!(bad.is_empty(), "{bad:#?}");
}
