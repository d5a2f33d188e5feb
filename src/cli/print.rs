//! The reports' text on stdout: parity, physical checks, the stability suite.

use anyhow::Result;
use vkbrdf::analysis::{parity::ParityReport, physics::CheckReport, stress::Report};

/// Prints the report.
pub fn print_parity(r: &ParityReport) -> Result<()> {
    say!(
        "parity {} [{}] on {}: {} points",
        r.model,
        r.variant,
        r.device,
        r.points
    );
    say!(
        "  end to end (vs f64 at the exact angles): max abs err {:.3e}, max rel err {:.3e} (floor {:.0e} of each roughness slice's max), tolerance {:.1e}",
        r.max_abs_err,
        r.max_rel_err,
        r.rel_floor,
        r.tolerance
    );
    say!(
        "  ulp p50 {} p99 {} max {}",
        r.ulp_p50,
        r.ulp_p99,
        r.ulp_max
    );
    say!(
        "  gpu nan/inf/neg {}/{}/{}, cpu nan/inf/neg {}/{}/{}",
        r.gpu_nan,
        r.gpu_inf,
        r.gpu_negative,
        r.cpu_nan,
        r.cpu_inf,
        r.cpu_negative
    );
    say!(
        "  at the kernel's rounded inputs (vs f64 at the same f32 tables): {:.3e}; the rounding alone moves the f64 reference by {:.3e}",
        r.rounded_input_rel_err,
        r.input_rounding_rel_err
    );
    say!("  worst points (r, theta_i, theta_o, phi, channel: gpu vs ref, rel, ulp):");
    for w in &r.worst {
        say!(
            "    r={:.4} ti={:.3} to={:.3} phi={:.3} c{}: {:.9e} vs {:.9e}  rel {:.2e}  ulp {}",
            w.roughness,
            w.theta_i,
            w.theta_o,
            w.phi,
            w.channel,
            w.gpu,
            w.reference,
            w.rel_err,
            w.ulp
        );
    }
    say!(
        "  {} (judged {})",
        if r.pass { "PASS" } else { "FAIL" },
        r.judged
    );
    Ok(())
}

/// Prints the report.
pub fn print_check(r: &CheckReport) -> Result<()> {
    say!(
        "check {} [{}] on {}: {} points",
        r.model,
        r.variant,
        r.device,
        r.points
    );
    say!(
        "  census: {} negative, {} NaN, {} Inf",
        r.negative,
        r.nan,
        r.inf
    );
    for w in &r.census_worst {
        say!(
            "    r={:.4} ti={:.3} to={:.3} phi={:.3} c{}: {:e}",
            w.0,
            w.1,
            w.2,
            w.3,
            w.4,
            w.5
        );
    }
    say!(
        "  reciprocity: max {:.3e}, p99 {:.3e} relative asymmetry{}",
        r.reciprocity_max_rel,
        r.reciprocity_p99_rel,
        if r.reciprocal_by_design {
            ""
        } else if r.measured {
            " (a measurement of the data, not judged)"
        } else {
            " (not reciprocal by design)"
        }
    );
    say!(
        "  white furnace: max E = {:.6} ± {:.1e} (1 sigma; {} samples in {} scrambled replicas per value) -> {}",
        r.max_albedo,
        r.max_albedo_err,
        r.sampling.samples,
        r.sampling.replicas,
        if r.energy_conserving {
            "E <= 1 within 3 sigma"
        } else {
            "GAINS ENERGY"
        }
    );
    if let Some(why) = r.known_energy_gain {
        say!("  known to gain energy: {why}");
    }
    let mut last = (f64::NAN, None);
    let mut line = String::new();
    for a in &r.albedo {
        if (a.roughness, a.azimuth) != last {
            say!("{line}");
            line = format!("  r={:.3} (alpha {:.4}):", a.roughness, a.alpha);
            if let Some(az) = a.azimuth {
                line = format!(
                    "  r={:.3} (alpha {:.4}), w_o at {az:.1}deg from the tangent:",
                    a.roughness, a.alpha
                );
            }
            last = (a.roughness, a.azimuth);
        }
        line += &format!(
            " {:.0}deg {:.4}",
            a.theta_o,
            a.albedo.iter().fold(0.0f64, |m, &x| m.max(x))
        );
    }
    say!("{line}");
    say!("  {}", if r.pass { "PASS" } else { "FAIL" });
    Ok(())
}

/// Prints the report.
pub fn print_stress(r: &Report, verbose: bool) -> Result<()> {
    say!(
        "stability suite on {}: GPU f32 vs CPU f64 (rel floor 1e-6 of each case's max)",
        r.device
    );
    say!(
        "{:<44} {:<36} {:>7} {:>10} {:>8} {:>9} {:>10}  result",
        "model",
        "case",
        "points",
        "max_rel",
        "tol",
        "nan/inf/-",
        "recip"
    );
    let mut last = String::new();
    let mut model_rows = (0, 0);
    for row in &r.rows {
        if row.model != last {
            if !last.is_empty() && !verbose {
                model_summary(&last, model_rows)?;
            }
            last = row.model.clone();
            model_rows = (0, 0);
        }
        model_rows.0 += 1;
        if !row.pass {
            model_rows.1 += 1;
        }
        if verbose || !row.pass {
            let recip = row
                .reciprocity_max_rel
                .map_or("n/a".to_string(), |x| format!("{x:.1e}"));
            let failed: Vec<&str> = row
                .properties
                .iter()
                .filter(|p| !p.1)
                .map(|p| p.0.as_str())
                .collect();
            say!(
                "{:<44} {:<36} {:>7} {:>10.2e} {:>8.0e} {:>4}/{:<4} {:>10}  {}",
                row.model,
                row.case,
                row.points,
                row.max_rel_err,
                row.tolerance,
                row.gpu_bad,
                row.cpu_bad,
                recip,
                if row.pass {
                    "ok".to_string()
                } else {
                    format!("FAIL: {}", failed.join("; "))
                }
            );
            if let (false, Some((rec, a, g, c))) = (row.pass, row.worst) {
                say!(
                    "    worst at cos/sin ti {:e}/{:e} to {:e}/{:e} phi {:e}/{:e}, alpha {a:e}: gpu {g:.9e} ref {c:.9e}",
                    rec[0],
                    rec[1],
                    rec[2],
                    rec[3],
                    rec[4],
                    rec[5]
                );
            }
        }
    }
    if !last.is_empty() && !verbose {
        model_summary(&last, model_rows)?;
    }
    for (name, ok, detail) in &r.limits {
        say!(
            "limit: {name}: {} ({detail})",
            if *ok { "ok" } else { "FAIL" }
        );
    }
    say!(
        "{} rows, {} limits, {} failures",
        r.rows.len(),
        r.limits.len(),
        r.failures
    );
    Ok(())
}

/// One model's line of the stability suite's summary.
fn model_summary(model: &str, (cases, failed): (usize, usize)) -> Result<()> {
    say!("{model:<44} {cases} cases, {failed} failed");
    Ok(())
}
