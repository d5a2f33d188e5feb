//! Twin of `shaders/brdf/geometry.glsl`.

use super::real::Real;

/// Twin of GLSL `Geom`: every dot product a term needs, computed once.
#[derive(Clone, Copy, Debug)]
pub struct Geom<T> {
    /// cos θi.
    pub n_dot_l: T,
    /// cos θo.
    pub n_dot_v: T,
    /// sin θi.
    pub sin_l: T,
    /// sin θo.
    pub sin_v: T,
    /// cos φ.
    pub cos_phi: T,
    /// cos θh.
    pub n_dot_h: T,
    /// 1 - (n·h)², as |n×h|².
    pub n_cross_h2: T,
    /// l·h = v·h.
    pub l_dot_h: T,
    /// 1 - n·h.
    pub one_minus_n_dot_h: T,
    /// reflect(l)·v.
    pub r_dot_v: T,
    /// 1 - reflect(l)·v.
    pub one_minus_r_dot_v: T,
    /// sin θi sin θo cos φ.
    pub s_on: T,
    /// The unit half vector's x in the pair's frame (l at azimuth 0).
    pub h_x: T,
    /// Its y.
    pub h_y: T,
    /// sin φ.
    pub sin_phi: T,
    /// 1 + cos φ.
    pub opc: T,
    /// sin θi − sin θo.
    pub ds: T,
}

/// Twin of `make_geom_wc`: the geometry from the cosines and sines and the well-conditioned
/// 1 + cos φ, sin θi − sin θo and cos θi − cos θo.
#[allow(clippy::too_many_arguments)]
pub fn make_geom_wc<T: Real>(
    cti: T,
    sti: T,
    cto: T,
    sto: T,
    cphi: T,
    sphi: T,
    opc: T,
    ds: T,
    dz: T,
) -> Geom<T> {
    let zero = T::zero();
    let t2 = ds * ds + T::lit(2.0) * sti * sto * opc;
    let hz = cti + cto;
    let len2 = t2 + hz * hz;
    let len = len2.sqrt();
    let inv = if len2 > zero { T::one() / len } else { zero };
    let n_dot_h = hz * inv;
    let n_cross_h2 = if len2 > zero { t2 / len2 } else { T::one() };
    Geom {
        n_dot_l: cti,
        n_dot_v: cto,
        sin_l: sti,
        sin_v: sto,
        cos_phi: cphi,
        n_dot_h,
        n_cross_h2,
        l_dot_h: T::lit(0.5) * len,
        one_minus_n_dot_h: n_cross_h2 / (T::one() + n_dot_h),
        one_minus_r_dot_v: T::lit(0.5) * (t2 + dz * dz),
        r_dot_v: cti * cto - sti * sto * cphi,
        s_on: sti * sto * cphi,
        h_x: (ds + sto * opc) * inv,
        h_y: sto * sphi * inv,
        sin_phi: sphi,
        opc,
        ds,
    }
}

/// Twin of `make_geom`: from the cosines and sines alone.
pub fn make_geom<T: Real>(cti: T, sti: T, cto: T, sto: T, cphi: T, sphi: T) -> Geom<T> {
    make_geom_wc(
        cti,
        sti,
        cto,
        sto,
        cphi,
        sphi,
        T::one() + cphi,
        sti - sto,
        cti - cto,
    )
}

/// Twin of GLSL `make_geom_wc` at a direction record ([`crate::grid::RECORD_WORDS`] words).
pub fn geom_of_record<T: Real>(r: &[T]) -> Geom<T> {
    make_geom_wc(r[0], r[1], r[2], r[3], r[4], r[5], r[6], r[7], r[8])
}
