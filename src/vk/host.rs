//! Host memory for large results: ask Linux for transparent huge pages before first touch.
//!
//! A 280 MB result array written once pays ~68 000 first-touch page faults with 4 KiB pages; most
//! distributions set THP to `madvise`, so only memory that asks gets 2 MiB pages. Measured on the
//! 2-core machine (`vkbrdf bench --model ue4`): GPU end to end 1.5e8 → 2.3e8 evaluations/s.

/// A zeroed vector of `n` values whose pages are backed by transparent huge pages where the kernel
/// allows it (Linux; elsewhere an ordinary zeroed vector).
///
/// ```
/// let v: Vec<f32> = vkbrdf::vk::host::zeroed_vec(1 << 20);
/// assert_eq!(v.len(), 1 << 20);
/// assert!(v.iter().all(|&x| x == 0.0));
/// ```
pub fn zeroed_vec<T: Clone + num_traits::Zero>(n: usize) -> Vec<T> {
    // Large zeroed vectors of primitives come from calloc, i.e. fresh untouched pages, so the
    // advice takes effect on the first write.
    let mut v = vec![T::zero(); n];
    advise_huge_pages(&mut v);
    v
}

/// [`zeroed_vec`], or `None` when the memory is not there: the allocation is reserved fallibly
/// first (a plain `vec!` of a size the host cannot give aborts the process), then replaced by the
/// zeroed one.
///
/// ```
/// let v: Vec<f32> = vkbrdf::vk::host::try_zeroed_vec(1 << 20).unwrap();
/// assert_eq!(v.len(), 1 << 20);
/// assert!(vkbrdf::vk::host::try_zeroed_vec::<f64>(usize::MAX / 16).is_none());
/// ```
pub fn try_zeroed_vec<T: Clone + num_traits::Zero>(n: usize) -> Option<Vec<T>> {
    // Over the memory budget is as good as not there: the caller says so without touching it.
    crate::grid::within_budget("", (n as u128) * std::mem::size_of::<T>() as u128).ok()?;
    let mut probe: Vec<T> = Vec::new();
    probe.try_reserve_exact(n).ok()?;
    // The reservation proved the memory is there; the zeroed allocation (calloc: fresh zero
    // pages, no fill pass) replaces it.
    drop(probe);
    Some(zeroed_vec(n))
}

/// Asks the kernel to back the whole 2 MiB pages inside `v` with transparent huge pages. Contents
/// are unchanged; a slice smaller than 2 MiB, or a system without THP, is left as it is.
///
/// ```
/// let mut v = vec![1.5f32; 1 << 20];
/// vkbrdf::vk::host::advise_huge_pages(&mut v);
/// assert!(v.iter().all(|&x| x == 1.5));
/// ```
pub fn advise_huge_pages<T>(v: &mut [T]) {
    #[cfg(target_os = "linux")]
    {
        const HUGE: usize = 2 << 20;
        let p = v.as_mut_ptr() as usize;
        let start = p.next_multiple_of(HUGE);
        let end = (p + std::mem::size_of_val(v)) / HUGE * HUGE;
        if end > start {
            // SAFETY: [start, end) lies inside `v`'s allocation and is page aligned;
            // MADV_HUGEPAGE changes only how the kernel backs the range, never its contents.
            // The result is ignored: without THP the advice is refused and nothing changes.
            unsafe {
                libc::madvise(start as *mut libc::c_void, end - start, libc::MADV_HUGEPAGE);
            }
        }
    }
    #[cfg(not(target_os = "linux"))]
    let _ = v;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn advice_keeps_contents() {
        // Written before the advice, read after: an advice that drops pages (MADV_DONTNEED,
        // MADV_FREE) would read back zeros.
        let mut v: Vec<u32> = (0..(6u32 << 20)).collect();
        advise_huge_pages(&mut v);
        assert!(v.iter().enumerate().all(|(i, &x)| x == i as u32));
        advise_huge_pages(&mut v[3..7]);
        advise_huge_pages::<u8>(&mut []);
        assert_eq!(v[5], 5);
    }

    #[test]
    fn zeroed_vec_is_zero_and_writable() {
        let mut v: Vec<f64> = zeroed_vec(3 << 20);
        assert!(v.iter().all(|&x| x == 0.0));
        v.iter_mut().enumerate().for_each(|(i, x)| *x = i as f64);
        assert_eq!(v[(3 << 20) - 1], ((3 << 20) - 1) as f64);
        assert!(zeroed_vec::<f32>(0).is_empty());
    }
}
